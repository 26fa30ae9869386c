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
	rm -rf $(VENV) results/runs results/sweeps .pytest_cache
