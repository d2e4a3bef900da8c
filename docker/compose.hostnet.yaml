# Layered on compose.yaml (docker compose -f compose.yaml -f compose.hostnet.yaml ...):
# every container on the host's network, and everything listening on loopback only, at
# the ports GATE_PORT (the gate) and PGPORT (PostgreSQL). docker/test.sh runs the stack
# this way (a daemon with no bridge network, nothing sent to any other address); it also
# suits a single host where a reverse proxy on the same machine fronts the gate.
services:
  db:
    network_mode: host
    command: ["postgres", "-c", "listen_addresses=127.0.0.1"]
    environment:
      # the server, pg_isready and psql in the container all read it
      PGPORT: ${PGPORT:-5432}

  migrate:
    network_mode: host
    environment:
      GATE_DATABASE_URL: postgresql://${POSTGRES_USER:-gate}@127.0.0.1:${PGPORT:-5432}/${POSTGRES_DB:-gate}

  gate:
    network_mode: host
    command: ["gate", "serve", "--host", "127.0.0.1", "--port", "${GATE_PORT:-8000}"]
    environment:
      GATE_DATABASE_URL: postgresql://${POSTGRES_USER:-gate}@127.0.0.1:${PGPORT:-5432}/${POSTGRES_DB:-gate}

  producer:
    network_mode: host
    environment:
      GATE_URL: http://127.0.0.1:${GATE_PORT:-8000}
