"""The gate's Python client: register an experiment, post its rows, ask a claim.

One client for users and producers. Its transport is `producers.client.GateClient` (the
runner's and the CLI's: retries with backoff on connection errors, 429 and 5xx; a 4xx is
final); `Gate` adds what a user's script needs on top of it, typed on `schemas/`::

    from gate_client import Gate

    g = Gate("http://127.0.0.1:8000", token=None)
    g.register({"name": "my.experiment.v1", "unit_keys": ["task"], "replicate_key": "seed",
                "measures": {"success_new": {"type": "proportion"},
                             "success_old": {"type": "proportion"}}})
    g.post(frame)                 # a pandas DataFrame or a list of rows
    verdict = g.claim({"name": "new-beats-old", "kind": "contrast",
                       "experiment": "my.experiment.v1",
                       "measures": ["success_new", "success_old"], "direction": "greater"})
    print(verdict.verdict, verdict.reason)

This package imports the wire models (`schemas`), the transport and httpx, never the
service: a producer or a notebook can use it against any gate over HTTP.
"""

from __future__ import annotations

from producers.client import ServiceError, ServiceRefused

from .gate import Gate, RowError

__all__ = ["Gate", "RowError", "ServiceError", "ServiceRefused"]
