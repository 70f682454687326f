# Two commands do everything on a fresh machine (Python 3.11 and make are all they need):
#   make demo   install into .venv, then build every table and figure offline, and the report
#   make test   install into .venv, then run the test suite
VENV ?= .venv
PY := $(VENV)/bin/python
CORES ?= 2
TARGET ?= all

.PHONY: install demo test test-fast lint bench clean-results

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	python3.11 -m venv $(VENV) 2>/dev/null || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

demo: install
	$(VENV)/bin/snakemake -c$(CORES) $(TARGET)
	$(VENV)/bin/snakemake -c$(CORES) $(TARGET) --report results/report.html

test: install
	$(PY) -m hab.sim.compile   # numba kernels compiled once, so both test workers load them from cache
	$(PY) -m pytest -n 2 --durations=15

test-fast: install
	$(PY) -m hab.sim.compile
	$(PY) -m pytest -n 2 -m 'not slow'

lint: install
	$(VENV)/bin/snakemake --lint

bench: install
	$(PY) -m benchmarks.run

clean-results:
	rm -rf results .snakemake/incomplete
