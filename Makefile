# The two Quickstart commands: `make run` and `make test`.
# Both set everything up on a machine that has Python 3.11+ and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
HOST   ?= 127.0.0.1
PORT   ?= 8000

.PHONY: install run test lint format figures bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

## run: set up, then run the app (embedded default: SQLite + worker, demo team seeded)
run: install
	$(BIN)/legpress migrate
	$(BIN)/legpress demo
	$(BIN)/legpress serve --host $(HOST) --port $(PORT)

## test: set up, then run the linters and the whole test suite, on every core (pytest-xdist;
## TEST_WORKERS=0 runs it in one process). Tests sharing a resource stay on one worker, the
## longest groups first: see tests/conftest.py; the 30 slowest are listed at the end, for the
## time budget of CI. OpenBLAS gets one thread a process: with a test process on every core
## its own threads only spin against the other workers.
TEST_WORKERS ?= auto
test: install lint
	OPENBLAS_NUM_THREADS=1 $(BIN)/pytest -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder \
		--durations=30

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports
	$(BIN)/mypy

format: install
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

figures: install
	$(BIN)/legpress figures --out figures

bench: install
	for b in benchmarks/*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .mypy_cache .hypothesis
