# The gate for a team: PostgreSQL, a one-shot migration, the service, and a producer worker.
#
#   cd docker && cp env.example .env          # then set POSTGRES_PASSWORD (docker/README.md)
#   docker compose up -d db && docker compose run --rm migrate gate token create --role admin --name first-admin
#   docker compose up -d                      # db, migrate (runs once, then exits 0), gate
#   docker compose --profile produce up producer   # a producer plan against the service
#
# Secrets come from docker/.env (not committed, never in an image): the PostgreSQL password
# and the producer's token. docker/README.md covers the first admin token, backup and
# restore, upgrades and TLS behind a reverse proxy; docker/test.sh runs all of it with
# compose.hostnet.yaml on top (host networking, loopback only).
x-gate-environment: &gate-environment
  # psycopg reads the password from PGPASSWORD (libpq), so no password sits in a URL
  GATE_DATABASE_URL: postgresql://${POSTGRES_USER:-gate}@${GATE_DB_HOST:-db}:${GATE_DB_PORT:-5432}/${POSTGRES_DB:-gate}
  PGPASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in docker/.env}
  GATE_MAX_BODY_BYTES: ${GATE_MAX_BODY_BYTES:-33554432}

services:
  db:
    image: ${POSTGRES_IMAGE:-postgres:15}
    restart: unless-stopped
    environment:
      POSTGRES_USER: ${POSTGRES_USER:-gate}
      POSTGRES_DB: ${POSTGRES_DB:-gate}
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in docker/.env}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U \"$$POSTGRES_USER\" -d \"$$POSTGRES_DB\""]
      interval: 5s
      timeout: 5s
      retries: 12

  # `gate db upgrade`, once per `up`; the service starts only after it exited 0.
  migrate:
    image: ${GATE_IMAGE:-cross-embodiment-gate:latest}
    build: &gate-build
      context: ..
      dockerfile: docker/Dockerfile
      target: service
      args:
        BASE_IMAGE: ${BASE_IMAGE:-python:3.11-slim}
        PIP_INSTALL_ARGS: ${PIP_INSTALL_ARGS:-}
    command: ["gate", "db", "upgrade"]
    environment: *gate-environment
    healthcheck:
      disable: true
    restart: "no"
    depends_on:
      db:
        condition: service_healthy

  gate:
    image: ${GATE_IMAGE:-cross-embodiment-gate:latest}
    build: *gate-build
    restart: unless-stopped
    # the image's command: gate serve --host 0.0.0.0 (port 8000), HEALTHCHECK on /healthz
    environment: *gate-environment
    # published on the host by compose.publish.yaml (COMPOSE_FILE in docker/.env), a file
    # of its own because a port mapping cannot be undone by compose.hostnet.yaml
    depends_on:
      migrate:
        condition: service_completed_successfully

  # docker compose --profile produce up producer: runs GATE_PRODUCER's GATE_PLAN, exits.
  producer:
    profiles: ["produce"]
    image: ${GATE_PRODUCER_IMAGE:-cross-embodiment-gate-producer:latest}
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: producer
      args:
        BASE_IMAGE: ${BASE_IMAGE:-python:3.11-slim}
        PIP_INSTALL_ARGS: ${PIP_INSTALL_ARGS:-}
    command:
      - gate
      - produce
      - ${GATE_PRODUCER:-synthetic}
      - --plan
      - ${GATE_PLAN:-planted}
      - --workers
      - "${GATE_PRODUCER_WORKERS:-2}"
      - --quiet
    environment:
      GATE_URL: ${GATE_PRODUCER_URL:-http://gate:8000}
      # a producer token (gate token create --role producer), from docker/.env
      GATE_TOKEN: ${GATE_PRODUCER_TOKEN:-}
    restart: "no"
    depends_on:
      gate:
        condition: service_healthy

volumes:
  pgdata:
