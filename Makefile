# wingfield: `make demo` flies the paper's scenarios, `make test` runs the whole suite.
# Both create the virtual environment they need from scratch.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: help install dev demo test lint format clean

help:
	@echo "make demo    - install, fly the built-in paper scenarios, write figures to $(OUT)/"
	@echo "make test    - install with the dev extras and run the whole test suite"
	@echo "make lint    - ruff check, ruff format --check and mypy on src/"
	@echo "make clean   - remove the virtual environment and outputs"

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# --no-compile: Python byte-compiles the modules it imports on first import; compiling
# every module of every dependency at install time takes longer (13 s of 37 s here).
$(VENV)/.installed: pyproject.toml | $(BIN)/activate
	$(BIN)/python -m pip install --quiet --no-compile -e .
	@touch $@

$(VENV)/.dev-installed: pyproject.toml | $(BIN)/activate
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev]'
	@touch $@ $(VENV)/.installed

install: $(VENV)/.installed

dev: $(VENV)/.dev-installed

demo: install
	$(BIN)/wingfield demo --out $(OUT)

test: dev
	$(BIN)/python -m pytest -q -n 2

lint: dev
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests
	$(BIN)/mypy

format: dev
	$(BIN)/ruff format src tests
	$(BIN)/ruff check --fix src tests

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache .hypothesis
