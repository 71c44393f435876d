VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
OUT ?= out/demo
# the exact versions this repository is tested with (pyproject.toml gives the ranges); torch is its
# CPU-only build on Linux (+cpu, no CUDA packages), from a wheel folder (PIP_FIND_LINKS) or PyTorch's
# CPU index (PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cpu)
CONSTRAINTS := -c constraints.txt

.PHONY: demo test lint bench docs install install-demo install-test install-docs lock clean

$(VENV)/bin/activate:
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

install: $(VENV)/bin/activate
	$(PIP) install --quiet $(CONSTRAINTS) -e .

# the core and the figures and reports of the reproduction (the viz extra)
install-demo: $(VENV)/bin/activate
	$(PIP) install --quiet $(CONSTRAINTS) -e ".[viz]"

# every extra the tests exercise, pytest and the linters (the test extra; rl's torch CPU-only, and
# a CUDA package in the venv is an error: a CUDA torch costs gigabytes and CI has no GPU)
install-test: $(VENV)/bin/activate
	$(PIP) install --quiet $(CONSTRAINTS) -e ".[test]"
	@if $(PIP) list 2>/dev/null | grep -qi '^nvidia-'; then \
	  echo "make: nvidia-* packages in $(VENV): torch is not the CPU-only build (constraints.txt)" >&2; exit 1; fi

# after upgrading a package in the .venv (and testing it): write the exact set it now holds (torch's
# +cpu pin for Linux, its plain version elsewhere)
lock:
	$(PIP) freeze --exclude-editable | grep -vi '^uvms' | sed -E \
	  's/^torch==([^+]*)\+cpu$$/torch==\1+cpu; sys_platform == "linux"\ntorch==\1; sys_platform != "linux"/' \
	  > constraints.txt

demo: install-demo
	$(VENV)/bin/uvms reproduce --quick --out $(OUT) --force

# ruff (the rules of pyproject.toml) and mypy (its strict set and baseline); the formatter's
# check joins them once the tree is formatted (ruff format --check)
lint: install-test
	$(VENV)/bin/ruff check src tests examples tools
	$(VENV)/bin/ruff format --check src tests examples tools
	$(VENV)/bin/mypy

# the kernels compile once (on both cores, at the program's -O1) before the tests, which then run in two processes
# (pytest-xdist, one file per process at a time, so a file's shared fixtures are built once)
test: install-test lint
	$(PY) -c "from uvms.compilation import use_program_opt_level as o; o(); from uvms.cli.common import compile_notice; compile_notice(warm=True)"
	$(PY) -m pytest -q -n 2 --dist loadfile --durations=15

install-docs: $(VENV)/bin/activate
	$(PIP) install --quiet $(CONSTRAINTS) -e ".[docs]"

# the documentation site, into site/ (MkDocs; the reference pages are generated from the source
# by tools/docs_pages.py); --strict: a broken link, a docstring that does not parse or a public
# name without a docstring fails the build
docs: install-docs
	$(VENV)/bin/mkdocs build --strict

bench: install-test
	$(VENV)/bin/uvms bench

clean:
	rm -rf $(VENV) out build site src/*.egg-info
