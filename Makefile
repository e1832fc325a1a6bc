# Entry point of the workspace. The README's two commands are `make demo`
# and `make test`; both set up and build first, and both are idempotent.
SHELL := /bin/bash
ROOT  := $(abspath .)
PY    := $(ROOT)/.venv/bin/python
ENV   := $(ROOT)/devel/env.sh
# As many compile jobs as the machine has cores (JOBS=1 make build to override).
JOBS  ?= $(shell nproc 2>/dev/null || echo 2)
ifneq ($(shell [ "$(JOBS)" -ge 1 ] 2>/dev/null && echo ok),ok)
  $(error JOBS=$(JOBS) is not a number of compile jobs: give a whole number, 1 or more (default: nproc))
endif
# What `make lint` checks (the configuration is in pyproject.toml). mypy takes
# the packages' module trees; the seven-line node scripts (all named __main__
# to mypy) only ruff.
RUFF_PATHS ?= src tests bench launch scripts
MYPY_PATHS ?= $(wildcard src/*/src) tests bench $(wildcard launch/*.py scripts/*.py)

# `make test TEST_ARGS="tests/path_filter -x"` runs that folder alone: the
# whole tests/ only when TEST_ARGS names no test path of its own.
TEST_PATHS = $(if $(filter tests%,$(TEST_ARGS)),,tests)
# The tests run on pytest-xdist worker processes, twice as many as the
# machine has cores: each ROS test has a master of its own, and the suite
# waits about half of its time (real-time runs, patience and grace periods,
# processes starting), so one worker per core leaves the cores half idle
# (2 cores: 9 min with 2 workers, 6 with 3, 5.5 with 4). TEST_JOBS=1 runs
# them in the one pytest process. --dist loadgroup: a test goes to whichever
# worker is free, but the tests of a module that share a fixture of the
# module go to one worker together, which makes it once (tests/conftest.py
# groups them, and puts the slow and the ROS tests first).
TEST_JOBS ?= $(shell echo $$(( 2 * $$(nproc 2>/dev/null || echo 1) )))
ifneq ($(shell [ "$(TEST_JOBS)" -ge 1 ] 2>/dev/null && echo ok),ok)
  $(error TEST_JOBS=$(TEST_JOBS) is not a number of test processes: give a whole number, 1 or more (default: twice the cores))
endif
# PYTHONDONTWRITEBYTECODE unset for the tests: pytest keeps the test modules
# with their asserts rewritten (3 s of each worker's collection otherwise)
PYTEST = env -u PYTHONDONTWRITEBYTECODE $(ENV) $(PY) -m pytest -q \
	$(if $(filter 1,$(TEST_JOBS)),,-n $(TEST_JOBS) --dist loadgroup)

.PHONY: setup build install demo test test-fast lint lock bench clean

CONFIGURE = cmake -S src -B build -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_DEVEL_PREFIX=$(ROOT)/devel \
	-DCMAKE_INSTALL_PREFIX=$(ROOT)/install -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF
# What a configure reads: its command and the prefix path it searches, the
# names of the source space's files (catkin finds the packages, their
# scripts, messages and FMU sources there at configure time) and the
# contents of its CMake and catkin inputs. Other changes (C, Python, msg
# contents) are the build's own dependencies.
CONFIGURED_BY = { echo '$(CONFIGURE)'; echo "$$CMAKE_PREFIX_PATH"; \
	find src -type f -not -path '*/__pycache__/*' | LC_ALL=C sort; \
	find src -type f \( -name CMakeLists.txt -o -name package.xml -o -name setup.py \
	  -o -name '*.cmake' -o -name '*.in' -o -name '*.em' \) -not -path '*/__pycache__/*' \
	  | LC_ALL=C sort | xargs sha256sum; }

setup:
	@bash scripts/setup.sh

build: setup
	@# the source space is src/, as for catkin_make; a build/ configured from
	@# another source folder (the root, before) cannot be reused: start it anew
	@grep -qs "^CMAKE_HOME_DIRECTORY:INTERNAL=$(ROOT)/src$$" build/CMakeCache.txt || rm -rf build
	@mkdir -p build
	@# configured when what a configure reads changed (CONFIGURED_BY), another
	@# configure (catkin_make's, CMake's own re-run) wrote the cache since
	@# ours, or the devel space's set-up files are gone; 5 s saved otherwise
	@want=$$($(CONFIGURED_BY) | sha256sum); \
	if [ "$$(cat build/.configured 2>/dev/null)" != "$$want" ] || \
	   [ build/CMakeCache.txt -nt build/.configured ] || [ ! -f devel/env.sh ] || \
	   [ ! -f devel/setup.bash ]; then \
	  rm -f build/.configured; \
	  $(CONFIGURE) >build/configure.log 2>&1 || { cat build/configure.log; exit 1; }; \
	  echo "$$want" >build/.configured; \
	fi
	@$(MAKE) --no-print-directory -C build -j$(JOBS) >build/build.log 2>&1 || { tail -50 build/build.log; exit 1; }
	@echo "build: devel space in $(ROOT)/devel (source devel/setup.bash)"

# The install space, as `catkin_make install` makes it (README: "Building with catkin_make").
install: build
	@$(MAKE) --no-print-directory -C build -j$(JOBS) install >build/install.log 2>&1 || \
	  { tail -50 build/install.log; exit 1; }
	@echo "install: install space in $(ROOT)/install (source install/setup.bash)"

demo: build
	@$(ENV) bash scripts/demo.sh $(DEMO_ARGS)

# The whole suite and, meanwhile, ruff and mypy (make lint, its report after
# the tests'): both run whatever the other found, and either failing fails
# the target.
test: build
	@lint_log=$$(mktemp); trap 'rm -f "$$lint_log"' EXIT; \
	$(MAKE) --no-print-directory lint >"$$lint_log" 2>&1 & lint=$$!; \
	status=0; $(PYTEST) $(TEST_PATHS) $(TEST_ARGS) || status=1; \
	wait $$lint || status=1; cat "$$lint_log"; exit $$status

# The ROS-free tests alone: no roscore, no nodes, no catkin_make (tests/conftest.py marks the others).
test-fast: build
	@$(PYTEST) -m "not ros and not slow" $(TEST_PATHS) $(TEST_ARGS)

lint: setup
	@status=0; \
	echo "lint: ruff check $(RUFF_PATHS)"; $(ROOT)/.venv/bin/ruff check $(RUFF_PATHS) || status=1; \
	echo "lint: mypy $(MYPY_PATHS)"; $(ROOT)/.venv/bin/mypy $(MYPY_PATHS) || status=1; \
	exit $$status

# Regenerate the lock requirements.txt from requirements.in and check it (needs PyPI).
lock: setup
	@bash scripts/lock.sh $(LOCK_ARGS)

bench: build
	@mkdir -p bench/results
	@$(ENV) $(PY) bench/run.py --out bench/results $(BENCH_ARGS)

clean:
	rm -rf build devel install
