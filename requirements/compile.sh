#!/usr/bin/env bash
# Regenerates the locks of this folder from pyproject.toml (docs/lock.md says when and why):
#
#   lock.txt          everything: the dependencies, the sim, test and ray extras and the build
#                     backend (requirements/build.in); .ci/run and data/README.md install it
#   lock-service.txt  the dependencies and the build backend: docker/'s service image
#   lock-sim.txt      the same plus the sim extra: docker/'s producer image
#
# The two smaller locks are compiled with lock.txt as their constraints, so every package
# they hold has lock.txt's version and hashes (tests/test_lock.py checks it).
#
#   bash requirements/compile.sh                        keep every version that still fits
#   bash requirements/compile.sh --upgrade-package jax  move one package (and what it needs)
#   bash requirements/compile.sh --upgrade              move everything to the newest versions
#
# Needs uv (`pip install uv==0.13.15`, or UV=/path/to/uv). Extra arguments go to the
# compilation of lock.txt; the existing lock.txt is uv's preference, so without --upgrade*
# a version changes only where pyproject.toml no longer admits it.
set -euo pipefail
cd "$(dirname "$0")/.."
UV="${UV:-uv}"
common=(--universal --python-version 3.11 --generate-hashes --quiet
  --custom-compile-command "bash requirements/compile.sh")
"$UV" pip compile pyproject.toml requirements/build.in --all-extras "${common[@]}" "$@" \
  -o requirements/lock.txt
"$UV" pip compile pyproject.toml requirements/build.in "${common[@]}" \
  -c requirements/lock.txt -o requirements/lock-service.txt
"$UV" pip compile pyproject.toml requirements/build.in --extra sim "${common[@]}" \
  -c requirements/lock.txt -o requirements/lock-sim.txt
