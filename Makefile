# The README's commands: `make reproduce` (paper figures + REPORT.md), `make test` and `make site` (the course
# as a website in build/site/, from the executed notebooks that the other two leave in build/executed/).
# Each creates .venv from requirements-lock.txt the first time, and again when the lock changes.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-from-lock

LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings/overrides.json

.PHONY: reproduce test site lint sync lock

$(STAMP): requirements-lock.txt pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements-lock.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# git tracks each notebook's .py (jupytext percent format); its .ipynb pair is written here, ignored by
# git, so outputs saved from JupyterLab never show in git status. An existing pair keeps its outputs.
NOTEBOOK_PAIRS := $(patsubst %.py,%.ipynb,$(wildcard notebooks/[0-9][0-9]_*.py))
notebooks/%.ipynb: notebooks/%.py $(STAMP)
	$(BIN)/jupytext --quiet --sync $<
	touch $@

# JupyterLab in .venv opens the notebooks' .py sources as notebooks (jupytext's viewer) on a double click
$(LAB_SETTINGS): jupyter/overrides.json $(STAMP)
	mkdir -p $(dir $@)
	cp jupyter/overrides.json $@

reproduce: $(STAMP) $(LAB_SETTINGS) $(NOTEBOOK_PAIRS)
	STLREACH_FIDELITY=paper $(BIN)/python -m stlreach_lite reproduce

# each notebook's cell time budget is in its metadata (execution.timeout), sized for a loaded machine; the
# second pass builds the website from the outputs the first one kept and opens its pages in Chromium
# (STLREACH_SITE_CHECK=required: it fails, rather than skips, without them)
test: $(STAMP) $(LAB_SETTINGS) $(NOTEBOOK_PAIRS)
	STLREACH_FIDELITY=fast $(BIN)/python -m pytest -n 2 --dist loadgroup --nbmake --durations=25 \
	  --ignore=tests/test_site.py tests notebooks
	STLREACH_FIDELITY=fast STLREACH_SITE_CHECK=required $(BIN)/python -m pytest --durations=5 tests/test_site.py

# the paper fidelity's outputs where `make reproduce` left them, else the fast ones `make test` left
site: $(STAMP)
	$(BIN)/python -m stlreach_lite site

lint: $(STAMP)
	$(BIN)/ruff check stlreach_lite tests notebooks benchmarks

# refresh every .ipynb pair from its .py now (make test and make reproduce do it for pairs older than their .py)
sync: $(STAMP)
	$(BIN)/jupytext --sync notebooks/*.py

# regenerate the lock from a clean venv after changing pyproject.toml's dependencies
lock:
	rm -rf build/lock-venv && $(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet ".[all]"
	( echo "# Exact versions from a clean Python 3.11 venv: pip install -r requirements-lock.txt, then pip install --no-deps -e ."; \
	  echo "# Regenerate: make lock (after editing pyproject.toml's dependencies)."; \
	  build/lock-venv/bin/python -m pip freeze --all --exclude-editable \
	    | grep -v -E "^(pip|stlreach-lite)( |==)" | sed 's/^torch==\([0-9.]*\)+cpu/torch==\1/' ) > requirements-lock.txt
