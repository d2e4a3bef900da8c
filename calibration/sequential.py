"""Calibration of looks at growing data: peeking with and without the sequential rules.

The peeking scenario of issue 27: an association claim (Spearman, direction
``positive``, alpha = 0.05, so a one-sided false-pass rate of 0.025) on pure
noise, x and y independent N(0, 1), evaluated after each of 10 batches of 8 iid
units (n = 8, 16, ..., 80). The counted event is a pass at any look.

- ``.before``: every look tested at alpha (the rule before looks were counted):
  about 0.10, four times the nominal 0.025;
- ``.open_ended``: the default of a claim with neither plan nor sequential,
  look k at 6 alpha / (pi^2 k^2);
- ``.obrien_fleming`` and ``.pocock``: ``plan: {units: 80}``, ``sequential:
  {looks: 10, spending: ...}``.

Pocock spends alpha early, at n = 16 to 40, at one-sided levels near 0.004, where
the association's percentile bootstrap interval of a Spearman correlation alone is
too narrow (16/300 = 0.053 [0.031, 0.085] of null datasets passed, with 1,000 draws
and with 10,000 alike): the spending was right, each look's test was not valid at
its nominal level. An iid association's pass now also needs its permutation p below
the level (`gate_service.claims.association`), and Pocock holds the level here too
(docs/sequential.md). ``contrast.pocock`` runs the same looks on a paired contrast
(d ~ N(0, 1), direction greater), whose t interval and exact sign-flip test hold
their level at every n.

Each look is the service's own: `gate_service.verdicts.sequential.evaluate_look` on the
claim version's earlier verdicts, exactly as `claim_service.evaluate` calls it;
a trial stops at a final look (a crossing) as a producer with
``--until-decided`` would.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from gate_service.verdicts.sequential import evaluate_look
from gate_service.verdicts.service import make_verdict
from schemas import ClaimSpec, Evaluation, ExperimentSpec, Verdict

from . import Scenario
from .data import Row, claim_data, claim_spec

ALPHA = 0.05
N_BOOT = 1000
LOOKS, BATCH = 10, 8
#: one-sided nominal 0.025 plus the binomial slack of 300 datasets (3 standard errors)
BOUND = 0.052
#: the same for 200 datasets
BOUND_200 = 0.058

NOISE = ExperimentSpec.model_validate(
    {
        "name": "calibration.peeking",
        "description": "independent x and y per seed",
        "unit_keys": ["seed"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)


def peeking_spec(**sequential: Any) -> ClaimSpec:
    """The association claim of the scenario, with the given plan/sequential fields."""
    return claim_spec(
        name="peeking",
        kind="association",
        experiment=NOISE.name,
        outcome="y",
        x={"covariate": "x"},
        direction="positive",
        alpha=ALPHA,
        n_boot=N_BOOT,
        **sequential,
    )


def run_looks(spec: ClaimSpec, looks: Sequence[ClaimData]) -> list[Evaluation]:
    """The evaluations of `spec` at each of `looks` (growing data), each a look after the
    verdicts before it, until one is final."""
    history: list[Verdict] = []
    out: list[Evaluation] = []
    for data in looks:
        data_hash = data.table.data_hash

        def at_level(at: Any, data: ClaimData = data) -> Evaluation:
            return evaluate_claim(at, data)

        evaluation = evaluate_look(spec, data, history, data_hash, at_level)
        out.append(evaluation)
        history.append(
            make_verdict(
                spec,
                evaluation,
                version=1,
                spec_hash="",
                data_hash=data_hash,
                preregistered=False,
            )
        )
        if evaluation.sequential is not None and evaluation.sequential.final:
            break
    return out


def noise_looks(rng: np.random.Generator) -> list[ClaimData]:
    """The 10 growing datasets of one trial (pure noise)."""
    n = LOOKS * BATCH
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    rows: list[Row] = [
        ({"seed": f"{i:04d}"}, None, {"y": float(y[i])}, {"x": float(x[i])}) for i in range(n)
    ]
    return [claim_data(NOISE, rows[: BATCH * (k + 1)]) for k in range(LOOKS)]


def passed_before(rng: np.random.Generator) -> bool:
    """The old rule: each look at alpha; a pass at any look."""
    spec = peeking_spec(sequential={"looks": 1})
    return any(evaluate_claim(spec, data).verdict == "pass" for data in noise_looks(rng))


def _passed_under(spec: ClaimSpec) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return any(e.verdict == "pass" for e in run_looks(spec, noise_looks(rng)))

    return trial


SPECS: dict[str, ClaimSpec] = {
    "open_ended": peeking_spec(),
    "obrien_fleming": peeking_spec(
        plan={"units": LOOKS * BATCH},
        sequential={"looks": LOOKS, "spending": "obrien_fleming"},
    ),
    "pocock": peeking_spec(
        plan={"units": LOOKS * BATCH}, sequential={"looks": LOOKS, "spending": "pocock"}
    ),
}

PAIRED = ExperimentSpec.model_validate(
    {
        "name": "calibration.peeking.paired",
        "description": "paired measures per seed",
        "unit_keys": ["seed"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)
CONTRAST = claim_spec(
    name="peeking-contrast",
    kind="contrast",
    experiment=PAIRED.name,
    measures=["a", "b"],
    direction="greater",
    alpha=ALPHA,
    n_boot=N_BOOT,
    plan={"units": LOOKS * BATCH},
    sequential={"looks": LOOKS, "spending": "pocock"},
)


def null_pairs(rng: np.random.Generator) -> list[ClaimData]:
    """The 10 growing datasets of one paired trial (no difference)."""
    n = LOOKS * BATCH
    d = rng.standard_normal(n)
    rows: list[Row] = [
        ({"seed": f"{i:04d}"}, None, {"a": float(d[i]), "b": 0.0}, {}) for i in range(n)
    ]
    return [claim_data(PAIRED, rows[: BATCH * (k + 1)]) for k in range(LOOKS)]


def _contrast_passed(rng: np.random.Generator) -> bool:
    return any(e.verdict == "pass" for e in run_looks(CONTRAST, null_pairs(rng)))


SCENARIOS: list[Scenario] = [
    Scenario(
        name="sequential.peeking.before",
        description=f"association on pure noise, {LOOKS} looks of {BATCH} iid units, each "
        "look at alpha (the old rule); counted: a pass at any look",
        trial=passed_before,
        nominal=ALPHA / 2,
        bound=BOUND,
        fast_datasets=200,
    ),
    *(
        Scenario(
            name=f"sequential.peeking.{label}",
            description=f"association on pure noise, {LOOKS} looks of {BATCH} iid units, "
            f"rule {label}; counted: a pass at any look",
            trial=_passed_under(spec),
            nominal=ALPHA / 2,
            bound=BOUND,
            fast_datasets=300,
        )
        for label, spec in SPECS.items()
    ),
    Scenario(
        name="sequential.peeking.contrast.pocock",
        description=f"paired contrast on pure noise, {LOOKS} looks of {BATCH} pairs, "
        "Lan-DeMets Pocock; counted: a pass at any look",
        trial=_contrast_passed,
        nominal=ALPHA / 2,
        bound=BOUND_200,
        fast_datasets=200,  # its sign-flip tests cost 3x an association's looks
    ),
]
