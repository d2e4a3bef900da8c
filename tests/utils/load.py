"""Client processes for the concurrency and crash tests (importable, so they can be spawned)."""

from __future__ import annotations

import time
from typing import Any

import httpx

from tests.utils.factories import row


def batch_rows(prefix: str, start: int, size: int, run_id: str) -> list[dict[str, Any]]:
    return [row(f"{prefix}{i}", "t", 0, run_id=run_id) for i in range(start, start + size)]


def post_many(
    url: str, experiment: str, prefix: str, n_rows: int, batch: int, start_at: float
) -> dict[str, Any]:
    """Post ``n_rows`` distinct rows in batches; report what the service answered."""
    while time.time() < start_at:  # start all clients at one moment
        time.sleep(0.001)
    inserted, errors = 0, []
    with httpx.Client(base_url=url, timeout=120) as client:
        for start in range(0, n_rows, batch):
            rows = batch_rows(prefix, start, batch, f"{prefix}{start}")
            answer = client.post(f"/experiments/{experiment}/results", json={"rows": rows})
            if answer.status_code == 200:
                inserted += answer.json()["inserted"]
            else:
                errors.append(f"{answer.status_code}: {answer.text[:300]}")
    return {"inserted": inserted, "errors": errors}
