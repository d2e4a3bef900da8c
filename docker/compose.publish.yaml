# Layered on compose.yaml through COMPOSE_FILE=compose.yaml:compose.publish.yaml in
# docker/.env: the gate published on the host, on loopback by default (GATE_PUBLISH); a TLS
# reverse proxy on the host faces the network (docker/README.md). Not used with
# compose.hostnet.yaml, where the gate listens on the host's loopback by itself.
services:
  gate:
    ports:
      - "${GATE_PUBLISH:-127.0.0.1:8000}:8000"
