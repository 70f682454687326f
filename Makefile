# Two commands do everything on a fresh machine (Python >= 3.11 and make are all they need):
#   make demo   install into .venv, then build every table and figure offline, and the report
#   make test   install into .venv, then run the test suite
VENV ?= .venv
# The first of these that is Python >= 3.11 builds the venv (override: make PYTHON=/path/to/python3.12).
PYTHON ?= $(firstword $(foreach p,python3.13 python3.12 python3.11 python3,$(if $(shell $(p) -c 'import sys; print(sys.version_info >= (3, 11))' 2>/dev/null | grep True),$(p))))
PY := $(VENV)/bin/python
CORES ?= 2
TARGET ?= all

.PHONY: install demo readme-results golden test test-fast lint bench report-check clean-results

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml constraints.txt
	@if [ -z "$(PYTHON)" ]; then echo "make: no Python >= 3.11 found (tried python3.13, python3.12, python3.11, python3); install one or run make PYTHON=/path/to/python3.11" >&2; exit 1; fi
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test]'
	$(PY) -m hab.sim.compile   # build the numba kernels into their cache (~20 s), not in the first jobs of a run
	$(PY) -m hab.agents.update_kernel   # and the learner's gradient-step kernel (~7 s)
	touch $@

# Prints its own wall time (install excluded) and the job time per stage at the end, and records
# the wall time in results/benchmarks/demo.json for `make readme-results`.
demo: install
	@start=$$(date +%s); \
	$(VENV)/bin/snakemake -c$(CORES) $(TARGET) && \
	$(VENV)/bin/snakemake -c$(CORES) $(TARGET) --report results/report.html; rc=$$?; \
	if [ $$rc -eq 0 ]; then \
	  $(PY) -m hab.report.timings --wall-s $$(( $$(date +%s) - start )) --commit "$$(git rev-parse --short HEAD 2>/dev/null)"; \
	else $(PY) -m hab.report.timings; fi; exit $$rc

# Rewrite the README's results block from the last `make demo` (results/, results/benchmarks/demo.json).
readme-results: install
	$(PY) -m hab.report.readme

# Rerun the tiny .test config and rewrite the golden tables in tests/golden/ (a change that moves
# results on purpose does this in the same commit and says why).
golden: install
	$(PY) tests/golden.py --update

test: install
	$(PY) -m hab.sim.compile   # numba kernels compiled once, so both test workers load them from cache
	$(PY) -m hab.agents.update_kernel
	$(PY) -m pytest -n 2 --durations=15

test-fast: install
	$(PY) -m hab.sim.compile
	$(PY) -m hab.agents.update_kernel
	$(PY) -m pytest -n 2 -m 'not slow'

# Mutation testing of the algorithm modules with cosmic-ray (mutation/modules.toml, docs/testing.md):
# scores and surviving mutants in results/mutation/report.md; MUTATE='binning reward' runs some.
.PHONY: mutate
mutate: install
	$(PY) -m mutation.run --jobs $(CORES) $(MUTATE)

lint: install
	$(VENV)/bin/snakemake --lint

bench: install
	$(PY) -m benchmarks.run

# Open results/report.html (after make demo) in headless Chromium: one PNG per table, figure and entry list.
report-check: install
	$(PY) -m benchmarks.report_screenshots results/report.html --out results/report-screenshots

clean-results:
	rm -rf results .snakemake/incomplete

# The workflow beyond one machine, on services of this machine (docs/cluster.md): a single-node SLURM
# cluster and a PostgreSQL server from cluster/*-up.sh (Debian packages via apt-get; run as root),
# then tests/test_cluster.py in full (CHECK_ARGS="-k ..." picks tests); prints the sacct listing, the
# study's trial table and timings.
.PHONY: cluster-check
cluster-check: install
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test,slurm,postgres]'
	PY=$(abspath $(PY)) cluster/check.sh $(CHECK_ARGS)
