"""Collapse replicate rows to independent units (DESIGN §5): the table every claim uses.

Per unit and measure:
- a proportion that declares its trials measure: pooled successes / pooled trials,
  ``sum(p_i * m_i) / sum(m_i)``;
- a count that is the trials measure of some proportion: the sum over replicates
  (the pooled trials, so downstream binomial tests see the real number of trials);
- every other measure: the mean over replicates.
Covariates are unit-level (the ingest path guarantees they agree across replicates).
Sums use ``math.fsum`` so the result does not depend on floating-point order, and
units are sorted by their key so the table, and its hash, are deterministic.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from schemas import ExperimentSpec, UnitRow, UnitTable, canonical_json, decode_unit_key

from .hashing import sha256_text


def collapse_measures(
    spec: ExperimentSpec, replicates: Sequence[Mapping[str, float | int]]
) -> dict[str, float | int]:
    """The measures of one unit from those of its replicates (the rules above), by name.

    The one collapse of replicates: the unit table's here, and a claim's collapse of its
    units to a coarser unit (`claims.frame`). A proportion whose pooled trials are zero
    is the mean of its values (there is no trial to weight by). A trials count stays an
    int when its values are ints.
    """
    trials_measures = spec.trials_measures()
    out: dict[str, float | int] = {}
    for name, measure in spec.measures.items():
        values = [r[name] for r in replicates]
        if measure.trials is not None:
            trials = [r[measure.trials] for r in replicates]
            total = math.fsum(trials)
            if total > 0:
                out[name] = math.fsum(p * m for p, m in zip(values, trials, strict=True)) / total
            else:
                out[name] = math.fsum(values) / len(values)
        elif name in trials_measures:
            out[name] = sum(values) if all(type(v) is int for v in values) else math.fsum(values)
        else:
            out[name] = math.fsum(values) / len(values)
    return out


def collapse(spec: ExperimentSpec, records: Iterable[tuple[str, str, str, str]]) -> UnitTable:
    """Collapse stored records ``(unit_key, replicate, measures_json, covariates_json)``."""
    grouped: dict[str, tuple[list[dict[str, Any]], str]] = {}
    n_rows = 0
    for unit_key, _replicate, measures, covariates in records:
        n_rows += 1
        entry = grouped.setdefault(unit_key, ([], covariates))
        entry[0].append(json.loads(measures))
    units = []
    for unit_key in sorted(grouped):
        replicates, covariates = grouped[unit_key]
        units.append(
            UnitRow(
                unit=decode_unit_key(unit_key, spec.unit_keys),
                n_replicates=len(replicates),
                measures=collapse_measures(spec, replicates),
                covariates=json.loads(covariates),
            )
        )
    payload = canonical_json([u.model_dump(mode="json") for u in units])
    return UnitTable(
        experiment=spec.name,
        n_units=len(units),
        n_rows=n_rows,
        data_hash=sha256_text(payload),
        units=tuple(units),
    )
