# GNU make. Every target that runs Python depends on the venv stamp, so a fresh checkout needs only `make test`.

VENV ?= .venv
PY = $(VENV)/bin/python
# The venv is built with python3.11 (the version the ROS Jazzy wheels and the pins were checked with), or
# python3 where no python3.11 is on PATH.
BOOTSTRAP_PYTHON := $(shell command -v python3.11 2>/dev/null || command -v python3)

# rclpy writes a log file per init and needs HOME or ROS_LOG_DIR: keep those logs out of the home directory.
export ROS_LOG_DIR ?= /tmp/rotor_rig_ros_logs

.PHONY: install run test lint bench clean

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	@test -n "$(BOOTSTRAP_PYTHON)" || { echo 'make: need python3.11 or python3 on PATH' >&2; exit 1; }
	$(BOOTSTRAP_PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[test]'
	touch $@

run: $(VENV)/.installed
	$(VENV)/bin/rotor-rig run-default

test: $(VENV)/.installed
	mkdir -p "$(ROS_LOG_DIR)"
	$(PY) -m pytest -n auto -q

lint: $(VENV)/.installed
	$(PY) -m ruff check .

bench: $(VENV)/.installed
	$(PY) -m bench

clean:
	rm -rf -- "$(VENV)"
