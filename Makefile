# Quickstart targets. Each creates .venv when missing and installs what it needs.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.mpeg4fa-installed

.PHONY: demo test check bench clean

$(STAMP): pyproject.toml mpeg4fa/_version.py setup.py mpeg4fa/codecs/fba/_fbacore.c mpeg4fa/table/_fapformat.c
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,plot,render,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) tools/demo.py

# One OpenBLAS thread in every process the suite starts: nothing in it does linear algebra, and the pool
# spins for ~0.1 s of CPU each time numpy is imported (tests/test_startup.py checks the CLI's own setting).
test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 PYTHONDONTWRITEBYTECODE= PYTHONPYCACHEPREFIX=$(abspath $(VENV))/pycache $(PY) -m pytest -q -n auto --dist loadgroup

# Lint, format and types: the same pinned ruff and mypy (the dev extra) on every machine.
check: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) -m tools.bench

clean:
	rm -rf $(VENV) examples/out build dist *.egg-info
