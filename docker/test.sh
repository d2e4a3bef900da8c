#!/usr/bin/env bash
# The deployment of docker/ tested for real, offline: stand-in base images, the image built
# by docker/Dockerfile from a wheelhouse, then the compose stack of compose.yaml (with
# compose.hostnet.yaml: host networking, loopback only) through a team's whole day:
#
#   1. stand-ins for python:3.11-slim and postgres:15 (docker/standins.sh; kept when present)
#   2. a wheelhouse made on the host with `pip wheel --require-hashes` from the lock the image
#      installs (requirements/lock-service.txt, or lock-sim.txt with GATE_DOCKER_SIM=1;
#      cached per lock), and the service image built with --no-index --find-links from it
#   3. the image's own command (0.0.0.0) in a container without network: open mode refused,
#      healthy once a token exists; then compose up: PostgreSQL healthy, `gate db upgrade`
#      exits 0, the gate healthy
#   4. the first admin token as docker/README.md makes it (compose run, before the gate
#      starts) and a producer token inside the running gate container; `gate token list`
#      shows both and neither secret; a request without a token is 401
#   5. the producer service (profile `produce`) runs the synthetic `planted` plan with the
#      producer token; `gate check claims/synthetic.yaml` runs from the host and passes
#   6. compose down + up: every row (the CSV export of each experiment, byte for byte),
#      every verdict and the tokens are still there
#   7. backup with pg_dump, compose down -v (the volume is gone), restore with pg_restore
#      into a fresh volume: the same rows and verdicts again (docker/README.md's recipe)
#   8. compose down -v
#
# Needs root (debootstrap, dockerd), a running dockerd, docker compose (v2 plugin) or
# docker-compose (v1), debootstrap, and a python 3.11 on the host with pip and this
# package installed (`gate check` runs from the host). .ci/steps/50-docker.sh provides
# them. Environment:
#   GATE_DOCKER_SIM=1      also build the producer target (the sim extra: MuJoCo, MJX, JAX)
#                          and run the producer service from it; otherwise the producer
#                          service runs from the service image (the synthetic producer
#                          needs no sim extra)
#   GATE_DOCKER_CACHE      where wheelhouses are kept between runs (/var/cache/gate-docker)
#   PYTHON                 the host's python (python3)
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
cd "$root"
PYTHON="${PYTHON:-python3}"
cache="${GATE_DOCKER_CACHE:-/var/cache/gate-docker}"
sim="${GATE_DOCKER_SIM:-0}"
started=$SECONDS
phase_start=$SECONDS

say() { echo "docker/test: $*" >&2; }
phase() {  # phase NAME: closes the previous phase with its time
  say "  ($((SECONDS - phase_start)) s)"
  phase_start=$SECONDS
  say "$*"
}
die() { say "FAILED: $*"; exit 1; }

if docker compose version >/dev/null 2>&1; then
  compose_cmd=(docker compose)
elif command -v docker-compose >/dev/null 2>&1; then
  compose_cmd=(docker-compose)
else
  die "neither 'docker compose' nor 'docker-compose' is available"
fi
docker info >/dev/null 2>&1 || die "no docker daemon answers (start dockerd as root)"
command -v gate >/dev/null 2>&1 || die "no 'gate' on PATH (install this package on the host)"
"$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' \
  || die "$PYTHON is not python 3.11: the wheelhouse must match the image's python"

