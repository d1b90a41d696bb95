# Jupyter Book 1.x configuration.
# Reference: https://jupyterbook.org/en/stable/customize/config.html

title: "PD Control in Animation: Misconceptions, Made Executable"
author: The pdlib course authors
copyright: "2026"
logo: ""

# Build only what _toc.yml lists; never descend into tooling directories.
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv
  - .ci
  - _ext
  - .pytest_cache
  - .hypothesis
  - "**.ipynb_checkpoints"
  - Thumbs.db
  - .DS_Store
  - README.md
  - pdlib
  - tests
  - benchmarks
  - node_modules
  - package.json
  - package-lock.json

execute:
  execute_notebooks: cache   # re-run a notebook only when its code changed
  timeout: 300
  allow_errors: false
  run_in_temp: false         # cwd = the notebook's own folder

parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist

bibtex_bibfiles:
  - references.bib

# Where the course is published (the repository button and the launch buttons) is set in
# publish.yml, its one place; _ext/published_place.py hands it to the theme.
html:
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true
  use_multitoc_numbering: true
  comments:
    hypothesis: false
    utterances: false

# Launch buttons are plain links (nothing is loaded from them): Binder and Colab open the
# published notebooks of the repository in publish.yml. Thebe (live code in the page)
# stays off: it loads its JavaScript from a CDN.
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: "https://mybinder.org"
  colab_url: "https://colab.research.google.com"
  thebe: false

sphinx:
  recursive_update: true
  # The distribution "sphinx-mathjax-offline" installs its module under the
  # (hyphenated) name below; it copies MathJax 3 into _static/mathjax and points
  # mathjax_path there, so equations render without network access.
  extra_extensions:
    - sphinx-mathjax-offline
  # _ext/offline_site.py: drops Thebe's CDN hooks and fails the strict build
  # if any page would load a script/style/font from the network.
  local_extensions:
    offline_site: _ext
    # _ext/course_pdf.py: links the PDF edition (make pdf) from every page's download menu.
    course_pdf: _ext
    # _ext/accessible_site.py: mends the theme's and docutils' markup that axe-core flags.
    accessible_site: _ext
    # _ext/published_place.py: the repository and launch buttons' place, from publish.yml.
    published_place: _ext
    # _ext/checked_questions.py: a form under each checked question, answered in the page.
    checked_questions: _ext
    # _ext/lab_data.py: writes the lab's constants from pdlib and loads its scripts in order.
    lab_data: _ext
  config:
    # Set here rather than under html: so that Jupyter Book does not ask for a repository URL
    # in this file (it comes from publish.yml).
    html_theme_options:
      use_repository_button: true
    # pydata-sphinx-theme reads the colour mode from this template variable; left empty it logs
    # a console error on every first visit.
    html_context:
      default_mode: auto
    bibtex_reference_style: label
    # Widget pages would otherwise pull require.js / html-manager from CDNs.
    nb_ipywidgets_js: {}
