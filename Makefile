# drone_risk_ros: development entry points.
#
#   make test    lint, then the whole pytest suite (what CI runs, through .ci/run)
#   make demo    start the node and replay recorded sightings through it
#   make lint    ament_flake8 + ament_pep257 + package.xml validation
#   make bench   run the benchmarks bench/bench_*.py
#   make venv    only set up the virtual environment
#
# Every target sets up what it needs itself on a fresh machine: a venv in $(VENV) with the
# ROS 2 Jazzy wheels (requirements-ros.txt), the development tools (requirements-dev.txt) and
# this package (`pip install -e .`). A stamp file in the venv makes later runs quick; it is
# rebuilt when setup.py, setup.cfg, package.xml or a requirements file changes.
#
# Variables: PYTHON (interpreter that creates the venv; ROS Jazzy wheels exist for CPython
# 3.10-3.13), VENV (venv directory), PYTEST_ARGS (extra pytest arguments), DEMO_ARGS,
# TEST_ROS_DOMAIN_ID (fixed ROS domain for the tests instead of one derived from the PID).

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
PYTEST_ARGS ?=
DEMO_ARGS ?=

VPY := $(VENV)/bin/python
STAMP := $(VENV)/.drone_risk_ros.stamp
# drone_risk_ros/__init__.py too: an editable install made before the package existed maps
# nothing (setuptools' editable finder records the top-level packages found at install time).
SETUP_INPUTS := setup.py setup.cfg package.xml requirements-ros.txt requirements-dev.txt \
	$(wildcard drone_risk_ros/__init__.py)

# Tests talk over DDS: a domain of their own (derived from the recipe shell's PID, 1..100, so
# that parallel runs on one machine do not see each other) and no discovery beyond localhost.
# Headless plotting for tests and benchmarks.
TEST_ENV = ROS_DOMAIN_ID=$${TEST_ROS_DOMAIN_ID:-$$(( $$$$ % 100 + 1 ))} \
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST MPLBACKEND=Agg

.PHONY: help venv test lint pytest demo bench clean

help:
	@sed -n 's/^#   make /make /p' $(firstword $(MAKEFILE_LIST))

venv: $(STAMP)

# flock: several developers may share one venv; concurrent pip runs into it would clash.
LOCK := $(if $(shell command -v flock 2>/dev/null),flock "$(VENV).lock",)

$(STAMP): $(SETUP_INPUTS)
	@mkdir -p "$(dir $(abspath $(VENV)))"
	@touch "$(VENV).lock"
	$(LOCK) $(MAKE) --no-print-directory _venv-setup
	@touch "$(STAMP)"

_venv-setup:
	@if [ ! -x "$(VPY)" ]; then \
		$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if (3, 10) <= v <= (3, 13) \
			else "ROS 2 Jazzy wheels need CPython 3.10-3.13, $(PYTHON) is %d.%d: make PYTHON=python3.12" % v)'; \
		echo "creating $(VENV) with $$($(PYTHON) --version)"; \
		$(PYTHON) -m venv "$(VENV)"; \
		"$(VPY)" -m pip install --quiet --upgrade pip; \
	fi
	"$(VPY)" -m pip install --quiet -r requirements-ros.txt -r requirements-dev.txt
	"$(VPY)" -m pip install --quiet -e .

# lint has run the checks of test/test_flake8.py and test/test_pep257.py already: the pytest
# run of `make test` leaves those two out (`make pytest` and colcon test keep them).
LINT_TESTS := --deselect test/test_flake8.py::test_flake8 --deselect test/test_pep257.py::test_pep257
PYTEST_SKIP ?=

test: $(STAMP)
	@status=0; \
	$(MAKE) --no-print-directory lint || status=1; \
	$(MAKE) --no-print-directory pytest PYTEST_SKIP='$(LINT_TESTS)' || status=1; \
	if [ $$status -ne 0 ]; then echo "make test: FAILED (see above)" >&2; fi; \
	exit $$status

# pytest exits 5 when it collected no test: that is a failure here, never a success.
pytest: $(STAMP)
	@rc=0; $(TEST_ENV) "$(VPY)" -m pytest test -q $(PYTEST_SKIP) $(PYTEST_ARGS) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest: no tests were collected" >&2; fi; \
	exit $$rc

# The same checks as test/test_flake8.py and test/test_pep257.py (ament_lint's settings), with
# only the summary printed when they pass.
lint: $(STAMP)
	@"$(VPY)" -c 'from catkin_pkg.package import parse_package; \
		parse_package("package.xml").validate(); print("package.xml: valid")'
	@rc=0; out=$$("$(VENV)/bin/ament_flake8" 2>&1) || rc=$$?; \
	if [ $$rc -ne 0 ]; then printf '%s\n' "$$out" | sed '/^Checked files:/,$$d'; \
		echo "ament_flake8: FAILED" >&2; exit $$rc; fi; \
	printf '%s\n' "$$out" | grep -E '^[0-9]+ files checked$$' | sed 's/^/ament_flake8: /'
	@rc=0; out=$$("$(VENV)/bin/ament_pep257" . test 2>&1) || rc=$$?; \
	if [ $$rc -ne 0 ]; then printf '%s\n' "$$out" | grep -v '^checking '; \
		echo "ament_pep257: FAILED" >&2; exit $$rc; fi; \
	echo "ament_pep257: $$(printf '%s\n' "$$out" | grep -c '^checking ') files checked"

demo: $(STAMP)
	ROS_AUTOMATIC_DISCOVERY_RANGE=$${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST} \
		"$(VPY)" -m drone_risk_ros.demo $(DEMO_ARGS)

bench: $(STAMP)
	@shopt -s nullglob; files=(bench/bench_*.py); \
	if [ $${#files[@]} -eq 0 ]; then echo "no benchmarks in bench/" >&2; exit 1; fi; \
	for f in "$${files[@]}"; do \
		echo "== $$f"; MPLBACKEND=Agg "$(VPY)" "$$f"; \
	done

# Build artefacts only; the venv is left alone (others may be using it).
clean:
	rm -rf build install log .pytest_cache .hypothesis *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
