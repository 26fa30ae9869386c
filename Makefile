# Every target CI or a user needs; .ci/run calls `make test` only.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-slow lint bench report report-full clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check psph_bench tests
	$(BIN)/pytest

test-slow: $(STAMP)
	$(BIN)/pytest -m slow

# ruff check only: the code keeps its hand-laid argument lists and aligned
# physics expressions, which ruff format would reflow (2,300 changed lines).
lint: $(STAMP)
	$(BIN)/ruff check psph_bench tests

bench: $(STAMP)
	$(BIN)/python -m psph_bench.bench
	$(BIN)/python -m psph_bench.scene_cost results/tables

report: $(STAMP)
	$(BIN)/psph report --run-missing

report-full: $(STAMP)
	$(BIN)/psph report --run-missing --full

clean:
	rm -rf $(VENV) results/runs results/sweeps results/glass .pytest_cache

# PySPH 1.0b2 beside the suite (issue 16): its own venv (a Cython build,
# minutes, once), then its gas-dynamics examples run, timed and scored by
# psph score under results/peers/ (a second `make peers` reuses every run).
PEERS_VENV := .venv-peers
PEERS_STAMP := $(PEERS_VENV)/.installed

$(PEERS_STAMP):
	$(PY) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/pip install -q pysph==1.0b2 h5py
	touch $(PEERS_STAMP)

# JAX-SPH 0.1.0 beside them, on the Taylor-Green vortex. It declares
# Requires-Python <= 3.11 (which excludes 3.11.1 and later) and pins jax
# 0.4.29, so it gets a Python 3.10 or 3.9 of its own: the first of these
# that runs (JAXSPH_PY=... to choose); with none, make peers-jaxsph skips it.
JAXSPH_VENV := .venv-peers-jaxsph
JAXSPH_STAMP := $(JAXSPH_VENV)/.installed
JAXSPH_PY ?= $(firstword $(foreach p,python3.10 python3.9 $(wildcard $(HOME)/.pyenv/versions/3.10*/bin/python3.10),$(shell $(p) -c "import sys; print(sys.executable)" 2>/dev/null)))

$(JAXSPH_STAMP):
	@if [ -z "$(JAXSPH_PY)" ]; then \
	  echo "[peers] no Python 3.10 or 3.9 found (JAX-SPH 0.1.0 needs one; JAXSPH_PY=...): JAX-SPH skipped"; \
	else \
	  $(JAXSPH_PY) -m venv $(JAXSPH_VENV) && \
	  $(JAXSPH_VENV)/bin/pip install -q jax-sph==0.1.0 && touch $(JAXSPH_STAMP); \
	fi

# The suite's venv and PySPH's build go side by side (the build is one
# core's work for minutes); then PySPH's runs, two at a time.
.PHONY: peers peers-jaxsph
peers:
	$(MAKE) -j2 $(STAMP) $(PEERS_STAMP)
	$(BIN)/python -m psph_bench.peers --code pysph --python $(PEERS_VENV)/bin/python

# JAX-SPH's two Taylor-Green runs (its own threads; about as long as all of
# make peers on 2 cores), kept out of make peers for that reason.
peers-jaxsph: $(STAMP) $(JAXSPH_STAMP)
	$(BIN)/python -m psph_bench.peers --code jaxsph --jaxsph-python $(JAXSPH_VENV)/bin/python
