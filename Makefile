# Set-up on a fresh machine needs only Python 3.11 and pip: every target builds .venv itself.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Crocoddyl 3.2.1's wheel silently drops gravity with pin 4.1.0 (fine with 4.0.0): the peer benchmark
# runs it in its own venv, as a subprocess, and leaves .venv's pin alone.
PEERS_VENV := benchmarks/.venv-peers
PEERS_STAMP := $(PEERS_VENV)/.installed
# The NLPs are small and dense: BLAS threads only add contention (up to 8x slower SLSQP on 2 cores).
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: install demo test lint format bench clean browser

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP)

install: $(STAMP)

$(PEERS_STAMP):
	$(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(PEERS_VENV)/bin/python -m pip install --quiet "pin==4.0.0" "crocoddyl==3.2.1"
	touch $(PEERS_STAMP)

DEMO_STAMP := $(VENV)/.demo-installed

# The demo needs the runtime and the viz extra only (no test or benchmark tools).
$(DEMO_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[viz]"
	touch $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	$(BIN)/python examples/paper_example1.py

# The suite runs once with one BLAS thread, then the solver and geometry tests again with two:
# a plan must not depend on the thread count. Left out of the second pass: the process-pool and
# multi-start mechanics (their tasks run with one BLAS thread whatever the environment says) and
# the derivative checks (no solve). NO_BROWSER=1 skips the browser tests on purpose.
TWO_THREAD_SKIP = $(addprefix --ignore=tests/,solvers/test_executor.py solvers/test_multistart.py \
	solvers/test_starts_user_costs.py nlp/test_gradients.py nlp/test_coordinates.py nlp/test_extrema.py)
test: $(STAMP)
	@bash .ci/ensure-browser
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q
	OPENBLAS_NUM_THREADS=2 $(BIN)/python -m pytest -q tests/solvers tests/geometry tests/nlp $(TWO_THREAD_SKIP)

browser:
	@bash .ci/ensure-browser

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP) $(PEERS_STAMP)
	$(BIN)/python benchmarks/bench_example1.py
	$(BIN)/python -m benchmarks.bench_constraints
	$(BIN)/python benchmarks/bench_mismatch.py
	$(BIN)/python -m benchmarks.bench_solver
	$(BIN)/python -m benchmarks.bench_peers
	$(BIN)/python benchmarks/bench_min_time.py
	$(BIN)/python -m benchmarks.bench_torque_limits
	$(BIN)/python -m benchmarks.bench_reliability
	$(BIN)/python -m benchmarks.bench_high_dof

clean:
	rm -rf $(VENV) $(PEERS_VENV) build *.egg-info .pytest_cache .ruff_cache
