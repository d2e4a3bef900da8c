# Example CI job for a lab: start the gate, run a producer, gate the claims.
#
# - Installs the package without extras: the synthetic producer, `gate serve` and
#   `gate check` need only the base dependencies (the `sim` extra, MuJoCo/MJX/JAX, is for
#   the embodiment producer).
# - `gate wait` polls /healthz and fails the job (one line, exit 2) when the service is
#   not healthy within 60 s; the service's log is printed then.
# - `gate check` exits 1 when any verdict differs from its `expect` (2 on an invalid file,
#   connection or claim). It writes the JUnit report and gate-check.md, a Markdown table
#   (claim, expect, verdict, estimate, CI, strongest baseline, MDE, reason), and appends
#   the same table to the job's step summary by itself ($GITHUB_STEP_SUMMARY is set on
#   every step by GitHub Actions).
#
# Baseline: the job also writes gate-verdicts.json (`gate check --json`) into its
# artifact, and before the check it downloads that file from the latest successful run of
# this workflow on the base branch (the PR's base, or the pushed branch itself) with `gh`,
# which needs `actions: read`. `--compare` then lists the verdict changes since that run
# first in gate-check.md (claim, base verdict -> this verdict, both intervals), then the
# unchanged ones. With no such run yet (a first run, an expired artifact) the baseline is
# an empty verdict set and every claim shows as new. The exit code is this run's alone.
#
# PR comment: on a pull request the last step posts gate-check.md as a comment, or edits
# the comment it posted before. gate-check.md starts with the hidden marker
# `<!-- gate-check -->`; the step looks for a comment by github-actions[bot] carrying
# it and updates that one, so a PR keeps one gate comment that shows the latest run.
# It needs `pull-requests: write`; a pull request from a fork gets a read-only token, so
# the step is skipped there (the step summary and the artifact still show the table).
name: gate
on: [push, pull_request]
permissions:
  contents: read
  pull-requests: write
  actions: read
jobs:
  gate:
    runs-on: ubuntu-latest
    env:
      GATE_URL: http://127.0.0.1:8000
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with: {python-version: "3.11"}
      - name: install the gate (no extras)
        run: pip install -e .
      - name: start the service (embedded SQLite, loopback, open mode) and wait until healthy
        run: |
          gate serve --port 8000 > gate.log 2>&1 &
          gate wait "$GATE_URL" --timeout 60 || { cat gate.log; exit 1; }
      - name: run a producer
        run: gate produce synthetic --plan planted --workers 2 --quiet
      - name: fetch the base branch's verdicts (an empty set when it has none yet)
        env:
          GH_TOKEN: ${{ github.token }}
          BASE: ${{ github.base_ref || github.ref_name }}
        run: |
          mkdir -p base
          run_id=$(gh run list --repo "$GITHUB_REPOSITORY" --workflow gate.yml --branch "$BASE" --event push --status success --limit 1 --json databaseId --jq '.[0].databaseId // empty') || run_id=
          [ -z "$run_id" ] || gh run download "$run_id" --repo "$GITHUB_REPOSITORY" --name gate-report --dir base || true
          [ -f base/gate-verdicts.json ] || echo '{"verdicts": []}' > base/gate-verdicts.json
      - name: gate the claims (JUnit, gate-check.md and the step summary)
        run: gate check claims/synthetic.yaml --junit gate-report.xml --markdown gate-check.md --json gate-verdicts.json --compare base/gate-verdicts.json
      - name: post or update the PR comment
        if: >-
          always() && github.event_name == 'pull_request'
          && github.event.pull_request.head.repo.full_name == github.repository
          && hashFiles('gate-check.md') != ''
        uses: actions/github-script@v7
        with:
          script: |
            const fs = require('fs');
            const marker = '<!-- gate-check -->';
            const body = fs.readFileSync('gate-check.md', 'utf8');
            const { owner, repo } = context.repo;
            const issue_number = context.issue.number;
            const comments = await github.paginate(github.rest.issues.listComments, {
              owner, repo, issue_number, per_page: 100,
            });
            const previous = comments.find(
              (c) => c.user.login === 'github-actions[bot]' && c.body.includes(marker));
            if (previous) {
              await github.rest.issues.updateComment({ owner, repo, comment_id: previous.id, body });
            } else {
              await github.rest.issues.createComment({ owner, repo, issue_number, body });
            }
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: gate-report
          path: |
            gate-report.xml
            gate-check.md
            gate-verdicts.json
            gate.log
