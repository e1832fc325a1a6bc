# Entry point of the workspace. The README's two commands are `make demo`
# and `make test`; both set up and build first, and both are idempotent.
SHELL := /bin/bash
ROOT  := $(abspath .)
PY    := $(ROOT)/.venv/bin/python
ENV   := $(ROOT)/devel/env.sh

.PHONY: setup build demo test bench clean

setup:
	@bash scripts/setup.sh

build: setup
	@mkdir -p build && touch build/CATKIN_IGNORE
	@# configured every time: catkin finds the packages under src/ at configure time
	@cmake -S . -B build -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_DEVEL_PREFIX=$(ROOT)/devel \
	       -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF >build/configure.log 2>&1 || \
	  { cat build/configure.log; exit 1; }
	@$(MAKE) --no-print-directory -C build -j2 >build/build.log 2>&1 || { tail -50 build/build.log; exit 1; }
	@touch devel/CATKIN_IGNORE
	@echo "build: devel space in $(ROOT)/devel (source devel/setup.bash)"

demo: build
	@$(ENV) bash scripts/demo.sh $(DEMO_ARGS)

test: build
	@$(ENV) $(PY) -m pytest -q tests $(TEST_ARGS)

bench: build
	@mkdir -p bench/results
	@$(ENV) $(PY) bench/run.py --out bench/results $(BENCH_ARGS)

clean:
	rm -rf build devel
