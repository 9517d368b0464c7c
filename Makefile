# gfvsi: the README's two commands are `make run` and `make test`; both set up .venv on first use.
# Test tiers: `make test` is the whole suite (what CI runs); `make test-fast` leaves out the tests marked
# `graph` (node processes over DDS) and `slow` (the H-infinity synthesis, anything over ~2 s), for quick edits;
# `make test-stress` runs the `graph` tier with one CPU-bound process per core beside it (CI runs it after `make test`).
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.gfvsi-installed
PACKAGES := src/gfvsi_interfaces src/gfvsi_common src/inverter_plant src/pll_refgen src/hinf_controller src/pr_baseline src/predictive_control src/gfvsi_bringup src/gfvsi_testing
# ament_index look-ups (the RMW implementation, message type support) search AMENT_PREFIX_PATH.
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg
# One BLAS thread per process: the node processes and the numerics share two cores here, and BLAS threads fighting
# for them made the tracking-limit solve 5x slower under load (118 s vs 600 s+ measured).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: run run-all test test-fast test-stress bench soak lint build clean venv

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt scripts/pyproject.toml $(foreach p,$(PACKAGES),$(p)/setup.py)
	@command -v $(PYTHON) >/dev/null 2>&1 || { \
	  echo "error: '$(PYTHON)' not found. The ROS 2 Jazzy wheels on PyPI are built for CPython 3.11 (x86_64) only;"; \
	  echo "       install Python 3.11 or point to it: make PYTHON=/path/to/python3.11 ..."; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || { \
	  echo "error: '$(PYTHON)' is Python $$($(PYTHON) -c 'import platform; print(platform.python_version())'), need 3.11"; exit 1; }
	@if [ -x $(PY) ] && ! $(PY) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then \
	  echo "error: $(VENV) is not a Python 3.11 venv; remove it (rm -rf $(VENV)) and rerun"; exit 1; fi
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt -r requirements-dev.txt
	$(PY) -m pip install --quiet --no-deps $(foreach p,$(PACKAGES),-e $(p)) -e scripts
	@touch $@

# make run RUN_DIR=runs/mine writes there instead of runs/<timestamp>/; SYSTEM=FILE runs another inverter's system
# file; run-all compares every controller preset.
RUN_ARGS = $(if $(RUN_DIR),--out $(RUN_DIR)) $(if $(SYSTEM),--system $(SYSTEM))
run: $(STAMP)
	$(PY) -m gfvsi_tools.main_job $(RUN_ARGS)

run-all: $(STAMP)
	$(PY) -m gfvsi_tools.main_job --all $(RUN_ARGS)

test: $(STAMP)
	$(PY) -m pytest

test-fast: $(STAMP)
	$(PY) -m pytest -m "not graph and not slow"

# No graph test may depend on an idle host: the busy processes end with pytest, also on a failure or Ctrl-C.
test-stress: $(STAMP)
	$(PY) test/with_load.py -- $(PY) -m pytest -m graph --durations=10

bench: $(STAMP)
	$(PY) bench/run.py

# 60 s simulated through the composed graph with events every 0.5 s: no lost step, RSS growth <= 10 %.
soak: $(STAMP)
	$(PY) bench/soak.py

# ruff on everything; mypy strict on the installed packages (files and settings in pyproject.toml's [tool.mypy]).
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

# What a ROS user does: colcon from the venv builds the ament_python packages into install/.
build: $(STAMP)
	$(VENV)/bin/colcon build --base-paths src

clean:
	rm -rf build install log .pytest_cache
