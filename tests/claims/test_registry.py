"""One registry: every kind of the ClaimSpec union is one module, and dispatch goes only
through `registry.KINDS` (registration checks and evaluation alike)."""

from __future__ import annotations

import typing
from typing import Any

import pytest

from gate_service.claims import (
    ClaimRefused,
    evaluate_claim,
    needs_rows,
    registry,
    validate_against_experiment,
)
from gate_service.claims.base import Report
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from schemas import ClaimSpec, ExperimentSpec
from schemas.claims import ClaimBase
from tests.claims.datasets import SPECS, claim, pairwise

ASSOCIATION = {
    "kind": "association",
    "experiment": PAIRWISE,
    "outcome": "transfer_gain",
    "x": {"covariate": "distance"},
    "n_boot": 200,
}


def _union_kinds() -> set[str]:
    members = typing.get_args(typing.get_args(ClaimSpec)[0])
    return {typing.get_args(m.model_fields["kind"].annotation)[0] for m in members}


def test_every_kind_of_the_union_has_one_module() -> None:
    assert set(registry.KINDS) == _union_kinds()
    for kind, module in registry.KINDS.items():
        assert module.__name__ == f"gate_service.claims.{kind}"
        assert callable(module.validate) and callable(module.evaluate)
        assert isinstance(module.NEEDS_ROWS, bool)
    assert [k for k, m in registry.KINDS.items() if m.NEEDS_ROWS] == ["variance_components"]


def test_the_isinstance_chain_is_gone() -> None:
    with pytest.raises(ModuleNotFoundError):
        __import__("gate_service.claims.validate")


class _Recorder:
    """A stand-in kind module that records what the registry hands it."""

    NEEDS_ROWS = True

    def __init__(self) -> None:
        self.calls: list[tuple[str, Any]] = []

    def validate(self, spec: Any, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
        self.calls.append(("validate", unit))
        if spec.outcome == "refuse_me":
            raise ClaimRefused("outcome: refused by the stand-in")

    def evaluate(self, spec: Any, data: Any, report: Report) -> Any:
        self.calls.append(("evaluate", report.unit))
        report.n_units = 7
        return report.build("descriptive", "from the stand-in")


def test_dispatch_goes_through_the_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    stand_in = _Recorder()
    monkeypatch.setitem(registry.KINDS, "association", stand_in)  # type: ignore[index]
    spec: ClaimBase = claim(**ASSOCIATION)
    assert needs_rows(spec)  # the stand-in's NEEDS_ROWS, not association's
    validate_against_experiment(spec, SPECS[PAIRWISE])
    assert stand_in.calls == [("validate", ("source", "target"))]
    data = pairwise(PairwiseConfig(n_bodies=5, seeds=2))
    evaluation = evaluate_claim(spec, data)
    assert (evaluation.verdict, evaluation.reason, evaluation.n_units) == (
        "descriptive",
        "from the stand-in",
        7,
    )
    assert [c[0] for c in stand_in.calls] == ["validate", "validate", "evaluate"]
    with pytest.raises(ClaimRefused, match="refused by the stand-in"):
        validate_against_experiment(
            claim(**{**ASSOCIATION, "outcome": "refuse_me"}),
            SPECS[PAIRWISE].model_copy(
                update={"measures": {**SPECS[PAIRWISE].measures, "refuse_me": {"type": "real"}}}
            ),
        )


def test_shared_checks_run_before_the_kind(monkeypatch: pytest.MonkeyPatch) -> None:
    stand_in = _Recorder()
    monkeypatch.setitem(registry.KINDS, "association", stand_in)  # type: ignore[index]
    with pytest.raises(ClaimRefused, match="^where.nope: 'nope' is not a unit key"):
        validate_against_experiment(claim(**ASSOCIATION, where={"nope": 1}), SPECS[PAIRWISE])
    assert stand_in.calls == []
