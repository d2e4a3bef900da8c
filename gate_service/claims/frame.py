"""The claim's units as arrays: `where` filtering, re-collapsing to the claim's unit, codes.

A frame starts from the collapsed unit table (or, when the claim's unit
includes the replicate key, from the raw rows: seeds counted as units),
keeps the records that match `where`, and groups them by the claim's unit.
Grouping several records into one unit (a unit that is a subset of the
experiment's keys, e.g. ``[target]`` or ``[seed]``) collapses them the way
the unit table collapses replicates: a proportion with trials is pooled
(sum p*m / sum m), a trials count is summed, any other measure is the mean
over the grouped records (each record weighs the same). Labels (unit keys,
covariates, the replicate key) survive where they are constant within the
new unit; asking for one that varies is a `ClaimRefused`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from schemas import ExperimentSpec
from schemas.claims import ClaimBase

from ..units import collapse_measures
from .base import ClaimData, ClaimRefused, Inconclusive
from .names import effective_unit, is_default_unit, uses_replicates

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def normalise(value: Any) -> str:
    """A comparable text form: 6, 6.0 and "6" are all "6"; True is "true"."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isfinite(value) and value.is_integer():
            return str(int(value))
        return repr(value)
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value
        if math.isfinite(number) and value.strip() == value:
            return normalise(number)
        return value
    return json.dumps(value, sort_keys=True)


@dataclass(frozen=True)
class _Record:
    labels: dict[str, Any]
    measures: Mapping[str, float]
    n_rows: int


_MISSING = object()


@dataclass(frozen=True, eq=False)
class Frame:
    """n independent units of one claim.

    Attributes:
        unit: the claim's unit keys.
        labels: (n,) per unit, the unit keys, covariates and replicate key
            that are constant within it.
        measures: measure name -> (n,) float64.
        n_rows: (n,) raw rows behind each unit.
        experiment: the experiment (measure types, trials).
    """

    unit: tuple[str, ...]
    labels: tuple[Mapping[str, Any], ...]
    measures: Mapping[str, FloatArray]
    n_rows: IntArray
    experiment: ExperimentSpec

    @property
    def n(self) -> int:
        return len(self.labels)

    @property
    def total_rows(self) -> int:
        return int(self.n_rows.sum()) if self.n else 0

    def values(self, name: str) -> list[Any]:
        """Per-unit values of a label (unit key / covariate / replicate key)."""
        out = []
        for labels in self.labels:
            value = labels.get(name, _MISSING)
            if value is _MISSING:
                raise ClaimRefused(
                    f"{name}: {name!r} is not constant within the claim's unit "
                    f"{list(self.unit)} (unit {self.unit_name(labels)})"
                )
            out.append(value)
        return out

    def keys(self, name: str) -> list[str]:
        """Per-unit normalised text of a label, for grouping and level codes."""
        return [normalise(v) for v in self.values(name)]

    def codes(self, name: str) -> IntArray:
        """Integer level codes 0..L-1 (sorted text order) of a label, shape (n,)."""
        _, codes = np.unique(np.array(self.keys(name), dtype=object), return_inverse=True)
        return codes.astype(np.int64).reshape(-1)

    def numeric(self, name: str) -> FloatArray:
        """A measure, or a label read as a number (bools as 0/1, numeric text parsed)."""
        if name in self.measures:
            return self.measures[name]
        out = np.empty(self.n, dtype=np.float64)
        for i, value in enumerate(self.values(name)):
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ClaimRefused(f"{name}: value {value!r} is not a number") from None
            if not math.isfinite(number):
                raise ClaimRefused(f"{name}: value {value!r} is not finite")
            out[i] = number
        return out

    def unit_name(self, labels: Mapping[str, Any]) -> str:
        return "/".join(str(labels.get(k, "?")) for k in self.unit)

    def subset(self, mask: Sequence[bool] | NDArray[np.bool_]) -> Frame:
        keep = np.asarray(mask, dtype=bool)
        return Frame(
            unit=self.unit,
            labels=tuple(lab for lab, k in zip(self.labels, keep, strict=True) if k),
            measures={name: values[keep] for name, values in self.measures.items()},
            n_rows=self.n_rows[keep],
            experiment=self.experiment,
        )


