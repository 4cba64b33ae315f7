# One entry point for set-up, the main job, the tests and the benchmarks.
# Needs only Python 3.11, git and make (Debian 12). Everything else goes into .venv/.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMPS := .stamps
# The set-up's stamp lives in the venv: a removed .venv/ is set up again.
INSTALLED := $(VENV)/.installed
# The venv is itself an ament prefix (the ros-jazzy-* wheels install there).
ROS_ENV := export AMENT_PREFIX_PATH="$(CURDIR)/$(VENV)"; source install/setup.bash;

.PHONY: all setup build demo demo-two-host demo-two-host-tls test test-fast test-stress lint bench paper-results bags clean

all: build

$(INSTALLED): requirements.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); \
	  echo "make: '$(PYTHON) -m venv' failed: Python 3.11 with its venv module is needed" \
	       "(Debian: the python3.11-venv package; or PYTHON=/path/to/python3.11 make ...)"; exit 1; }
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	@touch $@

# --symlink-install: edits to Python files are live; rebuild only when the package layout changes.
$(STAMPS)/build: $(INSTALLED) package.xml setup.py setup.cfg $(wildcard config/*.yaml) $(wildcard config/*.xml) $(wildcard ppts_teleop/urdf/*.urdf) $(wildcard launch/*.py) $(wildcard ppts_teleop/*/)
	export AMENT_PREFIX_PATH="$(CURDIR)/$(VENV)"; source $(VENV)/bin/activate; \
	  mkdir -p $(STAMPS); flock $(STAMPS)/build.lock colcon build --symlink-install --event-handlers console_cohesion- summary- > $(STAMPS)/build.log 2>&1 \
	  || { cat $(STAMPS)/build.log; exit 1; }
	@# numba's kernels compiled into their on-disk cache now, not in a node's first control periods
	$(PY) -m ppts_teleop.core.numerics
	@touch $@

setup: $(INSTALLED)
build: $(STAMPS)/build

# The main job: the whole teleoperation graph, recorded, with a report in report/.
# TRIGGER=periodic|static|dynamic chooses the remote's event trigger (default: config/remote_demo.yaml's);
# DEMO_ARGS adds teleop_demo options, e.g. DEMO_ARGS='--remote-param controller.budget2:=0.2'.
demo: build
	$(ROS_ENV) install/ppts_teleop/lib/ppts_teleop/teleop_demo --out report $(if $(TRIGGER),--trigger $(TRIGGER)) $(DEMO_ARGS)

# The same graph as deployed: operator side and robot side in two network namespaces (root),
# DDS across a veth pair; the report adds hosts: 2 and the link's bytes per second.
demo-two-host: build
	$(ROS_ENV) install/ppts_teleop/lib/ppts_teleop/teleop_demo --two-host --out report/two_host

# The same over TCP with TLS (certificates made for the run).
demo-two-host-tls: build
	$(ROS_ENV) install/ppts_teleop/lib/ppts_teleop/teleop_demo --two-host --tls --out report/two_host_tls

test: build
	$(ROS_ENV) $(PY) -m pytest -q -p no:cacheprovider test $(PYTEST_ARGS)

test-fast: build
	$(ROS_ENV) $(PY) -m pytest -q -p no:cacheprovider -m "not slow" test

# `make test` RUNS times (default 5) in a clean clone of HEAD while one core is kept busy;
# prints the pass count (scripts/test_stress.sh). About 5 min a run on 2 cores. PYTEST_ARGS
# (also for `make test`) passes options to pytest, e.g. PYTEST_ARGS='--deselect test/x.py'.
test-stress:
	scripts/test_stress.sh $(or $(RUNS),5)

# The static checks alone (they also run in `make test`): ROS's style defaults, then the types.
lint:
	$(VENV)/bin/ament_flake8 . --exclude build install log
	$(VENV)/bin/ament_pep257 . --exclude build install log
	$(PY) -m mypy

paper-results: build
	$(ROS_ENV) install/ppts_teleop/lib/ppts_teleop/paper_results --out out/paper_results

bench: build
	$(ROS_ENV) $(PY) -m ppts_teleop.bench

clean:
	rm -rf build install log $(STAMPS)
