# Two entry points that work on a fresh machine with Python 3.11 and a C compiler:
#   make demo   set up .venv and reproduce the paper (fmu-ctrl simulate scenarios/paper.json)
#   make test   set up .venv and run the test suite
#   make bench  set up .venv and print the benchmark figures (docs/performance.md)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: demo test bench lint clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/fmu-ctrl simulate scenarios/paper.json

# pytest-xdist: one worker per core; --dist loadfile keeps a file's tests (and its
# module-scoped fixtures, e.g. one simulation several tests read) on one worker.
# tests/conftest.py collects the longest files first (tests/data/durations.json) so both
# workers stay busy to the end; the same command runs in CI (.ci/run).
PYTEST_WORKERS ?= auto

test: $(BIN)/.installed
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadfile

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/run.py

lint: $(BIN)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python tools/function_lengths.py --check

clean:
	rm -rf $(VENV) plant_fmu/build results
