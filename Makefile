# drone_risk_ros: development entry points.
#
#   make test    lint, then the whole suite through colcon build + colcon test (what CI runs)
#   make demo    the node on two recorded drones (test/data/two_drones), the risk shown live
#   make lint    ament_flake8 + ament_pep257 + package.xml validation
#   make pytest  the whole suite with plain pytest, no colcon (quicker to start)
#   make bench   run the benchmarks bench/bench_*.py, record them in docs/benchmarks.md
#   make venv    only set up the virtual environment
#
# Every target sets up what it needs itself on a fresh machine: a venv in $(VENV) with the
# ROS 2 Jazzy wheels (requirements-ros.txt), the development tools (requirements-dev.txt) and
# this package (`pip install -e .`). A stamp file in the venv makes later runs quick; it is
# rebuilt when setup.py, setup.cfg, package.xml or a requirements file changes.
#
# Variables: PYTHON (interpreter that creates the venv; ROS Jazzy wheels exist for CPython
# 3.10-3.13), VENV (venv directory), PYTEST_ARGS (extra pytest arguments; for `make test` each
# word is handed to pytest on its own), DEMO_ARGS, TEST_ROS_DOMAIN_ID (fixed ROS domain for the
# tests instead of one derived from the PID), COLCON_WS (the scratch colcon workspace),
# CONSTRAINTS (a pip constraints file for the venv: constraints-noble.txt holds the library
# versions of Ubuntu noble, Jazzy's platform; use it with a venv of its own, see the file).

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
PYTEST_ARGS ?=
DEMO_ARGS ?=
CONSTRAINTS ?=
PACKAGE := drone_risk_ros
# colcon's build/, install/ and log/ for `make test`. Hidden, so that ament_flake8, ament_pep257,
# pytest and colcon's own package search pass it by; a .gitignore inside keeps it out of git.
COLCON_WS ?= .colcon

VPY := $(VENV)/bin/python
STAMP := $(VENV)/.drone_risk_ros.stamp
# drone_risk_ros/__init__.py too: an editable install made before the package existed maps
# nothing (setuptools' editable finder records the top-level packages found at install time).
SETUP_INPUTS := setup.py setup.cfg package.xml requirements-ros.txt requirements-dev.txt \
	$(wildcard drone_risk_ros/__init__.py) $(CONSTRAINTS)
PIP_CONSTRAINTS := $(if $(CONSTRAINTS),-c "$(CONSTRAINTS)",)

# Tests talk over DDS: a domain of their own (derived from the recipe shell's PID, 1..100, so
# that parallel runs on one machine do not see each other) and no discovery beyond localhost.
# Headless plotting for tests and benchmarks. The venv has every optional test dependency
# (test/optional_deps.py): a missing one is an error here, not a skip.
TEST_ENV = ROS_DOMAIN_ID=$${TEST_ROS_DOMAIN_ID:-$$(( $$$$ % 100 + 1 ))} \
	ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST MPLBACKEND=Agg DRONE_RISK_ROS_REQUIRE_ALL=1

.PHONY: help venv test lint pytest colcon-test demo bench clean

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
	"$(VPY)" -m pip install --quiet -r requirements-ros.txt -r requirements-dev.txt $(PIP_CONSTRAINTS)
	"$(VPY)" -m pip install --quiet -e . $(PIP_CONSTRAINTS)

# lint has run the checks of test/test_flake8.py and test/test_pep257.py already: the test run
# of `make test` leaves those two out (`make pytest`, `make colcon-test` and a plain
# `colcon test` keep them).
LINT_TESTS := --deselect=test/test_flake8.py::test_flake8 \
	--deselect=test/test_pep257.py::test_pep257
PYTEST_SKIP ?=

test: $(STAMP)
	@status=0; start=$$SECONDS; \
	$(MAKE) --no-print-directory lint || status=1; \
	$(MAKE) --no-print-directory colcon-test PYTEST_SKIP='$(LINT_TESTS)' || status=1; \
	echo "make test: lint, colcon build and colcon test took $$((SECONDS - start)) s"; \
	if [ $$status -ne 0 ]; then echo "make test: FAILED (see above)" >&2; fi; \
	exit $$status

