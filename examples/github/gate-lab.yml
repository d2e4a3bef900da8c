# Example CI job for a lab that runs the gate as a persistent service: copy it to
# .github/workflows/ in the repository that holds your claim file. No service is started
# here and nothing is produced: the lab's server already holds the rows and the verdicts.
#
# - Secrets: GATE_URL, the lab service as the runner reaches it (https://gate.lab.example),
#   and GATE_TOKEN, a *read* token (`gate token create read ci` on the server); the
#   `gate` commands read both from the environment. A read token cannot post a claim or
#   change a row, so a pull request cannot write to the lab's server.
# - `gate check --stored` posts nothing: it judges the verdict the service holds for
#   exactly each spec of the file (GET only). A claim the lab has not evaluated in this
#   spec (new, or changed by the pull request) is one error line and exit 2: a lab admin
#   posts it with `gate check FILE` and an admin token, then the job is re-run.
# - Baseline: as in .github/workflows/gate.yml, gate-verdicts.json of the latest
#   successful push run on the base branch is downloaded, and `--compare` lists the verdict
#   changes since then first (new data on the lab's server can change a verdict). With
#   `--base-url "$GATE_URL"` each claim in gate-check.md links to its page on the lab's
#   dashboard. (`--compare "$GATE_URL/verdicts"` would compare with the server's latest
#   verdicts instead; the token is sent only to GATE_URL's own origin.)
# - The PR comment is one sticky comment: gate-check.md starts with the hidden marker
#   `<!-- gate-check -->`, and the comment by github-actions[bot] that carries it is
#   edited, else created.
name: gate-lab
on: [push, pull_request]
permissions:
  contents: read
  pull-requests: write
  actions: read
jobs:
  gate:
    runs-on: ubuntu-latest
    env:
      GATE_URL: ${{ secrets.GATE_URL }}
      GATE_TOKEN: ${{ secrets.GATE_TOKEN }}
      CLAIMS: claims/synthetic.yaml  # your lab's claim file
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with: {python-version: "3.11"}
      - name: install the gate (no extras)
        run: pip install -e .
      - name: the lab's service answers
        run: gate wait "$GATE_URL" --timeout 60
      - name: fetch the base branch's verdicts (an empty set when it has none yet)
        env:
          GH_TOKEN: ${{ github.token }}
          BASE: ${{ github.base_ref || github.ref_name }}
        run: |
          mkdir -p base
          run_id=$(gh run list --repo "$GITHUB_REPOSITORY" --workflow gate-lab.yml --branch "$BASE" --event push --status success --limit 1 --json databaseId --jq '.[0].databaseId // empty') || run_id=
          [ -z "$run_id" ] || gh run download "$run_id" --repo "$GITHUB_REPOSITORY" --name gate-report --dir base || true
          [ -f base/gate-verdicts.json ] || echo '{"verdicts": []}' > base/gate-verdicts.json
      - name: judge the lab's stored verdicts (read token; JUnit, gate-check.md, step summary)
        run: gate check "$CLAIMS" --stored --junit gate-report.xml --markdown gate-check.md --json gate-verdicts.json --compare base/gate-verdicts.json --base-url "$GATE_URL"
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
