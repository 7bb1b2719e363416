# Every target installs what it needs into .venv first (fresh machine: Python + a C compiler).
# The package is built as a wheel and installed from it, so `make test` and `make run` exercise
# what users install; the stamp is rebuilt whenever a packaged file changes.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BOOMS ?= 1 2 3 4
SPATIAL_BOOMS ?= 1 2 4 6
PACKAGED := pyproject.toml setup.py README.md \
	$(shell find src derive generated -type f -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: install wheel run test docs generate check-generated bench clean

$(STAMP): $(PACKAGED)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	rm -rf dist build
	$(BIN)/python -m pip wheel -q --no-deps -w dist .
	$(BIN)/python -m pip uninstall -q -y flexaero-sym
	$(BIN)/python -m pip install -q "$$(ls dist/flexaero_sym-*.whl)[test]"
	touch $(STAMP)

install: $(STAMP)

wheel: $(STAMP)
	@ls dist/*.whl

run: $(STAMP)
	$(BIN)/flexaero reproduce --out results

# From a temporary folder: the tests import the installed package, never the source tree.
test: $(STAMP)
	cd "$$(mktemp -d)" && "$(CURDIR)/$(BIN)/python" -m pytest -q "$(CURDIR)/tests"

# The documentation site into docs/_build/html; every warning is an error. The gallery runs
# every script of examples/ (their figures are part of the site).
docs: $(STAMP)
	$(BIN)/python -m pip install -q "$$(ls dist/flexaero_sym-*.whl)[docs]"
	MPLBACKEND=Agg $(BIN)/python -m sphinx -W --keep-going -b html docs docs/_build/html

# SPATIAL=1: the 3-D model (generated/spatial_booms_N/) instead of the planar one.
generate: $(STAMP)
	$(BIN)/flexaero generate --booms $(if $(SPATIAL),$(SPATIAL_BOOMS) --spatial,$(BOOMS)) --out generated

# Byte-for-byte check of every committed model, sensitivity kernels included (the suite
# checks the model part; this adds the ~10x slower sensitivity part), in parallel.
check-generated: $(STAMP)
	$(BIN)/python -m derive.check

bench: $(STAMP)
	$(BIN)/python bench/flexaero_bench.py --json bench/bench.json $(ARGS)

clean:
	rm -rf $(VENV) results build dist src/*.egg-info .pytest_cache docs/_build docs/_generated docs/gallery
	find . -name __pycache__ -prune -exec rm -rf {} +
