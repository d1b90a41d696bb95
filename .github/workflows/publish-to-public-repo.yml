# Publishes the course when the sources are private: this repository keeps the solutions, and
# only the published folder (site, student notebooks, wheel, Binder's files) goes to the public
# repository that publish.yml names, replacing what was there. To enable (README, "Publishing
# the course"): make an SSH key pair; add its public half to the public repository as a deploy
# key with write access; store its private half here as the secret PUBLISH_DEPLOY_KEY; set the
# variable PUBLISH_LAYOUT to `private-sources`; in the public repository let Pages deploy from
# the branch gh-pages, folder / (root).
name: Publish the course to the public repository (private sources)

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read

concurrency:
  group: publish
  cancel-in-progress: false

jobs:
  # The whole test suite first (test.yml); nothing is published unless it passes.
  test:
    if: vars.PUBLISH_LAYOUT == 'private-sources'
    permissions:
      contents: read
    uses: ./.github/workflows/test.yml

  publish:
    needs: test
    if: vars.PUBLISH_LAYOUT == 'private-sources'
    runs-on: ubuntu-latest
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
      - name: Push the published folder to the public repository
        env:
          DEPLOY_KEY: ${{ secrets.PUBLISH_DEPLOY_KEY }}
        run: |
          if [ -z "$DEPLOY_KEY" ]; then
            echo "no secret PUBLISH_DEPLOY_KEY: see the README, 'Publishing the course'" >&2; exit 1
          fi
          repo="$(.venv/bin/python -m pdlib.exercises publish-setting owner_repo)"
          branch="$(.venv/bin/python -m pdlib.exercises publish-setting branch)"
          mkdir -p ~/.ssh && chmod 700 ~/.ssh
          printf '%s\n' "$DEPLOY_KEY" > ~/.ssh/publish_key && chmod 600 ~/.ssh/publish_key
          ssh-keyscan github.com >> ~/.ssh/known_hosts 2>/dev/null
          export GIT_SSH_COMMAND="ssh -i $HOME/.ssh/publish_key -o IdentitiesOnly=yes"
          git config --global user.name "github-actions[bot]"
          git config --global user.email "41898282+github-actions[bot]@users.noreply.github.com"
          cd _build/publish/site
          git init -q -b gh-pages
          git add -A
          git commit -q -m "Publish the site"
          git push --force "git@github.com:${repo}.git" HEAD:refs/heads/gh-pages
          cd ..
          git init -q -b "$branch"
          git add -A -- . ':!site'
          git commit -q -m "Publish the course"
          git push --force "git@github.com:${repo}.git" "HEAD:refs/heads/${branch}"
