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

.PHONY: all install student book pdf test test-py test-units test-js test-nb test-public test-browser lint \
	publish serve bench clean

all: book

install: $(STAMP)

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# Re-runs only when pyproject.toml, constraints.txt or package-lock.json change (or the stamp is
# missing). npm installs the browser tests' JavaScript (axe-core), pinned in package-lock.json.
$(STAMP): pyproject.toml constraints.txt package-lock.json | $(BIN)/python
	$(BIN)/python -m pip install pip==$(PIP_VERSION)
	$(BIN)/python -m pip install -c constraints.txt -e '.[test,book,grader]'
	npm ci --no-audit --no-fund
	touch $@

# Student versions of the exercise notebooks (linked for download from each exercise page).
# Regenerated only when an exercise notebook or the generator changed.
STUDENT_STAMP := _build/student/.written
student: $(STUDENT_STAMP)

$(STUDENT_STAMP): $(wildcard exercises/*.ipynb) $(wildcard pdlib/exercises/*.py) | install
	$(BIN)/python -m pdlib.exercises student exercises -o _build/student
	touch $@

# The book's sources: what any edition is built from (README.md is not part of the book).
BOOK_SOURCES := $(filter-out README.md,$(wildcard *.md *.bib *.yml)) \
	$(shell find chapters appendix exercises lab _ext _static pdlib -type f \
	    -not -path '*/__pycache__/*' -not -path '*/.ipynb_checkpoints/*' 2>/dev/null)
# The PDF edition, once written, is linked from every page of both sites: a new one rebuilds them.
# Named by its absolute path, which has no rule, so building a site never rebuilds the PDF first.
PDF_FILE := _build/pdf/pd-control-course.pdf
PDF_LINK := $(abspath $(wildcard $(PDF_FILE)))

# One folder per edition, each rebuilt only when its sources changed and none touching another's
# folder. Each edition's target is its first page, touched after a successful build and removed
# after a failed one (so the next make tries again). All editions share Jupyter Book's execution
# cache, _build/.jupyter_cache: no notebook is executed twice.
FULL_SITE := _build/html
PUBLIC_SITE := _build/public/html
PUBLIC_SRC := _build/public/src
PDF_BUILD := _build/pdf-build
FULL_STAMP := $(FULL_SITE)/index.html
PUBLIC_STAMP := $(PUBLIC_SITE)/index.html
PUBLIC_SRC_STAMP := $(PUBLIC_SRC)/.staged
PDF_STAMP := $(PDF_BUILD)/_build/singlehtml/intro.html

# `make book`: the full site (solutions included) in _build/html.
# `make book SOLUTIONS=0`: the public site (the student versions: no solution anywhere) in
# _build/public/html, the one `make publish` publishes.
ifeq ($(SOLUTIONS),0)
book: $(PUBLIC_STAMP)
	@echo "The public site (no solutions) is in $(PUBLIC_SITE) (make serve SOLUTIONS=0 serves it)."
SERVE_SITE := $(PUBLIC_SITE)
else
book: $(FULL_STAMP)
	@echo "The full site is in $(FULL_SITE) (make serve serves it)."
SERVE_SITE := $(FULL_SITE)
endif

$(FULL_STAMP): $(BOOK_SOURCES) $(STUDENT_STAMP) $(PDF_LINK) | install
	$(BIN)/jupyter-book build . $(JB_FLAGS) || { rm -f $@; exit 1; }
	touch $@

# The public sources, staged once for the public site and the PDF edition.
$(PUBLIC_SRC_STAMP): $(BOOK_SOURCES) | install
	$(BIN)/python -m pdlib.exercises stage-public $(PUBLIC_SRC)
	touch $@

# Jupyter Book writes into <source>/_build/html; the finished site is moved to its own folder.
$(PUBLIC_STAMP): $(PUBLIC_SRC_STAMP) $(PDF_LINK)
	rm -rf $(PUBLIC_SRC)/_build/html
	$(BIN)/jupyter-book build $(PUBLIC_SRC) $(JB_FLAGS) || { rm -f $@; exit 1; }
	rm -rf $(PUBLIC_SITE)
	mkdir -p $(dir $(PUBLIC_SITE))
	mv $(PUBLIC_SRC)/_build/html $(PUBLIC_SITE)
	touch $@

# The PDF edition in _build/pdf/: the public course (no solutions) built as one HTML page in
# _build/pdf-build and printed by Chromium once MathJax has typeset it. Both sites built after it
# link it from every page.
pdf: $(PDF_FILE)

$(PDF_STAMP): $(PUBLIC_SRC_STAMP)
	$(BIN)/jupyter-book build $(PUBLIC_SRC) --path-output $(PDF_BUILD) --builder singlehtml \
	    $(JB_FLAGS) || { rm -f $@; exit 1; }
	touch $@

$(PDF_FILE): $(PDF_STAMP) _ext/print_pdf.py
	$(BIN)/python _ext/print_pdf.py $(PDF_STAMP) $@

PYTEST_UNITS := --doctest-modules pdlib tests --ignore=tests/browser
# pdlib's bytecode, written once before the tests: with PYTHONDONTWRITEBYTECODE set (as on many
# CI machines, and by the grader's sandbox for its kernels) every process that imports pdlib,
# each kernel among them, would otherwise compile it again (0.1 s each, hundreds per run).
BYTECODE := $(BIN)/python -m compileall -q pdlib
test-py: install
	$(BYTECODE)
	$(BIN)/pytest -n 2 --dist loadgroup $(PYTEST_UNITS)

# test-py and test-nb in one pytest run on two workers: while one worker runs the grading tests
# (one after another), the other runs the rest and the notebooks. Each notebook nbval runs through
# is kept in the book's execution cache (tests/notebook_cache.py): the builds then only read it.
test-units: install
	$(BYTECODE)
	$(BIN)/pytest -n 2 --dist loadgroup $(PYTEST_UNITS) $(if $(NB_DIRS),--nbval-lax $(NB_DIRS))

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
	$(BYTECODE)
	$(BIN)/pytest --nbval-lax $(NB_DIRS)
endif

# The public site must hold no solution text.
test-public: $(PUBLIC_STAMP)
	$(BIN)/python -m pdlib.exercises check-site $(PUBLIC_SITE)

# The built sites in a real browser (Debian's chromium; skipped with the reason if it is missing,
# a failure when PDLIB_REQUIRE_BROWSER=1). Screenshots go to _build/screenshots/.
test-browser: install
	$(BIN)/pytest -rs tests/browser

# ruff's rules and line length are set in pyproject.toml ([tool.ruff]).
lint: install
	$(BIN)/ruff check .

# The linter, unit tests and every notebook under nbval; the lab's core under node beside the PDF
# edition; the public site (checked for solutions, then published) beside the strict build of
# the full site; then the sites and the PDF in a browser. Each pair runs as make -j2 (each
# build runs mostly on one core), each job's output printed whole when it ends. (`+`: `make -n`
# runs a line that reaches $(MAKE) through a variable only when it is so marked.)
PAIR := $(MAKE) -j2 --output-sync=target
# The PDF is printed by Chromium: without one (and without PDLIB_REQUIRE_BROWSER=1) it is left out.
CHROMIUM_HERE := $(wildcard $(or $(PDLIB_CHROMIUM),/usr/bin/chromium))
PDF_IN_TEST := $(if $(or $(CHROMIUM_HERE),$(filter 1,$(PDLIB_REQUIRE_BROWSER))),pdf)
test: install
	$(MAKE) lint
	$(MAKE) test-units
	$(if $(PDF_IN_TEST),,@echo "make pdf skipped: no Chromium (the browser tests skip too)")
	+$(PAIR) test-js $(PDF_IN_TEST)
	+$(PAIR) test-public publish book
	$(MAKE) test-browser

# The published course in _build/publish/ (README, "Publishing the course"): site/ (a copy of
# the public site in _build/public/html), notebooks/ (student versions, each installing pdlib
# first), wheels/ and Binder's files, all placed as publish.yml says.
PUBLISH_STAMP := _build/publish/site/index.html
publish: $(PUBLISH_STAMP)

$(PUBLISH_STAMP): $(PUBLIC_STAMP) $(BOOK_SOURCES) pyproject.toml
	$(BIN)/python -m pdlib.exercises publish _build/publish --site $(PUBLIC_SITE) || \
	    { rm -f $@; exit 1; }
	touch $@

# Student versions carry the install cell and site address of publish.yml.
$(STUDENT_STAMP): publish.yml

# Serves the full site, or the public one with SOLUTIONS=0 (build it first with make book).
serve:
	@test -f $(SERVE_SITE)/index.html || \
	    { echo "No $(SERVE_SITE) yet: run 'make book$(if $(filter 0,$(SOLUTIONS)), SOLUTIONS=0)' first." >&2; exit 1; }
	$(BIN)/python -m http.server --bind 127.0.0.1 --directory $(SERVE_SITE) $(PORT)

bench: install
	$(BIN)/python -m benchmarks

clean:
	rm -rf _build
