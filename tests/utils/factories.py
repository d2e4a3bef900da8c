"""Factories for experiment specs and rows, shared by the service tests."""

from __future__ import annotations

from typing import Any

PAIRWISE: dict[str, Any] = {
    "name": "embodiment.pairwise.v1",
    "description": "frozen-core BC transfer over ordered cross-morphology pairs",
    "unit_keys": ["source", "target"],
    "replicate_key": "seed",
    "measures": {
        "success_transfer": {"type": "proportion", "trials": "n_eval"},
        "success_scratch": {"type": "proportion", "trials": "n_eval"},
        "transfer_gain": {"type": "real"},
        "n_eval": {"type": "count"},
    },
    "covariates": {"distance": "real", "class_match": "bool"},
    "entities": {"source": "morphology", "target": "morphology"},
}

NO_REPLICATE: dict[str, Any] = {
    "name": "plain.v1",
    "unit_keys": ["target"],
    "measures": {"score": {"type": "real"}},
}


def row(
    source: str = "ur5e",
    target: str = "panda",
    seed: int | str | None = 0,
    *,
    transfer: float = 0.42,
    scratch: float = 0.38,
    n_eval: int = 50,
    distance: float = 1.7,
    class_match: bool = True,
    run_id: str = "r1",
) -> dict[str, Any]:
    out: dict[str, Any] = {
        "unit": {"source": source, "target": target},
        "measures": {
            "success_transfer": transfer,
            "success_scratch": scratch,
            "transfer_gain": transfer - scratch,
            "n_eval": n_eval,
        },
        "covariates": {"distance": distance, "class_match": class_match},
        "producer": {"name": "embodiment", "version": "0.1.0", "run_id": run_id},
    }
    if seed is not None:
        out["replicate"] = seed
    return out


def pair_rows(
    n: int, *, prefix: str = "s", seeds: int = 1, run_id: str = "r1"
) -> list[dict[str, Any]]:
    """``n`` distinct units (source = prefix+i, target = 't'), ``seeds`` replicates each."""
    return [
        row(f"{prefix}{i}", "t", seed, run_id=run_id, distance=float(i % 7))
        for i in range(n)
        for seed in range(seeds)
    ]
