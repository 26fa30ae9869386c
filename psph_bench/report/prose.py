"""The report's fixed prose, kept as data: the metric definitions and the
places where the paper is ambiguous or inconsistent and how the suite reads
it (docs/metrics.md, docs/schemes.md). REPORT.md prints them as written;
edit here to change the text."""

from __future__ import annotations

METRIC_NOTES = [
    (
        "r²",
        "1 − Σ(f_i − f_exact(x_i))² / Σ(f_exact(x_i) − mean f_exact)² over the particles in "
        "the evaluation window (domain minus 10 % on each side).",
    ),
    (
        "W_rt, W_cd, W_sw",
        "feature widths (rarefaction tail, contact, shock): inside each wave's "
        "interval (midpoints to the neighbouring waves), the exact profile convolved with a "
        "Gaussian of standard deviation σ and shifted by δ is fitted to the particles by least "
        "squares; W = 2.563 σ (the 10–90 % width). Where the exact field is flat across the feature "
        "(velocity at the contact) W is the FWHM of the error blip.",
    ),
    (
        "L1",
        "mean |f_i − f_exact(x_i)| over the window, for ρ, u, p and e; convergence is the "
        "slope of log L1 against log N.",
    ),
    ("entropy error", "L1 of P/ρ^γ against the exact value on the plateaus and the fan."),
    (
        "precursor",
        "distance from the exact shock to the farthest unshocked particle with "
        "|u − u_exact| > 1 % of the post-shock velocity, over the whole domain minus a strip H_max "
        "at each wall.",
    ),
    (
        "ς (order parameter)",
        "the paper's eq. 17 made well defined: ς = 100/(s d_l) Σ_k |d_l − "
        "d_k| over the s distinct nearest-neighbour pairs (6 per particle, periodic images), in "
        "percent of d_l = sqrt(2A/(√3 N)), the hexagonal spacing at the same density.",
    ),
    (
        "lattice floor",
        "the lowest ς any lattice of N sites commensurate with the periodic box "
        "reaches (the paper's 980 particles in a 5:3 box cannot form a perfect hexagonal lattice).",
    ),
    ("g(r)", "radial distribution function of the settled state (1 for an ideal gas)."),
    (
        "N_ngb",
        "target neighbour count n V_d H^d (V_d = 2, π, 4π/3); the measured mean discrete "
        "count of others within H is reported beside it.",
    ),
    (
        "status",
        "stable (ran to t_end, or for settling settled before it, not unstable, passed the "
        "case's quality gate: r²(ρ) ≥ 0.9 for shock tubes; settled and ordered for "
        "settling), inaccurate (ran, failed the gate), "
        "unstable (non-finite or negative state, hard-core breach, energy error, KE blow-up, H at "
        "its bound, dt collapse), infeasible (cannot be set up), timeout.",
    ),
    (
        "stable range (Table 1)",
        "the contiguous range of stable counts around the count with the "
        "lowest final ς, edges refined by bisection in the sweep.",
    ),
]

MISSION_DEPARTURES = [
    (
        "eq. 9",
        "p = (γ−1)ρ is called Tait's equation",
        "ideal gas p = (γ−1)ρu with an energy equation (the shock tubes need it)",
    ),
    ("eq. 12", "mixes dimensions (1/R² beside 1/R)", "dimensionless form in q = r/H (docs/schemes.md)"),
    (
        "eq. 13",
        "sign as printed makes the short-range force attractive",
        "repulsive core, as Figure 1 and requirement 4 say",
    ),
    (
        "eq. 13 vs eq. 12",
        "eq. 13 is not −∇ of eq. 12 (extra (h−R) factor)",
        "the force is eq. 13's; its true potential Φ(q) = ∫_q^1 f is plotted beside φ (Figure 1)",
    ),
    (
        "Sod orientation",
        "dense gas on the right, x_cd = 1.004 outside [−0.5, 0.5]",
        "standard orientation (dense gas left); the exact solution decides positions",
    ),
    (
        "blast wave time",
        "t = 7.5e-4 with dt = 8e-5 (9.4 steps); x_cd = 0.1081 disagrees with the states",
        "t = 7.5e-3 (Puri & Ramachandran 2014); 0.012 and the literal 7.5e-4 are variant configs",
    ),
    (
        "blast wave states",
        "(ρ, p, u) with u called thermal energy, which cannot be 0",
        "u read as the velocity",
    ),
    (
        "settling setup",
        "980 particles, m = 0.00213, h = 0.023, [50 × 30] are mutually inconsistent",
        "N = 980, 5:3 box, ρ0 = 1, H from the target neighbour count",
    ),
    (
        "Table 1 counts",
        "15–375 neighbours, high for 2D",
        "the suite measures the counts it reaches and explains its limits",
    ),
    (
        "settling dynamics",
        "how the particles settle is not stated",
        "velocity damping (damping_time), the suite's choice",
    ),
    ("eq. 10", "signal velocity without ½, β = 1", "Price's code: ½ and β = 2"),
    ("eq. 11", "V_ij called velocities", "specific-volume integrals (Inutsuka 2002)"),
    ("eq. 16", "corrections beyond 5 % skipped", "applied and counted"),
    (
        "eqs. 14-16, how corrections combine",
        "each close pair corrected (the paper moves only j)",
        "both particles move, shares by mass; the Jacobi sum is averaged per pair by the "
        "larger close-pair count of its particles (as position-based dynamics does) and "
        "scaled by one factor lambda <= 1 so no pair lands inside the hard core "
        "(psph.control_relax: averaged). The plain sum (control_relax: plain) breached the "
        "core in the first step (q = 0.23 at 15 neighbours)",
    ),
    (
        "hard-core pre-pass",
        "no pre-pass (a random start has hundreds of pairs inside the core)",
        "pairs below q = 0.9 eps + 0.02 pushed apart, half-steps (full steps did not "
        "converge at 18 neighbours); a pre-pass that does not converge is infeasible",
    ),
    (
        "settling end",
        "not stated",
        "a run stops once its kinetic energy is 1e-3 of its peak (t_end = 4 is the cap); "
        "unstable only beyond 10 M c0^2 (a start near P-SPH's hard core peaks near 4)",
    ),
    (
        "eq. 17",
        "s = (m−1)(n−1)",
        "s = the count of distinct nearest-neighbour pairs; ς in % of d_l",
    ),
    (
        "Tables 3/4",
        "identical r² for MPM (0.9651) and P-SPH (0.9891) in density and velocity",
        "reported as measured; possibly a copying error in the paper",
    ),
]

#: Departures the suite's own measurement adds (printed after the mission's).
SUITE_DEPARTURES = [
    ("ς units", "Table 2 gives ς without a unit", "ς in percent of the hexagonal spacing d_l"),
    (
        "W_cd of velocity",
        "the paper does not say how a width is measured",
        "fitted Gaussian widths (docs/metrics.md); velocity W_cd is the FWHM of the blip",
    ),
]
