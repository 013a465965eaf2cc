# Two commands do all set-up on a fresh machine with python3 and make:
#   make run    reproduce the paper into results/ (creates .venv on first use)
#   make test   lint, type-check, run the whole test suite and build the docs
#   make docs   build the documentation into docs/_build/html (warnings are errors)
#   make lock   re-resolve requirements.lock (the exact versions `make run`/`make test` install)
#               to the newest that pyproject.toml's ranges allow; run `make test` after it
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

LOCK := requirements.lock
TOOLS := .venv-tools

.PHONY: run test docs bench lock clean

# The venv holds exactly the versions in $(LOCK) (pip reads it as a constraints file);
# pyproject.toml keeps open ranges for people installing magfin into their own environment.
$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e '.[dev]'
	@# compile numba's kernels into its cache, the serial batch kernel and the closed loop ahead
	@# of time (a small sweep or reproduce then never imports numba; without a C compiler runs
	@# use the JIT), and magfin's
	@# modules to bytecode, now: no run pays the JIT, nor (where PYTHONDONTWRITEBYTECODE is
	@# set) compiling magfin's sources
	$(BIN)/python -m magfin.integrate.warm
	$(BIN)/python -m compileall -q src
	touch $(STAMP)

lock:
	$(PYTHON) -m venv $(TOOLS)
	$(TOOLS)/bin/python -m pip install --quiet --upgrade uv
	$(TOOLS)/bin/uv pip compile pyproject.toml --extra dev --python-version 3.11 --upgrade \
		-o $(LOCK)

run: $(STAMP)
	$(BIN)/magfin reproduce --out results --force

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/pytest -n 2 --dist loadfile
	$(MAKE) docs

docs: $(STAMP)
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@# offline: no page may load a script from a CDN (MathJax is bundled)
	@! grep -rlE 'src="https?://' docs/_build/html --include=*.html || \
		(echo "docs: a page loads a script from the network" && exit 1)

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) $(TOOLS) results .pytest_cache .mypy_cache .ruff_cache docs/_build docs/api \
		docs/auto_tutorial docs/sg_execution_times.rst
