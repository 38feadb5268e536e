# Set-up on a fresh machine needs only Python 3.11 and pip: every target builds .venv itself.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The NLPs are small and dense: BLAS threads only add contention (up to 8x slower SLSQP on 2 cores).
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: install demo test lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP)

install: $(STAMP)

DEMO_STAMP := $(VENV)/.demo-installed

# The demo needs the runtime and the viz extra only (no test or benchmark tools).
$(DEMO_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[viz]"
	touch $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	$(BIN)/python examples/paper_example1.py

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_example1.py
	$(BIN)/python -m benchmarks.bench_constraints
	$(BIN)/python benchmarks/bench_mismatch.py
	$(BIN)/python benchmarks/bench_min_time.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
