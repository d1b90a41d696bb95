# Build/test pipeline for the PD-control course book and the pdlib package.
# Everything runs through .venv/bin/... (no activation needed).

PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
PORT   ?= 8000
STAMP  := $(VENV)/.installed
# pip's own pin is read from the single pin file, constraints.txt.
PIP_VERSION := $(shell sed -n 's/^pip==//p' constraints.txt)

# Notebook directories that actually contain notebooks (empty/missing ones are skipped).
NB_DIRS = $(strip $(foreach d,chapters appendix exercises,$(if $(shell find $(d) -name '*.ipynb' -not -path '*/.ipynb_checkpoints/*' 2>/dev/null | head -n 1),$(d))))

# SOLUTIONS=0 builds the site from the student versions of the exercises: no solution anywhere.
SOLUTIONS ?= 1
JB_FLAGS := -W -n --keep-going

.PHONY: all install student book pdf test test-py test-js test-nb test-public test-browser serve bench clean

all: book

install: $(STAMP)

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# Re-runs only when pyproject.toml, constraints.txt or package-lock.json change (or the stamp is
# missing). npm installs the browser tests' JavaScript (axe-core), pinned in package-lock.json.
$(STAMP): pyproject.toml constraints.txt package-lock.json | $(BIN)/python
	$(BIN)/python -m pip install pip==$(PIP_VERSION)
	$(BIN)/python -m pip install -c constraints.txt -e '.[test,book]'
	npm ci --no-audit --no-fund
	touch $@

# Student versions of the exercise notebooks (linked for download from each exercise page).
# Regenerated only when an exercise notebook or the generator changed.
STUDENT_STAMP := _build/student/.written
student: $(STUDENT_STAMP)

$(STUDENT_STAMP): $(wildcard exercises/*.ipynb) $(wildcard pdlib/exercises/*.py) | install
	$(BIN)/python -m pdlib.exercises student exercises -o _build/student
	touch $@

# The site in _build/html. Switching between the full and the public site starts afresh, so no
# page of one survives in the other.
book: student
ifeq ($(SOLUTIONS),0)
	@if [ "$$(cat _build/.site 2>/dev/null)" != public ]; then rm -rf _build/html _build/.doctrees; fi
	$(BIN)/python -m pdlib.exercises stage-public _build/public-src
	$(BIN)/jupyter-book build _build/public-src --path-output . $(JB_FLAGS)
	@echo public > _build/.site
else
	@if [ "$$(cat _build/.site 2>/dev/null)" = public ]; then rm -rf _build/html _build/.doctrees; fi
	$(BIN)/jupyter-book build . $(JB_FLAGS)
	@echo full > _build/.site
endif

# The PDF edition in _build/pdf/: the public course (no solutions) built as one HTML page and
# printed by Chromium once MathJax has typeset it. The next `make book` links it from every page.
pdf: student
	$(BIN)/python -m pdlib.exercises stage-public _build/pdf-src
	$(BIN)/jupyter-book build _build/pdf-src --path-output _build/pdf-build --builder singlehtml $(JB_FLAGS)
	$(BIN)/python _ext/print_pdf.py _build/pdf-build/_build/singlehtml/intro.html _build/pdf/pd-control-course.pdf

test-py: install
	$(BIN)/pytest --doctest-modules pdlib tests --ignore=tests/browser

# The lab's numeric core (_static/pdlab/core.js) under node's own test runner, against golden
# cases written from pdlib (_ext/lab_data.py); the constants the core reads are written first.
test-js: install
	$(BIN)/python _ext/lab_data.py constants _static/pdlab/constants.js
	$(BIN)/python _ext/lab_data.py goldens _build/js/goldens.json
	node --test tests/js/

test-nb: install
ifeq ($(NB_DIRS),)
	@echo "test-nb: no notebooks under chapters/ or exercises/ yet; skipping nbval"
else
	$(BIN)/pytest --nbval-lax $(NB_DIRS)
endif

# The public site (SOLUTIONS=0) must hold no solution text.
test-public: install
	$(MAKE) book SOLUTIONS=0
	$(BIN)/python -m pdlib.exercises check-site _build/html

# The built site in a real browser (Debian's chromium; skipped with the reason if it is missing,
# a failure when PDLIB_REQUIRE_BROWSER=1). Screenshots go to _build/screenshots/.
test-browser: install
	$(BIN)/pytest -rs tests/browser

# Unit tests, the lab's core under node, every notebook under nbval, the public site checked for
# solutions, the PDF edition, the strict build of the full site (left in _build/html), then that
# site and the PDF in a browser.
test: install
	$(MAKE) test-py
	$(MAKE) test-js
	$(MAKE) test-nb
	$(MAKE) test-public
	$(MAKE) publish
	@if [ -x "$${PDLIB_CHROMIUM:-/usr/bin/chromium}" ] || [ "$$PDLIB_REQUIRE_BROWSER" = 1 ]; then \
	    $(MAKE) pdf; else echo "make pdf skipped: no Chromium (the browser tests skip too)"; fi
	$(MAKE) book
	$(MAKE) test-browser

# The published course in _build/publish/ (README, "Publishing the course"): site/ (the public
# site), notebooks/ (student versions, each installing pdlib first), wheels/ and Binder's files,
# all placed as publish.yml says. The public site in _build/html is reused when it was the last
# build there and no source changed since (as right after `make test-public`); else it is built.
.PHONY: publish
PUBLISH_INPUTS := publish.yml _config.yml _toc.yml pyproject.toml $(filter-out README.md,$(wildcard *.md *.bib)) \
	$(wildcard chapters appendix exercises lab _ext _static pdlib)
publish: install
	@if [ "$$(cat _build/.site 2>/dev/null)" = public ] && [ -f _build/html/index.html ] && \
	    [ -z "$$(find $(PUBLISH_INPUTS) -newer _build/.site -type f -not -path '*/__pycache__/*' | head -n 1)" ]; \
	then echo "publish: reusing the public site in _build/html"; else $(MAKE) test-public; fi
	$(BIN)/python -m pdlib.exercises publish _build/publish --site _build/html

# Student versions carry the install cell and site address of publish.yml.
$(STUDENT_STAMP): publish.yml

serve:
	@test -f _build/html/index.html || { echo "No _build/html yet: run 'make book' first." >&2; exit 1; }
	$(BIN)/python -m http.server --bind 127.0.0.1 --directory _build/html $(PORT)

bench: install
	$(BIN)/python -m benchmarks

clean:
	rm -rf _build
