# One entry point per task; CI (.ci/run) calls the same targets.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: setup test test-slow test-all test-ros test-ros2 test-browser lint docs bench clean

# Debian's ROS 1 is no pip package: when it is installed, a .pth file puts its dist-packages on
# the venv's path. Lines of a .pth are appended after site-packages, so the venv's own packages
# (numpy, yaml, ...) still win.
ROS_DIST := /usr/lib/python3/dist-packages

setup: $(BIN)/teleosand node_modules/.package-lock.json
	@if [ -d $(ROS_DIST)/rospy ]; then \
	  sp=$$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))'); \
	  printf '%s\n' '# Debian ROS 1 (rospy) for teleosand.ros, after the venv: written by make setup' \
	    '$(ROS_DIST)' > "$$sp/debian-ros.pth"; \
	fi

# three.js for the virtual environment's page, from the npm registry (package-lock.json); it is
# served from node_modules/ and never copied into the repository. The ignore file inside keeps
# node_modules/ out of git even where the top-level .gitignore does not list it.
node_modules/.package-lock.json: package.json package-lock.json
	@if command -v npm >/dev/null; then \
	  npm ci --no-audit --no-fund && printf '*\n' > node_modules/.gitignore; \
	else echo "npm not found: teleosand virtual needs three.js from npm (npm ci)"; fi

# Every extra (the tests exercise every feature), the development tools and the docs tools.
$(BIN)/teleosand: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	$(BIN)/pip install -e '.[all,dev,docs]'
	@touch $@

test: setup            ## the default suite (no `slow`, `ros`, `ros2` or `browser` tests)
	$(BIN)/pytest -m "not slow and not ros and not ros2 and not browser"

test-slow: setup       ## the long randomised sweeps, and a clean install without extras
	$(BIN)/pytest -m "slow and not ros and not ros2 and not browser"

test-all: setup        ## everything, including the long randomised sweeps
	$(BIN)/pytest

test-ros: setup        ## the ROS 1 tests: real roscore, controller and plant nodes on loopback
	$(BIN)/pytest -m ros

test-ros2: setup       ## ROS 2 over Cyclone DDS: controller, plant and probes on loopback, bags
	$(BIN)/pytest -m ros2

test-browser: setup    ## the page in Debian's Chromium via Playwright (needs apt's chromium)
	$(BIN)/pytest -m browser

lint: setup
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/lint-imports

# The documentation site (docs/, mkdocs.yml) into site/; --strict fails on any warning. The
# variable silences Material for MkDocs' banner about its successor, which is no warning.
docs: setup
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

bench: setup
	$(BIN)/python benchmarks/bench_law.py
	$(BIN)/python benchmarks/bench_sim.py
	$(BIN)/python benchmarks/bench_tick.py
	$(BIN)/python benchmarks/bench_geometry.py
	$(BIN)/python benchmarks/bench_virtual.py
	$(BIN)/python benchmarks/bench_sweep.py
	@if [ -d /usr/lib/python3/dist-packages/rospy ]; then $(BIN)/python benchmarks/bench_ros.py; fi

clean:
	rm -rf $(VENV) build site *.egg-info src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
