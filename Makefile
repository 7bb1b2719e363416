# Every target installs what it needs into .venv first (fresh machine: Python + a C compiler).
# The package is built as a wheel and installed from it, so `make test` and `make run` exercise
# what users install; the stamp is rebuilt whenever a packaged file changes.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# `make run` needs the package and its runtime dependencies only (no pytest, slycot, dask):
# its own environment, so that the test extra of `make test` is not part of it.
RUN_VENV ?= .venv-run
RUN_STAMP := $(RUN_VENV)/.installed
BOOMS ?= 1 2 3 4
SPATIAL_BOOMS ?= 1 2 4 6
PACKAGED := pyproject.toml setup.py README.md \
	$(shell find src derive generated -type f -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: install wheel run test docs generate check-generated bench clean

# Bytecode is written as modules are first imported, whatever the environment says: a run
# imports about 3400 of the test venv's 11 800 modules, so compiling every one at install
# (compileall on both cores: 30 s) cost more than compiling the ones used, once each.
unexport PYTHONDONTWRITEBYTECODE

# The wheel into venv $(1) with the extra $(2) (empty: the runtime only), then the stamp.
# pip would byte-compile every file at install, one after another (above: on first import).
define install_wheel
	test -x $(1)/bin/python || $(PY) -m venv $(1)
	$(1)/bin/python -m pip install -q --upgrade pip
	rm -rf dist build
	$(1)/bin/python -m pip wheel -q --no-deps -w dist .
	$(1)/bin/python -m pip uninstall -q -y flexaero-sym
	$(1)/bin/python -m pip install -q --no-compile "$$(ls dist/flexaero_sym-*.whl)$(2)"
	touch $(1)/.installed
endef

$(STAMP): $(PACKAGED)
	$(call install_wheel,$(VENV),[test])

$(RUN_STAMP): $(PACKAGED)
	$(call install_wheel,$(RUN_VENV),)

install: $(STAMP)

wheel: $(STAMP)
	@ls dist/*.whl

run: $(RUN_STAMP)
	$(RUN_VENV)/bin/flexaero reproduce --out results

# From a temporary folder: the tests import the installed package, never the source tree.
# Over every core and one more (pytest-xdist; a test file stays on one worker, so its module fixtures are
# built once; files go out in the order of tests/conftest.py, slowest first); TEST_WORKERS=0
# runs in one process. PYTEST_ARGS: more pytest arguments (e.g. -m "not generation" leaves out
# the renderings that `make check-generated` repeats in full; .ci/run runs everything).
# One worker more than the CPUs: about a sixth of a worker's time the suite waits (for another
# process's compile of the same library, the browser, dask clusters, subprocesses), and the
# extra worker fills it: on 2 CPUs 3 workers ran 220 s against 230 s, and 219.5 s against 223 s.
TEST_WORKERS ?= $(shell $(PY) -c "import os; print((os.cpu_count() or 1) + 1)")
PYTEST_ARGS ?=
test: $(STAMP)
	cd "$$(mktemp -d)" && "$(CURDIR)/$(BIN)/python" -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder "$(CURDIR)/tests" $(PYTEST_ARGS)

# The documentation site into docs/_build/html; every warning is an error. The gallery runs
# every script of examples/ (their figures are part of the site), two at a time (joblib);
# the pages are read and written on every core (-j auto): 100 s -> 64 s from clean.
docs: $(STAMP)
	$(BIN)/python -m pip install -q "$$(ls dist/flexaero_sym-*.whl)[docs]"
	MPLBACKEND=Agg $(BIN)/python -m sphinx -j auto -W --keep-going -b html docs docs/_build/html

# SPATIAL=1: the 3-D model (generated/spatial_booms_N/) instead of the planar one.
generate: $(STAMP)
	$(BIN)/flexaero generate --booms $(if $(SPATIAL),$(SPATIAL_BOOMS) --spatial,$(BOOMS)) --out generated

# Byte-for-byte check of every committed model, sensitivity kernels included (the suite
# checks the model part; this adds the ~10x slower sensitivity part), in parallel. SymPy reads
# its cache size at import: 10^5 entries instead of 10^3 keep what the CSE of each kernel
# recomputes from the previous ones (~10 % less CPU, the same bytes).
check-generated: $(STAMP)
	SYMPY_CACHE_SIZE=100000 $(BIN)/python -m derive.check

bench: $(STAMP)
	$(BIN)/python bench/flexaero_bench.py --json bench/bench.json $(ARGS)

clean:
	rm -rf $(VENV) $(RUN_VENV) results build dist src/*.egg-info .pytest_cache docs/_build docs/_generated docs/gallery
	find . -name __pycache__ -prune -exec rm -rf {} +
