"""`Gate`: the user-facing client (register, post, claim, verdicts) over the shared transport."""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from pydantic import TypeAdapter, ValidationError

from producers.client import GateClient, ServiceRefused
from schemas import (
    MAX_BATCH_ROWS,
    ClaimSpec,
    Dashboard,
    Entity,
    ExperimentInfo,
    ExperimentSpec,
    IngestResponse,
    ProducerInfo,
    Registration,
    ResultRow,
    UnitTable,
    Verdict,
)

if TYPE_CHECKING:
    import pandas as pd

#: Rows per POST unless told otherwise (the service takes up to `MAX_BATCH_ROWS`).
DEFAULT_BATCH_ROWS = 5_000

_CLAIM = TypeAdapter(ClaimSpec)


class RowError(ValueError):
    """A row (or a DataFrame cell) does not fit the experiment; nothing was posted."""


def read_spec_file(path: str | Path) -> dict[str, Any]:
    """A YAML or JSON file holding one object (YAML is a superset of JSON)."""
    path = Path(path)
    try:
        loaded = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RowError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise RowError(f"{path}: not valid YAML or JSON: {exc}") from None
    if not isinstance(loaded, dict):
        raise RowError(f"{path}: expected one object (a mapping), got {type(loaded).__name__}")
    return loaded


def _as_model(value: Any, model: type[ExperimentSpec]) -> ExperimentSpec:
    if isinstance(value, model):
        return value
    if isinstance(value, (str, Path)):
        value = read_spec_file(value)
    return model.model_validate(value)


