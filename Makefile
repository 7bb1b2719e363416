# Every target installs what it needs into .venv first (fresh machine: Python + a C compiler).
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BOOMS ?= 1 2 3 4

.PHONY: install run test generate check-generated bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/flexaero reproduce --out results

test: $(STAMP)
	$(BIN)/python -m pytest -q

generate: $(STAMP)
	$(BIN)/flexaero generate --booms $(BOOMS) --out generated

check-generated: $(STAMP)
	$(BIN)/python -m derive.check

bench: $(STAMP)
	$(BIN)/flexaero bench

clean:
	rm -rf $(VENV) results build src/*.egg-info .pytest_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