def _records(spec: ClaimBase, data: ClaimData) -> list[_Record]:
    experiment = data.experiment
    if uses_replicates(spec, experiment):
        if data.rows is None:
            raise ValueError(
                "ClaimData.rows is required: the claim's unit includes the replicate key "
                "(needs_rows(spec) is True)"
            )
        key = experiment.replicate_key
        assert key is not None
        return [
            _Record(
                {
                    **row.unit,
                    key: "" if row.replicate is None else str(row.replicate),
                    **row.covariates,
                },
                row.measures,
                1,
            )
            for row in data.rows
        ]
    return [
        _Record({**u.unit, **u.covariates}, u.measures, int(u.n_replicates))
        for u in data.table.units
    ]


def _matches(record: _Record, where: Mapping[str, Any]) -> bool:
    for name, wanted in where.items():
        options = wanted if isinstance(wanted, list | tuple) else [wanted]
        if normalise(record.labels.get(name)) not in {normalise(v) for v in options}:
            return False
    return True


def _collapse(group: list[_Record], experiment: ExperimentSpec) -> _Record:
    # the unit table's own collapse, one level up (pooled trials, summed counts, means)
    collapsed = collapse_measures(experiment, [r.measures for r in group])
    measures = {name: float(value) for name, value in collapsed.items()}
    labels: dict[str, Any] = {}
    for name, value in group[0].labels.items():
        if all(name in r.labels and r.labels[name] == value for r in group[1:]):
            labels[name] = value
    return _Record(labels, measures, sum(r.n_rows for r in group))


def build_frame(spec: ClaimBase, data: ClaimData) -> Frame:
    """The claim's units after `where`, collapsed to the claim's unit.

    Raises:
        Inconclusive: no unit matches `where`.
    """
    experiment = data.experiment
    unit = effective_unit(spec, experiment)
    records = [r for r in _records(spec, data) if _matches(r, spec.where)]
    if not records:
        where = f" match where {json.dumps(spec.where, sort_keys=True)}" if spec.where else ""
        raise Inconclusive(f"no units{where}: there is nothing to evaluate")
    if is_default_unit(unit, experiment):
        collapsed = records
    else:
        groups: dict[tuple[str, ...], list[_Record]] = {}
        for record in records:
            key = tuple(str(record.labels[k]) for k in unit)
            groups.setdefault(key, []).append(record)
        collapsed = [_collapse(groups[key], experiment) for key in sorted(groups)]
    collapsed.sort(key=lambda r: tuple(str(r.labels[k]) for k in unit))
    return _frame(unit, collapsed, experiment)


def _frame(unit: tuple[str, ...], records: list[_Record], experiment: ExperimentSpec) -> Frame:
    measures = {
        name: np.array([float(r.measures[name]) for r in records], dtype=np.float64)
        for name in experiment.measures
    }
    return Frame(
        unit=unit,
        labels=tuple(r.labels for r in records),
        measures=measures,
        n_rows=np.array([r.n_rows for r in records], dtype=np.int64),
        experiment=experiment,
    )


def _base_where(spec: ClaimBase, experiment: ExperimentSpec) -> dict[str, Any]:
    return {k: v for k, v in spec.where.items() if k != experiment.replicate_key}


def base_frame(spec: ClaimBase, data: ClaimData) -> Frame:
    """The experiment's own units (the collapsed table) after `where`, for guards.

    A `where` on the replicate key (possible only when the claim counts seeds as
    units) does not apply at this level and is ignored.
    """
    experiment = data.experiment
    where = _base_where(spec, experiment)
    records = [
        _Record({**u.unit, **u.covariates}, u.measures, int(u.n_replicates))
        for u in data.table.units
    ]
    return _frame(
        tuple(experiment.unit_keys), [r for r in records if _matches(r, where)], experiment
    )


def row_frame(spec: ClaimBase, data: ClaimData) -> Frame | None:
    """One unit per raw row (after `where`), or None without rows: for tests over seeds."""
    if data.rows is None:
        return None
    experiment = data.experiment
    key = experiment.replicate_key
    unit = tuple(experiment.unit_keys) + ((key,) if key is not None else ())
    records = []
    for row in data.rows:
        labels: dict[str, Any] = {**row.unit, **row.covariates}
        if key is not None:
            labels[key] = "" if row.replicate is None else str(row.replicate)
        records.append(_Record(labels, row.measures, 1))
    return _frame(unit, [r for r in records if _matches(r, spec.where)], experiment)