class Gate:
    """A gate service at ``url``, with an optional bearer ``token`` (or an open `GateClient`).

    Every call goes over HTTP through `GateClient` (retries on connection errors, 429 and
    5xx). A 4xx answer raises `ServiceRefused` with the service's detail; a row that does
    not fit its experiment raises `RowError` before anything is sent.
    """

    def __init__(
        self,
        url: str | GateClient,
        token: str | None = None,
        *,
        timeout: float = 60.0,
        retries: int = 5,
        producer: ProducerInfo | Mapping[str, str] | None = None,
    ) -> None:
        self.http = (
            url
            if isinstance(url, GateClient)
            else GateClient(url, token, timeout=timeout, retries=retries)
        )
        self.producer = ProducerInfo.model_validate(producer) if producer is not None else None
        self._specs: dict[str, ExperimentSpec] = {}
        self._last: str | None = None

    def close(self) -> None:
        self.http.close()

    def __enter__(self) -> Gate:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # experiments and entities

    def register(self, spec: ExperimentSpec | Mapping[str, Any] | str | Path) -> ExperimentInfo:
        """Register an experiment (a spec, a dict, or a YAML/JSON file); the same spec
        again is a no-op, another spec under the same name is refused (409)."""
        return self.register_reporting(spec)[0]

    def register_reporting(
        self, spec: ExperimentSpec | Mapping[str, Any] | str | Path
    ) -> tuple[ExperimentInfo, bool]:
        """`register`, and whether this call registered it (False: already registered)."""
        model = _as_model(spec, ExperimentSpec)
        response = self.http.request(
            "POST",
            "/experiments",
            f"registering experiment {model.name}",
            json=model.model_dump(mode="json", exclude_none=True),
        )
        info = ExperimentInfo.model_validate_json(response.content)
        self._specs[model.name] = info.spec
        self._last = model.name
        return info, response.status_code == 201

    def experiment(self, name: str) -> ExperimentInfo:
        """The registered experiment ``name`` (its spec, row and unit counts)."""
        info = self.http.experiment(name)
        if info is None:
            raise ServiceRefused(404, f"experiment {name!r} is not registered", f"reading {name}")
        self._specs[name] = info.spec
        return info

    def entity(self, kind: str, name: str, attributes: Mapping[str, Any]) -> None:
        """Create or update an entity (e.g. ``morphology``/``ur5e`` with ``class``)."""
        entity = Entity.model_validate({"kind": kind, "name": name, "attributes": attributes})
        self.http.put_entity(entity)

    # rows

    def post(
        self,
        rows: pd.DataFrame | Iterable[ResultRow | Mapping[str, Any]],
        experiment: str | None = None,
        *,
        batch_rows: int = DEFAULT_BATCH_ROWS,
    ) -> IngestResponse:
        """Post rows to ``experiment`` (default: the one registered last) in batches.

        ``rows`` is a pandas DataFrame or a list of rows. A DataFrame (or a flat dict)
        has one column per unit key, the replicate key, every measure and every
        covariate, under the experiment's own names; a `ResultRow` (or a dict with
        ``unit`` and ``measures``) is taken as it is. Every row is checked before the
        first batch is sent, here and, over several batches, by the service (a dry run
        of each); posting again is safe (stored rows count as duplicates), so a batch
        whose answer was lost is retried.
        """
        name = experiment if experiment is not None else self._last
        if name is None:
            raise RowError("experiment: none given and none registered by this client")
        if not 1 <= batch_rows <= MAX_BATCH_ROWS:
            raise RowError(f"batch_rows: must lie in [1, {MAX_BATCH_ROWS}], got {batch_rows}")
        spec = self._specs.get(name) or self.experiment(name).spec
        wire = [self._row(spec, row, i) for i, row in enumerate(_records(rows))]
        batches = [wire[start : start + batch_rows] for start in range(0, len(wire), batch_rows)]
        if len(batches) > 1:
            self._dry_run(name, batches)
        inserted = duplicates = 0
        for batch in batches:
            answer = self.http.post_results(name, batch)
            inserted += answer.inserted
            duplicates += answer.duplicates
        return IngestResponse(inserted=inserted, duplicates=duplicates)

    def _dry_run(self, name: str, batches: list[list[ResultRow]]) -> None:
        """The service's own check of every batch (stored rows too), storing nothing."""
        for number, batch in enumerate(batches, start=1):
            payload = '{"rows":[' + ",".join(r.model_dump_json(exclude_none=True) for r in batch)
            self.http.request(
                "POST",
                f"/experiments/{name}/results",
                f"checking batch {number} of {len(batches)} ({len(batch)} rows; nothing was "
                "stored)",
                content=payload + "]}",
                params={"dry_run": "true"},
                headers={"content-type": "application/json"},
            )

    def _row(self, spec: ExperimentSpec, row: Any, index: int) -> ResultRow:
        try:
            if isinstance(row, ResultRow):
                made = row
            elif isinstance(row, Mapping) and isinstance(row.get("unit"), Mapping):
                made = ResultRow.model_validate(row)
            elif isinstance(row, Mapping):
                made = flat_row(spec, row)
            else:
                raise RowError(f"a row must be a mapping, got {type(row).__name__}")
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            raise RowError(f"row {index}: {where}: {first['msg']}") from None
        except RowError as exc:
            raise RowError(f"row {index}: {exc}") from None
        if made.producer is None and self.producer is not None:
            made = made.model_copy(update={"producer": self.producer})
        return made

    def units(self, experiment: str) -> UnitTable:
        """The collapsed unit table the gate evaluates claims on."""
        return UnitTable.model_validate(self.http.units(experiment))

    # claims and verdicts

    def claim(self, spec: ClaimSpec | Mapping[str, Any] | str | Path) -> Verdict | Registration:
        """Register a claim and evaluate it: its `Verdict` (a `Registration` when the spec
        says ``preregister: true``). A changed spec under the same name is a new version."""
        if isinstance(spec, (str, Path)):
            spec = read_spec_file(spec)
        model = spec if not isinstance(spec, Mapping) else _CLAIM.validate_python(spec)
        body = model.model_dump(mode="json", exclude_none=True)
        response = self.http.request("POST", "/claims", f"evaluating claim {model.name}", json=body)
        if response.status_code == 201:
            return Registration.model_validate_json(response.content)
        return Verdict.model_validate_json(response.content)

    def evaluate(self, name: str) -> Verdict:
        """Re-evaluate claim ``name``'s latest version on the current data."""
        response = self.http.request(
            "POST", f"/claims/{name}/evaluate", f"re-evaluating claim {name}"
        )
        return Verdict.model_validate_json(response.content)

    def verdicts(self, experiment: str | None = None) -> Dashboard:
        """The latest verdict of every claim (of one experiment, if named), and a summary."""
        params = {"experiment": experiment} if experiment is not None else None
        response = self.http.request("GET", "/verdicts", "reading verdicts", params=params)
        return Dashboard.model_validate_json(response.content)


