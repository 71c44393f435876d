VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
OUT ?= out/demo

.PHONY: demo test bench install install-test clean

$(VENV)/bin/activate:
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

install: $(VENV)/bin/activate
	$(PIP) install --quiet -e .

install-test: $(VENV)/bin/activate
	$(PIP) install --quiet -e ".[test]"

demo: install
	$(VENV)/bin/uvms reproduce --quick --out $(OUT)

test: install-test
	$(PY) -m pytest -q

bench: install-test
	$(VENV)/bin/uvms bench

clean:
	rm -rf $(VENV) out build src/*.egg-info
