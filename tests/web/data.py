"""The data the in-process dashboard tests look at: a small planted plan of the synthetic
producer, posted through the API in-process, and one claim of each kind on it."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

import httpx

from producers.synthetic import (
    DIVERSITY,
    PAIRWISE,
    SAMEBODY,
    SyntheticProducer,
)

#: planted effects, small enough for a few seconds on two cores
SMALL_PLANTED = {
    "base": "planted",
    "pairwise": {"n_bodies": 8, "seeds": 2, "source_sd": 0.5, "distance_slope": -0.6},
    "diversity": {"diversity_effect": 0.6, "heldouts": 6, "seeds": 2},
    "samebody": {"seeds": 10},
}

N_BOOT = 400
CLAIMS: dict[str, dict[str, Any]] = {
    "distance-beats-target-prior": {
        "kind": "beats_baseline", "experiment": PAIRWISE, "outcome": "transfer_gain",
        "hypothesis": "closer pairs transfer better than the target alone predicts",
        "predictor": {"covariate": "distance", "sign": -1},
        "baselines": ["target_prior", "scratch_only", "class_bit"], "metric": "spearman",
        "bootstrap": {"scheme": "cluster", "keys": ["target"]},
        "scheme_exception": "the tests read the synthetic pairs with this scheme on purpose",
    },
    "pairwise-law-distance": {
        "kind": "association", "experiment": PAIRWISE, "outcome": "transfer_gain",
        "hypothesis": "morphologically closer pairs transfer better",
        "x": {"covariate": "distance"}, "metric": "spearman", "direction": "negative",
        "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
        "scheme_exception": "the tests read the synthetic pairs with this scheme on purpose",
    },
    "closer-transfers-worse": {
        "kind": "association", "experiment": PAIRWISE, "outcome": "transfer_gain",
        "hypothesis": "the wrong sign on purpose: a fail",
        "x": {"covariate": "distance"}, "metric": "spearman", "direction": "positive",
        "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
        "scheme_exception": "the tests read the synthetic pairs with this scheme on purpose",
    },
    "law-within-one-target": {
        "kind": "association", "experiment": PAIRWISE, "outcome": "transfer_gain",
        "hypothesis": "one target's 7 sources cannot fill a crossed bootstrap: inconclusive",
        "x": {"covariate": "distance"}, "metric": "spearman", "direction": "negative",
        "where": {"target": "b00"},
        "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
    },
    "diversity-helps-at-fixed-budget": {
        "kind": "contrast", "experiment": DIVERSITY, "outcome": "success_fewshot",
        "factor": "k", "levels": [6, 1], "paired_by": ["heldout"], "direction": "greater",
        "volume_control": {"budget": "total_episodes"},
    },
    "same-body-beats-cross-body": {
        "kind": "contrast", "experiment": SAMEBODY, "measures": ["gain_same", "gain_cross"],
        "direction": "greater",
    },
    "sources-differ-beyond-noise": {
        "kind": "overdispersion", "experiment": PAIRWISE, "outcome": "success_transfer",
        "group_by": "target",
    },
    "transfer-gain-variance": {
        "kind": "variance_components", "experiment": PAIRWISE, "outcome": "transfer_gain",
        "factors": ["target", "source"],
    },
}


def claim(name: str, **change: Any) -> dict[str, Any]:
    """The spec of a claim of `CLAIMS`, with `change` applied."""
    return {"name": name, "n_boot": N_BOOT, "seed": 0, **CLAIMS[name], **change}


def load_synthetic(client: httpx.Client, plan: dict[str, Any] = SMALL_PLANTED) -> None:
    """Register, put the entities of, and post every row of the synthetic `plan`."""
    producer = SyntheticProducer()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plan.json"
        path.write_text(json.dumps(plan))
        name = str(path)
        for spec in producer.experiments():
            assert client.post("/experiments", json=spec.model_dump(mode="json")).is_success
        for entity in producer.entities(name):
            answer = client.put(
                f"/entities/{entity.kind}/{entity.name}", json={"attributes": entity.attributes}
            )
            assert answer.is_success, answer.text
        rows: dict[str, list[dict[str, Any]]] = {}
        stamp = {"name": producer.name, "version": producer.version, "run_id": "web-tests"}
        for item in producer.work(name):
            for row in producer.run(item):
                body = row.model_dump(mode="json", exclude_none=True)
                rows.setdefault(item.experiment, []).append({**body, "producer": stamp})
    for experiment, batch in rows.items():
        answer = client.post(f"/experiments/{experiment}/results", json={"rows": batch})
        assert answer.is_success, answer.text


def post_claims(client: httpx.Client) -> dict[str, Any]:
    """Post every claim of `CLAIMS`; the verdicts by claim name."""
    out = {}
    for name in CLAIMS:
        answer = client.post("/claims", json=claim(name))
        assert answer.status_code == 200, answer.text
        out[name] = answer.json()
    return out
