# robokit — two commands on a fresh machine with Python >= 3.10 and make:
#   make tour   walk the chapters (creates .venv and installs robokit on first use)
#   make test   lint (ruff, mypy) + tests
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.robokit-installed
SOURCES := robokit tests examples setup.py

.PHONY: install tour test lint bench peers peers-control clean

$(STAMP): pyproject.toml setup.py robokit/ik/_lm.cpp robokit/simulation/_step.cpp robokit/control/_ddp.cpp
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

# the optimal-control peer of `robokit bench control`: Crocoddyl 3.2.1 from PyPI is built against Pinocchio 4.0
# and is binary-incompatible with the 4.1 of .venv, so it gets a virtual environment of its own, which the
# benchmark runs as a subprocess (robokit/bench/peers/crocoddyl_runner.py; ROBOKIT_CROCODDYL_PYTHON overrides it)
peers-control:
	test -x .venv-crocoddyl/bin/python || $(PYTHON) -m venv .venv-crocoddyl
	.venv-crocoddyl/bin/python -m pip install --quiet --upgrade pip
	.venv-crocoddyl/bin/python -m pip install --quiet "pin==4.0.0" "crocoddyl==3.2.1" numpy
	.venv-crocoddyl/bin/python -c "import crocoddyl, pinocchio; print('crocoddyl', crocoddyl.__version__, 'beside pinocchio', pinocchio.__version__)"

bench: $(STAMP)
	$(BIN)/robokit bench --json bench-results/bench.json

clean:
	rm -rf $(VENV) build dist *.egg-info tour bench-results .pytest_cache .ruff_cache robokit/ik/_lm.*.so robokit/simulation/_step.*.so robokit/control/_ddp.*.so .venv-crocoddyl
