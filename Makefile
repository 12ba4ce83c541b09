# Two commands do everything on a fresh machine:  make run   and   make test
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed

.PHONY: run test paper sdre bench docs install clean

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	# The CPU build of torch first: an unpinned torch would pull a multi-GB CUDA build.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e ".[train,control,sweep,test]"
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)   ## the main job: the paper's simulations, the SDRE cases, then the default training run
	$(PY) -m studies.paper --out results/paper
	$(PY) -m studies.sdre_cases --out results/sdre
	$(PY) train.py --out results/train

paper: $(STAMP)
	$(PY) -m studies.paper --out results/paper

# Every docs script (docs/_scripts/<page>.py), from committed data only (seconds). A script that
# is not there is named and skipped.
DOCS_SCRIPTS := paper envs sdre robustness curves time_to_sdre mpc_speed benchmark agents_page optimal speed tuning residual_probes

docs: $(STAMP)   ## rewrite every generated block of README.md and docs/ from the committed data
	@for s in $(DOCS_SCRIPTS); do \
	  if [ -f docs/_scripts/$$s.py ]; then \
	    echo "$(PY) docs/_scripts/$$s.py"; $(PY) docs/_scripts/$$s.py || exit 1; \
	  else echo "docs/_scripts/$$s.py: not in this tree, skipped"; fi; \
	done

test: $(STAMP)
	$(PY) -m pytest -q -n 2

bench: $(STAMP)   ## speed benchmark against the previous revisions (~15 min): studies/benchmarks/results.json, then docs/speed.md
	$(PY) -m studies.benchmarks.run
	$(PY) docs/_scripts/speed.py

clean:
	rm -rf $(VENV) results .pytest_cache