# pytest exits 5 when it collected no test: that is a failure here, never a success.
pytest: $(STAMP)
	@rc=0; $(TEST_ENV) "$(VPY)" -m pytest test -q $(PYTEST_SKIP) $(PYTEST_ARGS) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "pytest: no tests were collected" >&2; fi; \
	exit $$rc

# The whole suite the way a ROS 2 workspace runs it: colcon build, colcon test (pytest, chosen
# through setup.py's 'test' extra) and colcon test-result, in a fresh scratch workspace of this
# source tree. It fails on a build error, on a failed test, and where colcon did not run pytest
# or pytest ran no test (colcon would count either as a success). colcon hands each
# --pytest-args word to pytest with its leading space stripped: the space keeps one starting
# with '-' from being taken for an option of colcon's.
COLCON = "$(VENV)/bin/colcon" --log-base "$(COLCON_WS)/log"
COLCON_BASES = --base-paths . --build-base "$(COLCON_WS)/build" \
	--install-base "$(COLCON_WS)/install"
COLCON_RESULT = $(COLCON_WS)/build/$(PACKAGE)/pytest.xml

colcon-test: $(STAMP)
	@rm -rf "$(COLCON_WS)" && mkdir -p "$(COLCON_WS)" && echo '*' > "$(COLCON_WS)/.gitignore"
	@$(COLCON) build $(COLCON_BASES) --event-handlers console_stderr- || { \
		cat "$(COLCON_WS)/log/latest_build/$(PACKAGE)/stdout_stderr.log" >&2; exit 1; }
	@rc=0; $(TEST_ENV) $(COLCON) test $(COLCON_BASES) --packages-select $(PACKAGE) \
		--return-code-on-test-failure --event-handlers console_direct+ console_stderr- \
		--pytest-args ' -q' $(foreach arg,$(PYTEST_SKIP) $(PYTEST_ARGS),' $(arg)') || rc=1; \
	$(COLCON) test-result --test-result-base "$(COLCON_WS)/build/$(PACKAGE)" --verbose || rc=1; \
	"$(VPY)" -c "$$COLCON_RESULT_CHECK" "$(COLCON_RESULT)" || rc=1; \
	exit $$rc

# Reads colcon's test result (pytest's JUnit XML; colcon writes a one-error placeholder before
# it starts pytest) and ends with one line counting the tests, with the suite's wall time (the
# numba kernels' first compilation included on a fresh clone).
define COLCON_RESULT_CHECK
import sys
import xml.etree.ElementTree as ET
try:
    root = ET.parse(sys.argv[1]).getroot()
except (OSError, ET.ParseError) as error:
    sys.exit(f'colcon test: pytest did not run, no test result ({error})')
suite = root if root.tag == 'testsuite' else root.find('testsuite')
tests, failures, errors, skipped = (
    int(suite.get(key, 0)) for key in ('tests', 'failures', 'errors', 'skipped'))
if suite.get('name') != 'pytest' or tests == 0:
    sys.exit(f'colcon test: pytest did not run, or ran no test ({sys.argv[1]})')
seconds = float(suite.get('time', 0))
print(f'colcon: {tests - failures - errors - skipped} passed, {failures + errors} failed, '
      f'{skipped} skipped; the test suite took {seconds:.0f} s '
      f'({int(seconds // 60)} min {seconds % 60:02.0f} s) of wall time')
endef
export COLCON_RESULT_CHECK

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
		"$(VPY)" -m drone_risk_ros.tools.demo $(DEMO_ARGS)

# Each benchmark records its section of docs/benchmarks.md (BENCH_ARGS=  to only print);
# bench_targets.py runs last (alphabetical) and puts every target beside its measurement.
BENCH_ARGS ?= --record docs/benchmarks.md

bench: $(STAMP)
	@shopt -s nullglob; files=(bench/bench_*.py); \
	if [ $${#files[@]} -eq 0 ]; then echo "no benchmarks in bench/" >&2; exit 1; fi; \
	rm -rf bench/results; \
	for f in "$${files[@]}"; do \
		[ "$$f" = bench/bench_report.py ] && continue; \
		echo "== $$f"; $(TEST_ENV) "$(VPY)" "$$f" $(BENCH_ARGS); \
	done

# Build artefacts only; the venv is left alone (others may be using it).
clean:
	rm -rf build install log "$(COLCON_WS)" .pytest_cache .hypothesis *.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
