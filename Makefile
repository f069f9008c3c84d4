# fricobs: the README's two commands are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
FRICOBS := $(BIN)/fricobs

.PHONY: run test lint bench clean install dev

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.installed

install: $(VENV)/.installed
dev: $(VENV)/.installed-dev

## run: the main job on the packaged default config (thesis figure 4.13)
run: $(VENV)/.installed
	$(FRICOBS) critical-gain
	$(FRICOBS) simulate -o results/default.h5 --plot

## test: install the dev extras and run the whole suite
test: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -q

## bench: fricobs against plain scipy.integrate.solve_ivp scripts, side by side
bench: $(VENV)/.installed-dev
	$(BIN)/python bench/run.py

lint: $(VENV)/.installed-dev
	$(BIN)/ruff check src tests

clean:
	rm -rf results build dist src/*.egg-info .pytest_cache .ruff_cache
