# Runs the whole test suite (`.ci/run`: `make test` with the browser and the sandbox required) on
# every push and pull request, and before each publishing workflow publishes (workflow_call).
# Debian's container, because `.ci/run` installs Debian's packages with apt (no sudo there);
# privileged, because the grader's sandbox (bubblewrap) makes namespaces and cgroups.
name: Test

on:
  push:
  pull_request:
  workflow_call:

permissions:
  contents: read

jobs:
  test:
    runs-on: ubuntu-latest
    container:
      image: python:3.11-bookworm
      options: --privileged
    steps:
      - uses: actions/checkout@v4
      - name: Build everything and run every test
        env:
          CI: "true"
        run: bash .ci/run
