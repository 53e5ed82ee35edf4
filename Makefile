# jetshape: `make demo` runs the paper's robust case, `make test` runs every test.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BUILD  := build

.PHONY: demo test pytest ctest target-test example-firmware build-step-test sanitize fuzz size bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

CC      ?= cc
C_FLAGS := -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror

demo: $(STAMP)
	$(VENV)/bin/jetshape solve examples/paper_case1_robust.toml
	$(VENV)/bin/jetshape generate examples/paper_case1_robust.toml -o $(BUILD)/demo
	$(CC) $(C_FLAGS) -Ifirmware -Iexamples -I$(BUILD)/demo -o $(BUILD)/demo/demo \
	  examples/demo/demo.c $(BUILD)/demo/pc1r_table.c $(wildcard firmware/jet_*.c)
	$(BUILD)/demo/demo
	$(VENV)/bin/jetshape report examples/paper_case1_robust.toml -o $(BUILD)/report

test: pytest fuzz sanitize build-step-test target-test example-firmware ctest

pytest: $(STAMP)
	$(PY) -m pytest -q

ctest: $(STAMP)
	cmake -S host_tests -B $(BUILD)/host_tests -DJETSHAPE_PYTHON=$(abspath $(PY))
	cmake --build $(BUILD)/host_tests --parallel 2
	ctest --test-dir $(BUILD)/host_tests --output-on-failure

target-test: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) host_tests/run-target-tests

# The bare-metal example under QEMU: its printed edges must equal the manifest's.
example-firmware: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) examples/firmware/run-example

# jetshape_add_table regenerates when the spec, a template or the generator changes, and only then.
build-step-test: $(STAMP)
	JETSHAPE_PYTHON=$(abspath $(PY)) firmware/cmake/test-jetshape-add-table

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