free_port() { "$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

project="gatetest$$"
work="$(mktemp -d /tmp/gate-docker-test.XXXXXX)"
env_file="$work/env"
gate_port="$(free_port)"
pg_port="$(free_port)"
url="http://127.0.0.1:$gate_port"
image="cross-embodiment-gate:test"
producer_image="$image"
[ "$sim" = 1 ] && producer_image="cross-embodiment-gate-producer:test"

compose() {
  "${compose_cmd[@]}" --project-name "$project" --env-file "$env_file" \
    -f "$here/compose.yaml" -f "$here/compose.hostnet.yaml" "$@"
}

cleanup() {
  local rc=$?
  if [ "$rc" -ne 0 ] && [ -f "$env_file" ]; then
    say "logs of the stack:"
    compose --profile produce logs --no-color --tail 60 >&2 2>&1 || true
  fi
  if [ -f "$env_file" ]; then
    compose --profile produce down -v --remove-orphans >/dev/null 2>&1 || true
  fi
  docker rm -f "${solo:-none}" >/dev/null 2>&1 || true
  docker volume rm "${project}_sqlite" >/dev/null 2>&1 || true
  find "$here/wheelhouse" -mindepth 1 ! -name README.md -delete 2>/dev/null || true
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

# -- 1. base images ---------------------------------------------------------------------------
say "stand-in base images"
bash "$here/standins.sh"

# -- 2. wheelhouse and images -----------------------------------------------------------------
phase "wheelhouse (pip wheel on the host) and the image(s)"
# the lock the image installs (docs/lock.md): lock-sim.txt holds lock-service.txt's packages
# at the same versions and hashes, so one wheelhouse serves both targets
requirements="$root/requirements/lock-service.txt"
[ "$sim" = 1 ] && requirements="$root/requirements/lock-sim.txt"
key="$( (cat "$requirements"; "$PYTHON" -c 'import platform; print(platform.python_version())') | sha256sum | cut -c1-16)"
wheels="$cache/wheelhouse-$key"
if [ -f "$wheels/.complete" ]; then
  say "wheelhouse $wheels exists, reused"
else
  rm -rf "$wheels"
  mkdir -p "$wheels"
  "$PYTHON" -m pip wheel -q --disable-pip-version-check --require-hashes --wheel-dir "$wheels" \
    -r "$requirements" \
    >"$work/pip.log" 2>&1 || { tail -n 30 "$work/pip.log" >&2; die "pip wheel failed"; }
  touch "$wheels/.complete"
fi
# into the build context (hard links where the file system allows); removed on exit
find "$here/wheelhouse" -mindepth 1 ! -name README.md -delete
cp -al "$wheels"/*.whl "$here/wheelhouse/" 2>/dev/null || cp -a "$wheels"/*.whl "$here/wheelhouse/"
say "wheelhouse: $(find "$here/wheelhouse" -name '*.whl' | wc -l) wheels, $(du -shL "$here/wheelhouse" | cut -f1)"

build_target() {  # build_target TARGET TAG
  local t0=$SECONDS old new
  old="$(docker image inspect -f '{{.Id}}' "$2" 2>/dev/null || true)"
  docker build --quiet --network host -f "$here/Dockerfile" --target "$1" \
    --build-arg PIP_INSTALL_ARGS="--no-index --find-links /wheelhouse" -t "$2" "$root" >/dev/null
  new="$(docker image inspect -f '{{.Id}}' "$2")"
  # the image this tag named before, now untagged: removed (its build cache stays)
  if [ -n "$old" ] && [ "$old" != "$new" ]; then docker rmi "$old" >/dev/null 2>&1 || true; fi
  say "built $2 (target $1) in $((SECONDS - t0)) s: $(docker image inspect -f '{{.Size}}' "$2" | awk '{printf "%.0f MB", $1 / 1e6}')"
}
build_target service "$image"
[ "$sim" = 1 ] && build_target producer "$producer_image"

# what the image holds and how it runs
[ "$(docker image inspect -f '{{.Config.User}}' "$image")" = "10001:10001" ] || die "the image does not run as uid 10001"
docker image inspect -f '{{json .Config.Healthcheck.Test}}' "$image" | grep -q gate-healthcheck \
  || die "the image has no HEALTHCHECK"
docker run --rm --network none --entrypoint sh "$image" -c \
  'test ! -e /src && test ! -e /wheelhouse && test ! -e /dist && [ "$(id -u)" = 10001 ] && gate --help >/dev/null' \
  || die "the service image holds build leftovers, or gate does not run as the non-root user"
if [ "$sim" = 1 ]; then
  docker run --rm --network none "$producer_image" python -c 'import mujoco, jax, optax; print("sim extra: mujoco", mujoco.__version__, "jax", jax.__version__)' >&2 \
    || die "the producer image cannot import the sim extra"
fi

# -- 3. the image alone, then the stack --------------------------------------------------------
# The image as `docker run` runs it, in a container with no network at all (its own
# loopback only): the default command binds 0.0.0.0 there, so with no token it must refuse;
# once a token exists in its volume (the embedded SQLite default), it serves and turns healthy.
phase "the image's own command and HEALTHCHECK (embedded SQLite, --network none)"
volume="${project}_sqlite"
if docker run --rm --network none -v "$volume:/var/lib/gate" "$image" >"$work/open.log" 2>&1; then
  die "gate serve --host 0.0.0.0 started in open mode"
fi
grep -q "refusing to bind 0.0.0.0" "$work/open.log" || { cat "$work/open.log" >&2; die "no refusal of open mode on 0.0.0.0"; }
docker run --rm --network none -v "$volume:/var/lib/gate" "$image" gate token create --role admin >/dev/null 2>&1 \
  || die "gate token create failed on the embedded default"
solo="$(docker run -d --network none -v "$volume:/var/lib/gate" "$image")"
deadline=$((SECONDS + 90))
until [ "$(docker inspect -f '{{.State.Health.Status}}' "$solo")" = healthy ]; do
  [ $SECONDS -ge $deadline ] && { docker logs "$solo" >&2; docker rm -f "$solo" >/dev/null; die "the image never turned healthy"; }
  sleep 1
done
say "the image turned healthy on its own command (gate serve --host 0.0.0.0, a token in its volume)"
docker rm -f "$solo" >/dev/null
docker volume rm "$volume" >/dev/null

# the stack
phase "compose up (PostgreSQL on 127.0.0.1:$pg_port, the gate on $url)"
password="$("$PYTHON" -c 'import secrets; print(secrets.token_hex(24))')"
cat >"$env_file" <<EOF
POSTGRES_PASSWORD=$password
GATE_IMAGE=$image
GATE_PRODUCER_IMAGE=$producer_image
GATE_PORT=$gate_port
PGPORT=$pg_port
GATE_PRODUCER_TOKEN=
EOF
chmod 600 "$env_file"

wait_healthy() {  # wait_healthy SERVICE SECONDS
  local id status deadline=$((SECONDS + $2))
  while :; do
    id="$(compose ps -q "$1" 2>/dev/null || true)"
    status="$( [ -n "$id" ] && docker inspect -f '{{.State.Health.Status}}' "$id" 2>/dev/null || echo missing)"
    [ "$status" = healthy ] && return 0
    [ $SECONDS -ge $deadline ] && die "$1 is $status after $2 s"
    sleep 1
  done
}

# the first admin token as docker/README.md makes it: `run` starts db, waits until it is
# healthy, runs migrate to completion, then creates the token in a one-off gate container
admin_token="$(compose run --rm -T gate gate token create --role admin --name first-admin 2>"$work/run.log")" \
  || { cat "$work/run.log" >&2; die "compose run gate gate token create failed"; }
[ -n "$admin_token" ] || die "gate token create printed no admin token"
compose up -d --no-build >/dev/null 2>&1 || { compose up -d --no-build; die "compose up failed"; }
wait_healthy db 120
wait_healthy gate 120
migrate_id="$(compose ps -a -q migrate)"
[ "$(docker inspect -f '{{.State.ExitCode}}' "$migrate_id")" = 0 ] || die "the migration service did not exit 0"
say "db and gate healthy; migrate: $(docker logs "$migrate_id" 2>&1 | tail -n 1)"
# nothing listens beyond loopback: the gate's and PostgreSQL's sockets
for port in "$gate_port" "$pg_port"; do
  listeners="$(ss -Htln "sport = :$port" | awk '{print $4}' | sort -u | tr '\n' ' ')"
  case "$listeners" in
    127.0.0.1:"$port"" ") ;;
    *) die "port $port listens on '$listeners', not on 127.0.0.1 only" ;;
  esac
done

# -- 4. tokens ----------------------------------------------------------------------------------
phase "a producer token, created inside the running gate container"
producer_token="$(compose exec -T gate gate token create --role producer --name ci-producer 2>/dev/null)"
[ -n "$producer_token" ] || die "gate token create printed no producer token"
sed -i "s/^GATE_PRODUCER_TOKEN=.*/GATE_PRODUCER_TOKEN=$producer_token/" "$env_file"
status_of() {  # status_of PATH [TOKEN]: the HTTP status of a GET
  "$PYTHON" - "$url$1" "${2:-}" <<'EOF'
import sys, urllib.error, urllib.request
request = urllib.request.Request(sys.argv[1])
if sys.argv[2]:
    request.add_header("Authorization", f"Bearer {sys.argv[2]}")
try:
    print(urllib.request.urlopen(request, timeout=10).status)
except urllib.error.HTTPError as exc:
    print(exc.code)
EOF
}
listing="$(compose exec -T gate gate token list 2>&1)"
grep -q first-admin <<<"$listing" && grep -q ci-producer <<<"$listing" \
  || { echo "$listing" >&2; die "gate token list does not show both tokens"; }
if grep -qF -e "$admin_token" -e "$producer_token" <<<"$listing"; then die "gate token list shows a secret"; fi
[ "$(status_of /experiments)" = 401 ] || die "with tokens, GET /experiments without one is not 401"
[ "$(status_of /experiments "$admin_token")" = 200 ] || die "the admin token is refused"
[ "$(status_of /healthz)" = 200 ] || die "/healthz needs no token, yet is not 200"

# -- 5. produce and gate ------------------------------------------------------------------------
phase "the producer service (profile produce, $producer_image): synthetic --plan planted"
# an admin registers the experiments and entities once; a producer token then runs the plan
GATE_TOKEN="$admin_token" compose --profile produce run --rm -T --no-deps -e GATE_TOKEN producer \
  gate produce synthetic --plan planted --register-only >&2 || die "registering the producer's experiments failed"
compose --profile produce up -d --no-build producer >/dev/null 2>&1 \
  || { compose --profile produce up -d --no-build producer; die "starting the producer failed"; }
producer_id="$(compose --profile produce ps -a -q producer)"
producer_rc="$(timeout 600 docker wait "$producer_id")" || die "the producer did not finish in 600 s"
docker logs "$producer_id" 2>&1 | tail -n 3 >&2
[ "$producer_rc" = 0 ] || die "the producer exited $producer_rc"

phase "gate check claims/synthetic.yaml from the host"
gate check "$root/claims/synthetic.yaml" --url "$url" --token "$admin_token" >&2 \
  || die "gate check did not pass"

snapshot() {  # snapshot FILE: the CSV export of every experiment and the verdicts, hashed
  "$PYTHON" - "$url" "$admin_token" >"$1" <<'EOF'
import hashlib, json, sys, urllib.request
url, token = sys.argv[1], sys.argv[2]
def get(path):
    request = urllib.request.Request(url + path, headers={"Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(request, timeout=60) as response:
        return response.read()
rows = 0
for info in sorted(json.loads(get("/experiments")), key=lambda e: e["spec"]["name"]):
    name = info["spec"]["name"]
    csv = get(f"/experiments/{name}/results?format=csv")
    n = csv.count(b"\n") - 1  # the header line
    if n != info["n_rows"]:
        sys.exit(f"{name}: the CSV export has {n} rows, the experiment says {info['n_rows']}")
    rows += n
    print(f"{name} rows={n} csv_sha256={hashlib.sha256(csv).hexdigest()}")
dashboard = json.loads(get("/verdicts"))
for verdict in sorted(dashboard["verdicts"], key=lambda v: json.dumps(v, sort_keys=True)):
    print("verdict", json.dumps(verdict, sort_keys=True))
print("summary", json.dumps(dashboard["summary"], sort_keys=True))
print(f"total rows={rows}")
EOF
}
snapshot "$work/before"
rows_line="$(tail -n 1 "$work/before")"
[ "$rows_line" != "total rows=0" ] || die "no rows were stored"
say "stored: $rows_line in $(grep -c ' csv_sha256=' "$work/before") experiments, $(grep -c '^verdict' "$work/before") verdicts"

# -- 6. restart ---------------------------------------------------------------------------------
phase "compose down, then up again: every row still there"
compose --profile produce down >/dev/null 2>&1
compose up -d --no-build >/dev/null 2>&1 || die "compose up after down failed"
wait_healthy gate 120
snapshot "$work/after-restart"
diff -u "$work/before" "$work/after-restart" >&2 || die "the stored data changed across a restart"

# -- 7. backup and restore ----------------------------------------------------------------------
phase "pg_dump, compose down -v, pg_restore into a fresh volume"
compose exec -T db sh -c 'pg_dump -U "$POSTGRES_USER" -d "$POSTGRES_DB" --format=custom' >"$work/gate.dump"
say "backup: $(du -h "$work/gate.dump" | cut -f1)"
compose --profile produce down -v >/dev/null 2>&1
compose up -d --no-build db >/dev/null 2>&1
wait_healthy db 120
compose exec -T db sh -c 'pg_restore -U "$POSTGRES_USER" -d "$POSTGRES_DB" --no-owner --exit-on-error' <"$work/gate.dump"
compose up -d --no-build >/dev/null 2>&1 || die "compose up after the restore failed"
wait_healthy gate 120
snapshot "$work/after-restore"
diff -u "$work/before" "$work/after-restore" >&2 || die "the restored data differ from the backup's"

# -- 8. down ------------------------------------------------------------------------------------
phase "compose down -v"
compose --profile produce down -v >/dev/null 2>&1
[ -z "$(docker volume ls -q --filter "name=${project}_")" ] || die "a volume of $project is left"
say "  ($((SECONDS - phase_start)) s)"
say "passed in $((SECONDS - started)) s (sim target: $([ "$sim" = 1 ] && echo built || echo not built))"
