#!/usr/bin/env bash
# Start a throwaway PostgreSQL server on a loopback port and print its URL.
# Usage: eval "$(bash .ci/start-postgres.sh)"   -> exports GATE_TEST_POSTGRES_URL, PGDATA_DIR
# Uses the binaries on PATH (initdb, pg_ctl), else Debian's packages (installed if missing).
set -euo pipefail
port="${PGPORT_TEST:-55432}"
if ! command -v initdb >/dev/null 2>&1; then
  bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
  if [ -z "$bin" ]; then
    apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >&2
    bin=$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -n 1)
  fi
  export PATH="$bin:$PATH"
fi
dir=$(mktemp -d /tmp/gate-pg.XXXXXX)
chmod 755 "$dir"
run_as_pg() {
  if [ "$(id -u)" = "0" ]; then
    id postgres >/dev/null 2>&1 || useradd --system --no-create-home postgres >&2
    chown -R postgres "$dir"
    su postgres -s /bin/bash -c "PATH='$PATH' $*"
  else
    bash -c "$*"
  fi
}
run_as_pg "initdb -D '$dir/data' -U postgres -A trust --no-sync >'$dir/initdb.log' 2>&1"
run_as_pg "pg_ctl -D '$dir/data' -l '$dir/server.log' -w -t 60 \
  -o \"-p $port -k '$dir' -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200\" start >&2"
echo "export GATE_TEST_POSTGRES_URL='postgresql+psycopg://postgres@127.0.0.1:$port/postgres'"
echo "export GATE_TEST_PGDATA='$dir/data'"
