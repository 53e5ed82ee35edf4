# jetshape: `make demo` runs the paper's robust case, `make test` runs every test.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BUILD  := build

.PHONY: demo test pytest ctest bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/jetshape solve examples/paper_case1_robust.toml

test: pytest ctest

pytest: $(STAMP)
	$(PY) -m pytest -q

ctest: $(STAMP)
	cmake -S host_tests -B $(BUILD)/host_tests -DJETSHAPE_PYTHON=$(abspath $(PY))
	cmake --build $(BUILD)/host_tests --parallel 2
	ctest --test-dir $(BUILD)/host_tests --output-on-failure

bench: $(STAMP)
	$(PY) bench/solve_time.py

clean:
	rm -rf $(BUILD)
