# Two entry points (see README): `make reproduce` and `make test`; `make lab` and `make html` to read.
# Each creates .venv from environment.txt when it is missing or older than it.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
NOTEBOOKS := $(sort $(wildcard notebooks/*.ipynb))
HTML_DIR  := build/html
# `make lab LAB_ARGS="--no-browser --port 8899"` passes options to JupyterLab; as root (a
# container) it needs --allow-root
LAB_ARGS ?=
LAB_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root)

.PHONY: reproduce test bench notebooks venv lab html browser check-lab-save model-ensemble heldout
# `make reproduce FRESH=1` runs every seed of the ensemble again instead of reusing the rows
# whose model key matches (docs/model.md section 8)
FRESH ?=

venv: $(STAMP)

# The `python3` kernel spec of the .venv is named "Python 3", as the notebooks name it, so that
# JupyterLab (`make lab`) saves a notebook without rewriting its metadata (docs/notebooks.md).
$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m ipykernel install --sys-prefix --name python3 --display-name "Python 3" > /dev/null
	touch $(STAMP)

## reproduce: regenerate data, execute every notebook in place, write figures and tables
reproduce: $(STAMP)
	$(PY) -m tofmap reproduce --out data $(if $(FRESH),--fresh)
	$(PY) tools/run_notebooks.py $(NOTEBOOKS)

## test: the lint (ruff, pyproject.toml), unit and property tests, the docstring examples of
## the package, the README's examples, the `make html` pages in headless Chromium offline,
## then every notebook under strict nbval (no server is started)
test: $(STAMP) browser
	$(VENV)/bin/ruff check lib tests tools
	$(PY) -m pytest -n 2 --dist loadscope tests lib/tofmap notebooks --doctest-modules \
	    --nbval --nbval-cell-timeout=300

## lab: JupyterLab on notebooks/, with this project's .venv as the `python3` kernel
## (JUPYTER_PATH puts the .venv's kernel spec before any user-wide `python3` one)
lab: $(STAMP)
	JUPYTER_PATH="$(CURDIR)/$(VENV)/share/jupyter" PATH="$(CURDIR)/$(VENV)/bin:$$PATH" \
	    $(PY) -m jupyter lab --ServerApp.root_dir="$(CURDIR)/notebooks" $(LAB_ROOT) $(LAB_ARGS)

## html: the executed notebooks as static HTML pages in build/html (outputs as stored, no
## kernel), with MathJax beside them: they need no internet (tools/build_html.py)
html: $(STAMP)
	$(PY) tools/build_html.py --out $(HTML_DIR) $(NOTEBOOKS)

## check-lab-save: open and save every notebook in JupyterLab (headless Chromium) and say
## whether a save rewrote any of them (about 20 s a notebook, so not part of `make test`)
check-lab-save: $(STAMP) browser
	$(PY) tools/check_lab_save.py $(NOTEBOOKS)

## browser: Debian's Chromium for the offline page tests (tests/project/test_html.py), when it
## is missing and can be installed (root, apt-get: about a minute); otherwise nothing, and
## those tests skip, saying why
browser:
	@if command -v chromium > /dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get > /dev/null 2>&1; then \
	    echo "installing Debian's chromium for tests/project/test_html.py"; \
	    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	        chromium > /dev/null 2>&1; } || echo "chromium not installed: the page tests will skip"; \
	else echo "no chromium, and no apt-get as root to install it: the page tests will skip"; fi

## model-ensemble: the record of changes and the what-ifs (data/results_variants.csv), then the
## model ensemble over every documented range (data/robustness_*): about half an hour of CPU,
## so not part of `make reproduce`; a test checks the stored files' inputs hash against the code
model-ensemble: $(STAMP)
	$(PY) -m tofmap.paper.variants
	$(PY) -m tofmap.paper.robustness

## heldout: the held-out check: a fresh block of seeds, drawn now, against the stated shares
## (tests/paper/test_heldout.py; about 10 minutes on two cores)
heldout: $(STAMP)
	TOFMAP_HELDOUT=1 $(PY) -m pytest -q -s tests/paper/test_heldout.py

## bench: speed of the criteria and methods against the tools users would pick instead
bench: $(STAMP)
	$(PY) -m pip install --quiet -r benchmarks/requirements.txt
	$(PY) benchmarks/bench.py