def _records(rows: Any) -> list[Any]:
    """The rows of a DataFrame as dicts (one per line), or the given rows as a list."""
    if hasattr(rows, "to_dict") and hasattr(rows, "columns"):
        columns = [str(c) for c in rows.columns]
        if len(set(columns)) != len(columns):
            raise RowError(f"DataFrame: columns repeat: {columns}")
        return [
            {c: _plain(v) for c, v in zip(columns, values, strict=True)}
            for values in rows.itertuples(index=False)
        ]
    if isinstance(rows, Mapping):
        raise RowError("rows: expected a DataFrame or a list of rows, got one mapping")
    return list(rows)


def flat_row(spec: ExperimentSpec, record: Mapping[str, Any]) -> ResultRow:
    """One flat record (column -> value, as a DataFrame line) as the experiment's row.

    Columns are the experiment's unit keys, replicate key, measures and covariates;
    a missing or an unknown column is an error naming it.
    """
    record = {str(k): _plain(v) for k, v in record.items()}
    needed = [*spec.unit_keys, *spec.measures, *spec.covariates]
    if spec.replicate_key is not None:
        needed.append(spec.replicate_key)
    missing = [c for c in needed if c not in record]
    if missing:
        raise RowError(f"missing columns {missing} (experiment {spec.name} needs {needed})")
    unknown = [c for c in record if c not in set(needed)]
    if unknown:
        raise RowError(f"columns {unknown} are not in experiment {spec.name} (it has {needed})")
    return ResultRow.model_validate(
        {
            "unit": {k: _key_text(k, record[k]) for k in spec.unit_keys},
            "replicate": _replicate(spec.replicate_key, record[spec.replicate_key])
            if spec.replicate_key is not None
            else None,
            "measures": {m: _measure(m, s.type, record[m]) for m, s in spec.measures.items()},
            "covariates": {c: _covariate(c, t, record[c]) for c, t in spec.covariates.items()},
        }
    )


def _plain(value: Any) -> Any:
    """A numpy scalar (what a DataFrame holds) as the Python value it stands for."""
    item = getattr(value, "item", None)
    return item() if callable(item) and getattr(value, "shape", None) == () else value


def _is_missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _key_text(column: str, value: Any) -> str:
    if _is_missing(value):
        raise RowError(f"{column}: a unit key cannot be empty")
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return str(int(value))
    return str(value)


def _replicate(column: str, value: Any) -> int | str:
    if _is_missing(value):
        raise RowError(f"{column}: the replicate cannot be empty")
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        if float(value).is_integer():
            return int(float(value))
    return str(value)


def _measure(column: str, kind: str, value: Any) -> int | float:
    if _is_missing(value) or isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise RowError(f"{column}: expected a number ({kind}), got {value!r}")
    if kind == "count":
        if not float(value).is_integer():
            raise RowError(f"{column}: a count must be a whole number, got {value!r}")
        return int(value) if isinstance(value, numbers.Integral) else int(float(value))
    return float(value)


def _covariate(column: str, kind: str, value: Any) -> float | bool | str:
    if _is_missing(value):
        raise RowError(f"{column}: a covariate cannot be empty")
    if kind == "bool":
        if isinstance(value, (bool, numbers.Integral)) and value in (0, 1):
            return bool(value)
        raise RowError(f"{column}: expected true or false, got {value!r}")
    if kind == "real":
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise RowError(f"{column}: expected a number, got {value!r}")
        return float(value)
    if isinstance(value, bool):
        return json.dumps(value)
    return str(value)


__all__ = ["DEFAULT_BATCH_ROWS", "Gate", "RowError", "flat_row", "read_spec_file"]
