#!/usr/bin/env bash
# Local stand-ins for the public base images that docker/Dockerfile and compose.yaml name,
# for machines that reach no image registry (docker/test.sh calls this first):
#
#   python:3.11-slim  Debian bookworm minbase + python3 (3.11), venv and pip, with `python`,
#                     `python3`, `pip` and `pip3` in /usr/local/bin as in the official image
#                     and no EXTERNALLY-MANAGED marker (pip installs as it does there)
#   postgres:15       Debian bookworm minbase + postgresql-15, with the official image's
#                     conventions: docker-entrypoint.sh (standins/postgres-entrypoint.sh:
#                     POSTGRES_PASSWORD / _USER / _DB, PGDATA=/var/lib/postgresql/data,
#                     runs as postgres), the server binaries and pg_isready on PATH
#
# Each is built with debootstrap and `docker import`, and only when its tag is missing: a
# real image pulled under the same tag is used as it is. Needs root, debootstrap and a
# Debian mirror (DEBIAN_MIRROR, default deb.debian.org). Both are built at once.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
suite=bookworm
label='org.opencontainers.image.description="local stand-in built by docker/standins.sh"'

have() { docker image inspect "$1" >/dev/null 2>&1; }

rootfs() {  # rootfs DIR PACKAGES LOG: a minbase bookworm with PACKAGES, apt caches emptied
  debootstrap --variant=minbase --include="$2" "$suite" "$1" "$mirror" >"$3" 2>&1
  rm -rf "$1"/var/cache/apt/archives/*.deb "$1"/var/lib/apt/lists/* "$1"/var/log/*.log
}

python_image() {  # $1 = work dir
  local root="$1/python"
  rootfs "$root" python3,python3-venv,python3-pip "$1/python.log"
  rm -f "$root"/usr/lib/python3.*/EXTERNALLY-MANAGED
  for name in python python3; do ln -sf /usr/bin/python3 "$root/usr/local/bin/$name"; done
  for name in pip pip3; do ln -sf /usr/bin/pip3 "$root/usr/local/bin/$name"; done
  local version
  version="$(chroot "$root" /usr/bin/python3 -c 'import platform; print(platform.python_version())')"
  tar -C "$root" -c . | docker import \
    --change "ENV PATH=/usr/local/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin" \
    --change "ENV LANG=C.UTF-8" \
    --change "ENV PYTHON_VERSION=$version" \
    --change "LABEL $label" \
    --change 'CMD ["python3"]' \
    - python:3.11-slim >/dev/null
}

postgres_image() {  # $1 = work dir
  local root="$1/postgres"
  rootfs "$root" postgresql-15 "$1/postgres.log"
  # the package's own cluster (pg_createcluster at install time); the entrypoint makes one in PGDATA
  rm -rf "$root"/etc/postgresql/15/main "$root"/var/lib/postgresql/15
  install -m 0755 "$here/standins/postgres-entrypoint.sh" "$root/usr/local/bin/docker-entrypoint.sh"
  mkdir -p "$root/var/lib/postgresql/data" "$root/var/run/postgresql"
  tar -C "$root" -c . | docker import \
    --change "ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:/usr/lib/postgresql/15/bin" \
    --change "ENV PG_MAJOR=15" \
    --change "ENV PGDATA=/var/lib/postgresql/data" \
    --change "ENV LANG=C.UTF-8" \
    --change "VOLUME /var/lib/postgresql/data" \
    --change "LABEL $label" \
    --change 'ENTRYPOINT ["docker-entrypoint.sh"]' \
    --change "EXPOSE 5432" \
    --change 'CMD ["postgres"]' \
    - postgres:15-rootfs >/dev/null
  # `docker import` takes no STOPSIGNAL: the official image's (a fast shutdown) in a build
  printf 'FROM postgres:15-rootfs\nSTOPSIGNAL SIGINT\n' | docker build -q -t postgres:15 - >/dev/null
  docker rmi postgres:15-rootfs >/dev/null
}

work="$(mktemp -d /tmp/gate-standins.XXXXXX)"
trap 'rm -rf "$work"' EXIT
pids=()
names=()
if have python:3.11-slim; then
  echo "standins: python:3.11-slim exists, kept"
else
  python_image "$work" & pids+=($!); names+=(python)
fi
if have postgres:15; then
  echo "standins: postgres:15 exists, kept"
else
  postgres_image "$work" & pids+=($!); names+=(postgres)
fi
status=0
for i in "${!pids[@]}"; do
  if wait "${pids[$i]}"; then
    echo "standins: built ${names[$i]} from Debian $suite packages"
  else
    status=1
    echo "standins: building the ${names[$i]} stand-in failed; the end of its log:" >&2
    tail -n 30 "$work/${names[$i]}.log" >&2 || true
  fi
done
exit "$status"
