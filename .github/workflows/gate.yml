# Example CI job for a lab: start the gate, run a producer, gate the claims.
# The job fails when any verdict differs from its `expect` (gate check exits 1),
# and uploads the JUnit report either way.
name: gate
on: [push, pull_request]
jobs:
  gate:
    runs-on: ubuntu-latest
    env:
      GATE_URL: http://127.0.0.1:8000
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with: {python-version: "3.11"}
      - run: pip install -e '.[sim]'
      - name: start the service (embedded SQLite, loopback, open mode)
        run: |
          gate serve --port 8000 > gate.log 2>&1 &
          for i in $(seq 60); do curl -fs $GATE_URL/healthz && break; sleep 1; done
      - name: run a producer
        run: gate produce synthetic --plan planted --workers 2 --quiet
      - name: gate the claims
        run: gate check claims/synthetic.yaml --junit gate-report.xml
      - uses: actions/upload-artifact@v4
        if: always()
        with: {name: gate-report, path: "gate-report.xml\ngate.log"}
