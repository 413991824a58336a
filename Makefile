# rayviz: `make demo` and `make test` each set up .venv themselves.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test setup clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test,fast,bench]"
	@# The project's bytecode, as a non-editable install has it: `rayviz show` then does not compile
	@# ~160 modules at each launch where PYTHONDONTWRITEBYTECODE is set (a few tenths of a second).
	$(BIN)/python -m compileall -q raycaster viz lessons > /dev/null
	@# Compile the numba kernels once now (cached on disk), not during the first big build.
	$(BIN)/python -m raycaster.warmup || echo "rayviz: the warm-up failed; the first big build compiles instead"
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/rayviz demo

test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis
