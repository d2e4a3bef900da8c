#!/usr/bin/env bash
# Stop the server started by start-postgres.sh (GATE_TEST_PGDATA names its data folder).
set -u
[ -n "${GATE_TEST_PGDATA:-}" ] || exit 0
if [ "$(id -u)" = "0" ]; then
  su postgres -s /bin/bash -c "PATH='$PATH' pg_ctl -D '$GATE_TEST_PGDATA' -m fast stop" >/dev/null 2>&1 || true
else
  pg_ctl -D "$GATE_TEST_PGDATA" -m fast stop >/dev/null 2>&1 || true
fi
