# One entry point per task; CI (.ci/run) calls the same targets.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: setup test test-slow test-all lint bench clean

setup: $(BIN)/teleosand

$(BIN)/teleosand: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	$(BIN)/pip install -e '.[dev]'
	@touch $@

test: setup            ## the default suite (no `slow`, `ros` or `browser` tests)
	$(BIN)/pytest -m "not slow and not ros and not browser"

test-slow: setup       ## the long randomised sweeps only
	$(BIN)/pytest -m "slow and not ros and not browser"

test-all: setup        ## everything, including the long randomised sweeps
	$(BIN)/pytest

lint: setup
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports

bench: setup
	$(BIN)/python benchmarks/bench_law.py
	$(BIN)/python benchmarks/bench_sim.py
	$(BIN)/python benchmarks/bench_tick.py
	$(BIN)/python benchmarks/bench_geometry.py

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
