# GNU make. Every target that runs Python depends on the venv stamp, so a fresh checkout needs only `make test`.

VENV ?= .venv
PY = $(VENV)/bin/python
# The venv is built with python3.11 (the version the ROS Jazzy wheels and the pins were checked with), or
# python3 where no python3.11 is on PATH.
BOOTSTRAP_PYTHON := $(shell command -v python3.11 2>/dev/null || command -v python3)

# rclpy writes a log file per init and needs HOME or ROS_LOG_DIR: keep those logs out of the home directory.
export ROS_LOG_DIR ?= /tmp/rotor_rig_ros_logs

.PHONY: install chromium run test lint bench clean

# The interface package rotor_rig_msgs is generated from these and built into the venv by msgs_schema/build.sh.
MSGS_SOURCES := $(shell find msgs_schema/rotor_rig_msgs -type f) msgs_schema/build.sh

install: $(VENV)/.installed

# pip: the project with its test extra, and the tools that build rotor_rig_msgs (one resolver pass).
$(VENV)/.pip-installed: pyproject.toml msgs_schema/requirements-build.txt
	@test -n "$(BOOTSTRAP_PYTHON)" || { echo 'make: need python3.11 or python3 on PATH' >&2; exit 1; }
	$(BOOTSTRAP_PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[test]' -r msgs_schema/requirements-build.txt
	touch $@

$(VENV)/.installed: $(VENV)/.pip-installed $(MSGS_SOURCES)
	bash msgs_schema/build.sh $(VENV)
	touch $@

# Headless Chromium (Debian's chromium, as root) for the browser test of `rotor-rig view --web` only: `make test`
# needs it, `make install` and `make run` do not. apt's output goes to a log; a failure is one line.
CHROMIUM_LOG = $(VENV)/chromium-install.log
chromium: $(VENV)/.installed
	@command -v chromium >/dev/null || command -v chromium-browser >/dev/null \
		|| { echo 'make: installing chromium (apt-get) for the browser test'; \
		     { apt-get install -y --no-install-recommends chromium \
		       || { apt-get update && apt-get install -y --no-install-recommends chromium; }; } \
		       >"$(CHROMIUM_LOG)" 2>&1; } \
		|| { echo "make: the browser test needs chromium, which could not be installed (as root: apt-get install chromium; see $(CHROMIUM_LOG))" >&2; exit 1; }

run: $(VENV)/.installed
	mkdir -p "$(ROS_LOG_DIR)"
	$(VENV)/bin/rotor-rig run

test: $(VENV)/.installed chromium
	mkdir -p "$(ROS_LOG_DIR)"
	$(PY) -m pytest -n auto -q

lint: $(VENV)/.installed
	$(PY) -m ruff check .

bench: $(VENV)/.installed
	$(PY) -m bench

clean:
	rm -rf -- "$(VENV)"
