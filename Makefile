# Quick start: `make demo` then `make test` on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The make targets keep their kernel cache in the checkout (a deterministic place for the
# tests and CI); the installed command uses the user's cache directory unless this is set.
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache
export MPLBACKEND ?= Agg
# The matrices here are tiny and the work is spread over processes: BLAS threads only contend.
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: demo test lint format bench gallery docs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	@# The editable install leaves src/ without bytecode; where PYTHONDONTWRITEBYTECODE is
	@# set nothing writes it later, and every command would compile the package's sources
	@# (a tenth of the start-up of `creepgroan simulate`). Python checks each file against
	@# its source, so an edited module is compiled afresh, never run stale.
	$(BIN)/python -m compileall -q src
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	@# First run on a machine: compile every kernel now, on all cores (cached afterwards);
	@# it prints the seconds it took.
	$(BIN)/creepgroan warmup
	$(BIN)/creepgroan simulate idealized-brake --speed 0.2 --pressure 9 --duration 2 \
	    --out out/idealized-brake.nc --plots out/idealized-brake
	$(BIN)/creepgroan map idealized-brake --speed 0.05:1.0:60 --pressure 0:12:60 \
	    --out out/map.nc --plot out/map.png
	@echo "results under ./out/"

# Test processes in parallel (pytest-xdist): "auto" is one per core; whole files per
# process, so that the module-scoped fixtures are computed once, handed out longest first
# (tests/conftest.py LONGEST_FIRST; xdist's own reordering would put them last).
PYTEST_WORKERS ?= auto

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/lint-imports
	@# Compile the kernels once, one process per group, before the test processes need them.
	$(BIN)/creepgroan warmup
	@command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1 || \
	    echo "!!!!!!!! NO BROWSER: chromium + chromedriver missing, the browser tests of" \
	         "report and explore are SKIPPED (apt-get install chromium chromium-driver) !!!!!!!!"
	$(BIN)/python -m pytest -q -n $(PYTEST_WORKERS) --dist loadfile --no-loadscope-reorder

format: $(STAMP)
	$(BIN)/ruff format src tests benchmarks examples
	$(BIN)/ruff check --fix src tests benchmarks examples

bench: $(STAMP)
	$(BIN)/creepgroan warmup
	$(BIN)/python benchmarks/bench_startup.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_map.py

gallery: $(STAMP)
	$(BIN)/python examples/gallery.py out/gallery

# The API reference (HTML) from the docstrings, under out/api/; not part of `make test`.
docs: $(STAMP)
	$(BIN)/python -m pip install -q -e '.[docs]'
	$(BIN)/pdoc --docformat numpy --output-directory out/api $$($(BIN)/python -c \
	    "import pkgutil, creepgroan; print(' '.join(['creepgroan'] + [m.name for m in \
	    pkgutil.walk_packages(creepgroan.__path__, 'creepgroan.') if not any(p.startswith('_') \
	    for p in m.name.split('.')[1:]) and not m.name.startswith('creepgroan.cli')]))")
	@echo "API reference: out/api/index.html"

clean:
	rm -rf $(VENV) out .numba_cache build src/*.egg-info
