#!/usr/bin/env bash
# CI step: the container deployment (docker/), tested for real by docker/test.sh.
#
# Installs what it needs from Debian's packages when missing (docker.io for dockerd,
# docker-compose, debootstrap for the stand-in base images, iproute2 for ss), starts a
# dockerd when none answers, and stops that one afterwards. The daemon it starts has no
# bridge network and touches no iptables rule: every container of the test uses the host's
# network and listens on loopback only, so nothing is sent to any other address.
set -euo pipefail
cd "$(dirname "$0")/../.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "50-docker: needs root or sudo (dockerd, debootstrap)" >&2; exit 1; }
  SUDO="sudo"
fi

missing=()
command -v dockerd >/dev/null 2>&1 || missing+=(docker.io)
{ docker compose version >/dev/null 2>&1 || command -v docker-compose >/dev/null 2>&1; } || missing+=(docker-compose)
command -v debootstrap >/dev/null 2>&1 || missing+=(debootstrap)
command -v ss >/dev/null 2>&1 || missing+=(iproute2)
if [ "${#missing[@]}" -gt 0 ]; then
  echo "50-docker: apt-get install ${missing[*]}" >&2
  $SUDO apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

state="$(mktemp -d /tmp/gate-ci-dockerd.XXXXXX)"
started_pid=""
stop_dockerd() {
  if [ -n "$started_pid" ]; then
    $SUDO kill -TERM "$started_pid" 2>/dev/null || true
    for _ in $(seq 60); do $SUDO kill -0 "$started_pid" 2>/dev/null || break; sleep 1; done
    echo "50-docker: stopped the dockerd it started (pid $started_pid)" >&2
  fi
  rm -rf "$state"
}
trap stop_dockerd EXIT

if ! $SUDO docker info >/dev/null 2>&1; then
  echo "50-docker: starting dockerd (log $state/dockerd.log)" >&2
  $SUDO dockerd --pidfile "$state/dockerd.pid" --bridge=none --iptables=false \
    --ip6tables=false --ip-forward=false --ip-masq=false >"$state/dockerd.log" 2>&1 &
  started_pid=$!
  for _ in $(seq 60); do
    $SUDO docker info >/dev/null 2>&1 && break
    sleep 1
  done
  if ! $SUDO docker info >/dev/null 2>&1; then
    tail -n 30 "$state/dockerd.log" >&2
    echo "50-docker: dockerd did not start" >&2
    exit 1
  fi
fi

t0=$SECONDS
$SUDO env PATH="$PATH" ${VIRTUAL_ENV:+VIRTUAL_ENV="$VIRTUAL_ENV"} bash docker/test.sh
echo "50-docker: docker/test.sh passed in $((SECONDS - t0)) s" >&2
