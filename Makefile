# The README's two commands: `make reproduce` (paper figures + REPORT.md) and `make test`.
# Each creates .venv from requirements-lock.txt the first time, and again when the lock changes.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-from-lock

LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings/overrides.json

.PHONY: reproduce test lint sync lock

$(STAMP): requirements-lock.txt pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements-lock.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@# .gitattributes sends notebooks through this filter: saved outputs never reach a commit or git status
	-@git rev-parse --git-dir >/dev/null 2>&1 && \
	  git config filter.nbstripout.clean '"$(CURDIR)/$(BIN)/python" -m nbstripout --keep-id --extra-keys metadata.language_info' && \
	  git config filter.nbstripout.smudge cat
	touch $(STAMP)

# JupyterLab in .venv opens the notebooks' .py sources as notebooks (jupytext's viewer) on a double click
$(LAB_SETTINGS): jupyter/overrides.json $(STAMP)
	mkdir -p $(dir $@)
	cp jupyter/overrides.json $@

reproduce: $(STAMP) $(LAB_SETTINGS)
	STLREACH_FIDELITY=paper $(BIN)/python -m stlreach_lite reproduce

# each notebook's cell time budget is in its metadata (execution.timeout), sized for a loaded machine
test: $(STAMP) $(LAB_SETTINGS)
	STLREACH_FIDELITY=fast $(BIN)/python -m pytest -n 2 --dist loadgroup --nbmake tests notebooks

lint: $(STAMP)
	$(BIN)/ruff check stlreach_lite tests notebooks benchmarks

# after editing a notebooks/*.py, refresh its .ipynb pair (outputs stay cleared)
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
