# jointdep: `make setup` builds the workspace, `make test` runs every test, `make demo` explores.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

VENV := .venv
PACKAGES := jointdep_msgs jointdep_core jointdep_node jointdep_sim jointdep_ros
SOURCES := $(shell find $(PACKAGES) -type f -not -path '*/__pycache__/*' -not -name '*.pyc' 2>/dev/null)
# Everything below runs with the venv active and the workspace sourced (colcon's scripts need `set +u`).
WITH_WS := set +u && source $(VENV)/bin/activate && source install/setup.bash && set -u
# Test worker processes (pytest-xdist): most tests wait on simulated motions, so two keep two cores busy.
TEST_JOBS ?= 2
ROS_TEST_ENV := ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=$$(( RANDOM % 100 + 1 )) ROS_LOG_DIR=$(CURDIR)/log/ros

.PHONY: help setup test demo bench bags lint clean freeze python-check

help:
	@echo "make setup   create .venv with the pinned dependencies and colcon build the five packages (msgs, core, node, sim, ros)"
	@echo "make test    setup, then pytest over tests/ in TEST_JOBS=2 workers (localhost DDS, a domain id per test)"
	@echo "make demo    setup, then explore pr2_cabinet headless with MaxCE"
	@echo "make bench   setup, then run the benchmarks in tests/bench (prints figures)"
	@echo "make bags    regenerate the shipped bags in bags/ from the simulator (~3 min)"
	@echo "make lint    ruff over the repository, mypy over jointdep_core"
	@echo "make clean   remove build/, install/ and log/ (keeps .venv)"

python-check:
	@command -v python3.11 >/dev/null 2>&1 || { \
	  echo "make setup: python3.11 was not found on PATH; jointdep needs Python 3.11 (Debian 12: apt install python3.11 python3.11-venv)." >&2; \
	  exit 1; }

setup: python-check install/.jointdep-built

$(VENV)/.jointdep-installed: requirements.txt | python-check
	@[ -x $(VENV)/bin/python ] || python3.11 -m venv $(VENV)
	@# uv (pinned in requirements.txt) installs the pins: 17 s against pip's 2 min, the same packages
	$(VENV)/bin/pip install --quiet --disable-pip-version-check "$$(grep -m1 '^uv==' requirements.txt)"
	$(VENV)/bin/uv pip install --quiet --no-cache --compile-bytecode --python $(VENV)/bin/python -r requirements.txt
	@touch $@

# MAKEFLAGS with -j: colcon then leaves out its `-l <cores>`, under which make starts no second compile job while
# the load average exceeds the core count (on a busy machine the messages built one file at a time, 2-9 min)
install/.jointdep-built: $(VENV)/.jointdep-installed $(SOURCES)
	source $(VENV)/bin/activate && \
	  export AMENT_PREFIX_PATH=$$VIRTUAL_ENV CMAKE_PREFIX_PATH=$$VIRTUAL_ENV && \
	  export MAKEFLAGS="-j$$(nproc)" && \
	  flock .colcon.lock colcon --log-base log build --symlink-install --base-paths $(PACKAGES) \
	    --build-base build --install-base install \
	    --cmake-args -DPython3_EXECUTABLE=$$VIRTUAL_ENV/bin/python -DBUILD_TESTING=OFF
	@# byte-compile the workspace's modules once: under PYTHONDONTWRITEBYTECODE=1 (set on these machines) every node
	@# start would compile them again (0.2 s of CPU per process)
	$(VENV)/bin/python -m compileall -q $(PACKAGES) install/jointdep_msgs/lib >/dev/null
	@touch $@

test: setup
	$(WITH_WS) && export $(ROS_TEST_ENV) && echo "ROS_DOMAIN_ID=$$ROS_DOMAIN_ID" && python -m pytest tests -n $(TEST_JOBS) --dist worksteal

demo: setup
	$(WITH_WS) && export $(ROS_TEST_ENV) && jointdep explore --world pr2_cabinet --actions 8 --seed 0 --plot demo_fig6.png

bench: setup
	$(WITH_WS) && for b in tests/bench/bench_*.py; do echo "== $$b"; python "$$b"; done

# Regenerate the shipped bags in bags/ from the simulator (sweep and two explorations, ~2-3 min).
bags: setup
	$(WITH_WS) && python tools/make_bags.py --out bags

clean:
	rm -rf build install log

# Re-pin every installed package after changing a top-level pin in requirements.txt.
freeze:
	$(VENV)/bin/pip freeze --all --exclude pip --exclude-editable | python3.11 tools/filter_pins.py > requirements.txt

# ruff over everything, mypy over the ROS-free core (both pinned in requirements.txt).
lint: setup
	$(WITH_WS) && ruff check jointdep_core jointdep_sim jointdep_ros tests tools && mypy
