# jetshape: `make demo` runs the paper's robust case, `make check` the quick tests, `make test` every test.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BUILD  := build

.PHONY: demo check test pytest pytest-quick pytest-other-blas ctest target-test example-firmware build-step-test consumer-test dialect-matrix sanitize fuzz size bench clean

# Editable install: the venv runs this checkout's generator, templates and runtime.
# Exact versions from constraints.txt; pyproject.toml has the ranges a user's pip may pick from.
$(STAMP): pyproject.toml constraints.txt firmware/cmake/VERSION
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test,report,basilisk]'
	touch $(STAMP)

CC      ?= cc
C_FLAGS := -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror

demo: $(STAMP)
	$(VENV)/bin/jetshape solve examples/paper_case1_robust.toml
	$(VENV)/bin/jetshape generate examples/paper_case1_robust.toml -o $(BUILD)/demo
	$(CC) $(C_FLAGS) -Ifirmware -Iexamples/firmware -I$(BUILD)/demo -o $(BUILD)/demo/demo \
	  examples/demo/demo.c $(BUILD)/demo/pc1r_table.c $(wildcard firmware/jet_*.c)
	$(BUILD)/demo/demo
	$(VENV)/bin/jetshape report examples/paper_case1_robust.toml -o $(BUILD)/report

# A step whose tool is missing prints one SKIPPED line (host_tests/need-tools.sh);
# with JETSHAPE_REQUIRE_ALL_TOOLS=1 (set by .ci/run) it fails instead. Every step
# runs even after one fails; scripts/run-steps prints each one's result and time.
# One verification cache for every step (docs/resolve.md): the [onboard] envelope of a spec is
# checked once, not again by each build directory, the consumer's wheel included.
export JETSHAPE_CACHE_DIR ?= $(abspath $(BUILD)/cache)
# Each lookup and check of that cache is a line here; scripts/run-steps counts them per step.
export JETSHAPE_CACHE_LOG ?= $(abspath $(BUILD)/cache.log)

TEST_STEPS  := pytest fuzz sanitize build-step-test target-test example-firmware consumer-test ctest dialect-matrix
CHECK_STEPS := pytest-quick

test: $(STAMP)
	@MAKE="$(MAKE)" scripts/run-steps $(TEST_STEPS)

check: $(STAMP)
	@MAKE="$(MAKE)" scripts/run-steps $(CHECK_STEPS)

# pytest-xdist spreads the tests over the cores; `slow` marks the long numerical sweeps.
PYTEST_JOBS ?= auto
pytest: $(STAMP)
	$(PY) -m pytest -q -n $(PYTEST_JOBS) --durations=25

pytest-quick: $(STAMP)
	$(PY) -m pytest -q -n $(PYTEST_JOBS) -m "not slow" --durations=15

# The numerical tests again with OpenBLAS forced to another kernel family than this
# machine's (testing/jetshape_testing/other_blas.py): no result or ship/refuse decision may hang on rounding.
pytest-other-blas: $(STAMP)
	core=$$(PYTHONPATH=testing $(PY) -m jetshape_testing.other_blas) && \
	OPENBLAS_CORETYPE=$$core PYTHONPATH=testing $(PY) -m jetshape_testing.other_blas --check && \
	OPENBLAS_CORETYPE=$$core $(PY) -m pytest -q -m numerical -n $(PYTEST_JOBS)

ctest: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) host_tests/run-host-tests

target-test: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) host_tests/run-target-tests

# The example firmware on the host and under QEMU, against this checkout's jetshape:
# its printed edges must equal the manifest's, its re-solved times the scaled ones.
example-firmware: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) examples/firmware/run-example

# The wheel in a fresh venv outside the checkout: the command line, and the example
# firmware as an outside CMake project with find_package (host and QEMU).
consumer-test:
	PYTHON=$(PYTHON) examples/firmware/consumer-test

# jetshape_add_table regenerates when the spec, a template or the generator changes, and only then.
build-step-test: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) firmware/cmake/test-jetshape-add-table

# The runtime and the generated C of the demo (double, float) and of a two-structure re-solver,
# compiled under every -std from c99 to gnu17 and none, by gcc, clang and arm-none-eabi-gcc,
# and as C++17 by g++ and clang++ (docs/firmware.md, "Compilers and dialects").
dialect-matrix: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) host_tests/build-dialect-matrix

sanitize: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) host_tests/run_sanitized

# Bounded fuzzing of the table validator under ASan + UBSan (needs clang).
FUZZ_SECONDS ?= 60
fuzz: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) fuzz/run $(FUZZ_SECONDS)

size:
	bench/size

# Every benchmark; prints a table and writes bench/RESULTS.md (a few minutes).
bench: $(STAMP)
	bench/run

clean:
	rm -rf $(BUILD)
