# robokit — two commands on a fresh machine with Python >= 3.10 and make:
#   make tour   walk the chapters (creates .venv and installs robokit on first use)
#   make test   lint (ruff, mypy) + tests
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.robokit-installed
SOURCES := robokit tests examples setup.py

.PHONY: install tour test lint bench peers clean

$(STAMP): pyproject.toml setup.py robokit/ik/_lm.cpp robokit/simulation/_step.cpp
	@$(PYTHON) -c 'import sys; sys.exit("robokit needs Python >= 3.10, found " + sys.version.split()[0]) if sys.version_info < (3, 10) else None'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	@touch $(STAMP)

install: $(STAMP)

tour: $(STAMP)
	$(BIN)/robokit tour

lint: $(STAMP)
	$(BIN)/ruff check $(SOURCES)
	$(BIN)/ruff format --check $(SOURCES)
	$(BIN)/mypy

test: lint
	$(BIN)/python -m pytest

# the benchmarks' peers: the [peers] extra, and pyroboplan without its dependencies (its metadata pins pin 4.0;
# its code runs on pin 4.1, and `robokit bench planning` reads its Panda scene and runs its RRT-Connect)
peers: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[peers]"
	$(BIN)/python -m pip install --quiet --no-deps "pyroboplan==1.3.1"

bench: $(STAMP)
	$(BIN)/robokit bench --json bench-results/bench.json

clean:
	rm -rf $(VENV) build dist *.egg-info tour bench-results .pytest_cache .ruff_cache robokit/ik/_lm.*.so robokit/simulation/_step.*.so
