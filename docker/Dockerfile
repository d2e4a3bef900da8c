# The gate's images, built from the repository root:
#
#   docker build -f docker/Dockerfile --target service  -t cross-embodiment-gate:latest .
#   docker build -f docker/Dockerfile --target producer -t cross-embodiment-gate-producer:latest .
#
# - service: the installed package (no source tree, no build tools), run as the non-root
#   user `gate` (uid 10001): `gate serve --host 0.0.0.0`, HEALTHCHECK on /healthz. It is
#   configured by the GATE_* environment variables of the README (GATE_DATABASE_URL, ...);
#   without one it serves the embedded SQLite file /var/lib/gate/gate.db.
# - producer: the same plus the `sim` extra (MuJoCo, MJX, JAX) for the embodiment producer;
#   the synthetic producer runs from either image.
# Both install from the locks (requirements/lock-service.txt, lock-sim.txt: every version
# and hash, compiled with requirements/lock.txt as constraints; docs/lock.md).
#
# Build arguments:
# - BASE_IMAGE (python:3.11-slim): any image with python >= 3.11 at /usr/local/bin/python
#   and its venv module.
# - PIP_INSTALL_ARGS (empty): extra arguments of every pip install here, e.g. a mirror
#   (--index-url ...), or an offline build from wheels put in docker/wheelhouse/:
#   --build-arg PIP_INSTALL_ARGS="--no-index --find-links /wheelhouse" (docker/test.sh
#   builds that way; the wheelhouse stays in the build stages, never in an image).
# No secret is read at build time: the database password and tokens come at run time.
#
# With the legacy builder put --target first: it builds every stage before the target,
# and the stages are ordered so that --target service never builds the sim extra.

ARG BASE_IMAGE=python:3.11-slim

# -- build: a virtual environment at /opt/gate with the dependencies, then the wheel --------
FROM ${BASE_IMAGE} AS build
ARG PIP_INSTALL_ARGS=""
ENV PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1
COPY docker/wheelhouse/ /wheelhouse/
RUN python -m venv /opt/gate
# The dependencies and the build backend from the lock alone (every version and hash;
# docs/lock.md), so that a source change reuses this layer.
COPY requirements/lock-service.txt requirements/lock-sim.txt /src/requirements/
RUN /opt/gate/bin/pip install $PIP_INSTALL_ARGS --require-hashes -r /src/requirements/lock-service.txt
COPY pyproject.toml /src/pyproject.toml
COPY README.md /src/README.md
COPY schemas /src/schemas
COPY gate_client /src/gate_client
COPY gate_service /src/gate_service
COPY producers /src/producers
COPY migrations /src/migrations
# built with the locked setuptools installed above (no isolated, unlocked build env)
RUN /opt/gate/bin/pip wheel $PIP_INSTALL_ARGS --no-deps --no-build-isolation --wheel-dir /dist /src \
 && /opt/gate/bin/pip install $PIP_INSTALL_ARGS --no-deps /dist/*.whl \
 && /opt/gate/bin/pip check
COPY docker/healthcheck.py /opt/gate/bin/gate-healthcheck

# -- runtime: what both images share --------------------------------------------------------
FROM ${BASE_IMAGE} AS runtime
RUN groupadd --system --gid 10001 gate \
 && useradd --system --uid 10001 --gid gate --home-dir /var/lib/gate --create-home \
      --shell /usr/sbin/nologin gate
ENV PATH=/opt/gate/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1
WORKDIR /var/lib/gate
USER 10001:10001

# -- service ----------------------------------------------------------------------------------
FROM runtime AS service
COPY --from=build /opt/gate /opt/gate
EXPOSE 8000
# /healthz of the `gate serve` that runs as PID 1, at its own --host/--port.
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s --retries=3 \
  CMD ["python", "/opt/gate/bin/gate-healthcheck"]
CMD ["gate", "serve", "--host", "0.0.0.0"]

# -- producer: the service image's environment plus the sim extra ----------------------------
FROM build AS build-sim
ARG PIP_INSTALL_ARGS=""
RUN /opt/gate/bin/pip install $PIP_INSTALL_ARGS --require-hashes -r /src/requirements/lock-sim.txt \
 && /opt/gate/bin/pip check

FROM runtime AS producer
COPY --from=build-sim /opt/gate /opt/gate
# Robot models: mount a Menagerie copy and set MENAGERIE_ROOT, or let mujoco_menagerie
# download them (needs internet) into the gate user's home.
CMD ["gate", "produce", "--help"]
