"""Range syntax of ``--neighbours`` and of range strings in a sweep grid (docs/cli.md).

Three forms, A and B inclusive::

    A..B        about 12 log-spaced values (integers when A and B are: rounded, deduplicated)
    A..B:STEP   A, A+STEP, ... up to B
    A..B/N      N log-spaced values
"""

from __future__ import annotations

import math
import re

from psph_bench.config import ConfigError

#: Values an ``A..B`` range without a step or count gives (about).
LOG_COUNT = 12
#: The most values one range may give: every value is at least one run, and
#: ``2..1e300:1e-300`` asked more steps than a float holds (an OverflowError),
#: ``2..3:0.0001`` ten thousand runs after a minute of expanding.
MAX_VALUES = 1000
#: The accepted forms in one line, for option help and error messages.
RANGE_FORMS = "A..B, A..B:STEP or A..B/N"
#: Help text of a range option (``psph sweep --neighbours``).
RANGE_HELP = (f"A..B (inclusive, about {LOG_COUNT} log-spaced values; integers when A and B are), "
              "A..B:STEP (A, A+STEP, ... up to B) or A..B/N (N log-spaced values)")


def _bad(source: str, key: str | None, text: object, why: str) -> ConfigError:
    return ConfigError(source, key, f"'{text}' {why} (a range is {RANGE_FORMS})")


def _number(tok: str, source: str, key: str | None, text: str) -> int | float:
    tok = tok.strip()
    if re.fullmatch(r"[+-]?\d+", tok):
        return int(tok)
    try:
        v = float(tok)
    except ValueError:
        raise _bad(source, key, text, f"is not a range: '{tok}' is not a number") from None
    if not math.isfinite(v):
        raise _bad(source, key, text, f"is not a range: '{tok}' is not a finite number")
    return v


def _round_sig(v: float, sig: int = 4) -> float:
    if v == 0:
        return 0.0
    return round(v, sig - 1 - int(math.floor(math.log10(abs(v)))))


def parse_range(text: str, source: str = "--neighbours", key: str | None = None,
                minimum: float | None = None) -> list:
    """Expand ``A..B`` (about 12 log-spaced values), ``A..B:STEP`` or ``A..B/N``.

    Parameters
    ----------
    text : the range; A and B inclusive (B where the step lands on it)
    source, key : where it came from, for the error message
    minimum : the smallest value allowed for A (the neighbour counts: 2)

    Returns
    -------
    list of int (when A, B and STEP are integers; log-spaced integers are
    rounded and deduplicated) or float (4 significant digits when log-spaced),
    ascending, never empty.

    Raises
    ------
    ConfigError : not a range, A > B, A below ``minimum``, STEP or N not
        positive; the message names the accepted forms.
    """
    if not isinstance(text, str) or ".." not in text:
        raise _bad(source, key, text, "is not a range")
    a_tok, rest = text.split("..", 1)
    step_tok = count_tok = None
    if ":" in rest:
        rest, step_tok = rest.split(":", 1)
    elif "/" in rest:
        rest, count_tok = rest.split("/", 1)
    if not a_tok.strip() or not rest.strip():
        raise _bad(source, key, text, "is an empty range: give both A and B")
    a = _number(a_tok, source, key, text)
    b = _number(rest, source, key, text)
    if a > b:
        raise _bad(source, key, text, f"is an empty range ({a} > {b})")
    if minimum is not None and a < minimum:
        raise ConfigError(source, key, f"'{text}' starts below {minimum:g} "
                          f"(neighbour counts must be >= {minimum:g})")
    ints = isinstance(a, int) and isinstance(b, int)
    if step_tok is not None:
        step = _number(step_tok, source, key, text)
        if not step > 0:
            raise _bad(source, key, text, f"has a step that is not > 0 ({step})")
        span = (b - a) / step * (1 + 1e-12) + 1e-9  # inf for 2..1e300:1e-300
        if not span < MAX_VALUES:
            many = f"{span + 1:.3g}" if math.isfinite(span) else "more than 1e308"
            raise _bad(source, key, text, f"gives {many} values, more than the "
                       f"{MAX_VALUES} one range may give")
        n = int(math.floor(span)) + 1
        if ints and isinstance(step, int):
            return [a + k * step for k in range(n)]
        return [round(a + k * step, 12) for k in range(n)]
    count = LOG_COUNT
    if count_tok is not None:
        c = _number(count_tok, source, key, text)
        if not isinstance(c, int) or c < 1:
            raise _bad(source, key, text, f"has a count after '/' that is not an integer >= 1 "
                       f"({count_tok.strip()})")
        if c > MAX_VALUES:
            raise _bad(source, key, text, f"asks {c} values, more than the {MAX_VALUES} "
                       "one range may give")
        count = c
    if a == b or count == 1:
        return [a]
    if not a > 0:
        raise _bad(source, key, text, "is log-spaced and needs A > 0 (or give a step, A..B:STEP)")
    vals = [a * (b / a) ** (k / (count - 1)) for k in range(count)]
    if ints:
        return sorted({int(round(v)) for v in vals} | {a, b})
    # Rounding may carry an inner value past an end (100.25..100.26): drop it.
    inner = {r for r in (_round_sig(v) for v in vals[1:-1]) if a < r < b}
    return sorted(inner | {float(a), float(b)})


def range_tag(values: list, text: str) -> str:
    """A short, file-name-safe label of a command-line range (part of the sweep's name)."""
    tag = re.sub(r"[^0-9A-Za-z.]+", "-", text.strip().replace("..", "-").replace("/", "n"))
    return tag.strip("-") or f"{values[0]}-{values[-1]}"
