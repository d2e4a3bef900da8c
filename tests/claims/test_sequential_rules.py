"""The look rules of `gate_service.verdicts.sequential`, in-process (the service calls the same
`evaluate_look`; `tests/service/test_sequential.py` runs it through the API)."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.data import Row, claim_data, claim_spec
from calibration.sequential import run_looks
from gate_service.claims import ClaimData, ClaimRefused, evaluate_claim
from gate_service.stats.sequential import Futility, group_sequential_boundaries
from gate_service.verdicts.sequential import evaluate_look
from gate_service.verdicts.service import make_verdict
from schemas import ExperimentSpec

PAIRED = ExperimentSpec.model_validate(
    {
        "name": "rules.paired",
        "unit_keys": ["seed"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)


def looks(a: np.ndarray, b: np.ndarray, batch: int) -> list[ClaimData]:
    rows: list[Row] = [
        ({"seed": f"{i:04d}"}, None, {"a": float(x), "b": float(y)}, {})
        for i, (x, y) in enumerate(zip(a, b, strict=True))
    ]
    return [claim_data(PAIRED, rows[:end]) for end in range(batch, len(rows) + 1, batch)]


def spec(**fields: object):  # type: ignore[no-untyped-def]
    return claim_spec(
        kind="contrast",
        experiment=PAIRED.name,
        measures=["a", "b"],
        direction="greater",
        n_boot=500,
        **fields,
    )


def test_futility_stops_a_wrong_way_claim_as_a_final_fail() -> None:
    rng = np.random.default_rng(0)
    d = rng.normal(-1.0, 1.0, 80)
    claim = spec(
        plan={"units": 80},
        sequential={"looks": 4, "spending": "obrien_fleming", "futility": {"beta": 0.2}},
    )
    out = run_looks(claim, looks(d, np.zeros(80), 20))
    assert len(out) == 1 and out[0].verdict == "fail"
    look = out[0].sequential
    assert look is not None and look.final and look.decision == "fail"
    bounds = group_sequential_boundaries([0.25], alpha=0.025, futility=Futility(0.2), final=False)
    assert bounds.lower is not None
    assert look.futility_boundary == pytest.approx(float(bounds.lower[0]))
    assert out[0].reason.startswith("futility: z")


def test_the_same_data_are_the_same_look() -> None:
    rng = np.random.default_rng(1)
    data = looks(rng.normal(0, 1, 16), np.zeros(16), 8)
    claim = spec()
    first = evaluate_look(claim, data[0], [], data[0].table.data_hash,
                          lambda at: evaluate_claim(at, data[0]))  # fmt: skip
    verdict = make_verdict(claim, first, version=1, spec_hash="", data_hash=data[0].table.data_hash,
                           preregistered=False)  # fmt: skip
    again = evaluate_look(claim, data[0], [verdict], data[0].table.data_hash,
                          lambda at: evaluate_claim(at, data[0]))  # fmt: skip
    assert again == first
    second = evaluate_look(claim, data[1], [verdict], data[1].table.data_hash,
                           lambda at: evaluate_claim(at, data[1]))  # fmt: skip
    assert second.sequential is not None and second.sequential.look == 2


def test_no_new_information_is_no_look() -> None:
    rng = np.random.default_rng(2)
    data = looks(rng.normal(0, 1, 16), np.zeros(16), 8)
    claim = spec(plan={"units": 40}, sequential={"looks": 5})
    first = run_looks(claim, [data[0]])[0]
    history = [make_verdict(claim, first, version=1, spec_hash="", data_hash="h1",
                            preregistered=False)]  # fmt: skip
    # other data (a changed row), no more units: not a look
    same_size = looks(rng.normal(0, 1, 8), np.zeros(8), 8)[0]
    again = evaluate_look(claim, same_size, history, "h2",
                          lambda at: evaluate_claim(at, same_size))  # fmt: skip
    assert again.verdict == "interim"
    assert again.sequential is not None and again.sequential.counted is False


def test_anytime_passes_a_clear_success_rate_contrast() -> None:
    rng = np.random.default_rng(3)
    a = rng.binomial(1, 0.85, 200).astype(float)
    b = rng.binomial(1, 0.25, 200).astype(float)
    out = run_looks(spec(sequential={"method": "anytime"}), looks(a, b, 20))
    last = out[-1]
    assert last.verdict == "pass" and last.sequential is not None and last.sequential.final
    assert last.sequential.rule == "anytime" and len(out) < 10
    assert last.ci is not None and last.ci[0] > 0.0
    assert last.tests["anytime"]["ci"] == list(last.ci)
    assert not last.warnings  # each look's pairs extend the previous look's


def test_anytime_refuses_outcomes_outside_0_1() -> None:
    data = looks(np.full(10, 2.0) + np.arange(10), np.zeros(10), 10)
    claim = spec(sequential={"method": "anytime"})
    with pytest.raises(ClaimRefused, match="sequential.method: anytime needs outcomes in"):
        run_looks(claim, data)


def test_per_key_fraction_is_the_smallest_share_of_a_keys_planned_levels() -> None:
    from tests.claims.datasets import distance_law, distance_world

    data = distance_world(-0.8)  # 8 sources and 8 targets
    planned = distance_law(plan={"per_key": {"target": 16, "source": 8}})

    def at_level(at: object) -> object:
        return evaluate_claim(at, data)  # type: ignore[arg-type]

    out = evaluate_look(planned, data, [], data.table.data_hash, at_level)
    look = out.sequential
    # target: 8 of 16 levels, source: 8 of 8: the plan is half reached, the look interim
    assert look is not None and look.rule == "planned" and look.units_seen == 8
    assert look.information_fraction == pytest.approx(0.5)
    assert out.verdict == "interim" and not look.final
    reached = distance_law(plan={"per_key": {"target": 8, "source": 8}})
    done = evaluate_look(reached, data, [], data.table.data_hash, at_level)
    assert done.sequential is not None and done.sequential.information_fraction == 1.0
    assert done.verdict == "pass" and done.sequential.final
