# railcomfort — two-command quick start:
#   make serve   create the environment, install, start the dashboard at http://127.0.0.1:8000
#   make test    install what the tests need (system packages included) and run the whole suite
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
HOST   ?= 127.0.0.1
PORT   ?= 8000
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba-cache

.PHONY: venv install install-test system-deps serve test lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed pyproject.toml
	$(PIP) install -q -e '.[test]'
	touch $@

venv install: $(VENV)/.installed

install-test: $(VENV)/.installed-test

system-deps:
	bash scripts/system-deps.sh

serve: $(VENV)/.installed
	$(VENV)/bin/railcomfort serve --host $(HOST) --port $(PORT)

test: system-deps $(VENV)/.installed-test
	$(VENV)/bin/ruff check backend tests benchmarks scripts docs
	$(VENV)/bin/ruff format --check backend tests benchmarks scripts docs
	$(PY) -m pytest -q

lint: $(VENV)/.installed-test
	$(VENV)/bin/ruff check backend tests benchmarks scripts docs
	$(VENV)/bin/ruff format --check backend tests benchmarks scripts docs

bench: $(VENV)/.installed-test
	$(PY) benchmarks/single_run.py
	$(PY) benchmarks/seed_study.py

clean:
	rm -rf $(VENV) .numba-cache .pytest_cache .ruff_cache
