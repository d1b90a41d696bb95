# Publishes the course when everything is public: the sources (solutions included) and the
# published course share this repository. The site goes to GitHub Pages; what the launch buttons
# open (notebooks/, wheels/, Binder's files) goes to the branch that publish.yml names, which must
# not be the sources' branch. To enable (README, "Publishing the course"): set the repository
# variable PUBLISH_LAYOUT to `public`, and choose "GitHub Actions" as the source of Pages.
name: Publish the course (everything public)

on:
  push:
    branches: [main]
  workflow_dispatch:

concurrency:
  group: publish
  cancel-in-progress: false

jobs:
  # The whole test suite first (test.yml); nothing is published unless it passes.
  test:
    if: vars.PUBLISH_LAYOUT == 'public'
    permissions:
      contents: read
    uses: ./.github/workflows/test.yml

  build:
    needs: test
    if: vars.PUBLISH_LAYOUT == 'public'
    runs-on: ubuntu-latest
    permissions:
      contents: write  # push the published branch
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - uses: actions/setup-node@v4
        with:
          node-version: "20"
      - name: Build the public site, the student notebooks and the wheel
        run: make PYTHON=python publish
      - name: Push notebooks, wheel and Binder files to the published branch
        env:
          GH_TOKEN: ${{ github.token }}
        run: |
          repo="$(.venv/bin/python -m pdlib.exercises publish-setting owner_repo)"
          branch="$(.venv/bin/python -m pdlib.exercises publish-setting branch)"
          if [ "$repo" != "$GITHUB_REPOSITORY" ]; then
            echo "publish.yml names $repo, but this is $GITHUB_REPOSITORY" >&2; exit 1
          fi
          if [ "$branch" = "$GITHUB_REF_NAME" ]; then
            echo "publish.yml's branch must not be the sources' branch $GITHUB_REF_NAME" >&2; exit 1
          fi
          cd _build/publish
          git init -q -b "$branch"
          git add -A -- . ':!site'
          git -c user.name="github-actions[bot]" \
              -c user.email="41898282+github-actions[bot]@users.noreply.github.com" \
              commit -q -m "Publish the course from ${GITHUB_SHA}"
          git push --force "https://x-access-token:${GH_TOKEN}@github.com/${GITHUB_REPOSITORY}.git" \
              "HEAD:refs/heads/${branch}"
      - uses: actions/upload-pages-artifact@v3
        with:
          path: _build/publish/site

  deploy:
    needs: build
    runs-on: ubuntu-latest
    permissions:
      pages: write
      id-token: write
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
