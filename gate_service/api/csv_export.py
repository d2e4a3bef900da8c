"""``GET /experiments/{name}/results?format=csv``: rows as CSV, safe to open in a spreadsheet.

Formula neutralisation (OWASP's CSV-injection rule): a text cell that starts with ``=``,
``+``, ``-``, ``@``, a tab or a carriage return gets a single quote in front, so a
spreadsheet shows it as text instead of running it as a formula. A text cell that
already starts with a quote gets one more, so the rule can be undone exactly: ``gate
import`` drops one leading quote from every text cell (unit keys, category covariates,
text replicates, provenance). Numbers are never quoted: the service writes them itself
(Python's shortest repr: ``-0.5``, ``-1e-05``), and a number is not a formula, so a
spreadsheet still reads negative values as numbers. ``raw=true`` writes every cell
verbatim, for programs (``gate import --raw`` reads such a file).

A stream that fails midway (a stored row that cannot be written as UTF-8 text, a lost
database) is aborted: the connection closes before the chunked body's final chunk, so
the client gets an incomplete-response error, never a clean, truncated 200. A failure
in the first chunk (64 KiB) is found before the response starts and answered as a JSON
error instead.
"""

from __future__ import annotations

import bisect
import csv
import io
from collections.abc import Iterable, Iterator
from typing import Any

from schemas import ExperimentSpec

from ..db.results import StoredRow

#: What OWASP's rule neutralises at the start of a cell, plus the quote itself (so the
#: quote that neutralises can be told from one that was there).
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
QUOTE = "'"
CHUNK_BYTES = 64 * 1024
PROVENANCE = ("producer_name", "producer_version", "run_id")


class ExportFailed(Exception):
    """A row could not be written; the message names it."""


def neutralise(text: str) -> str:
    """``text`` as a cell no spreadsheet evaluates: a quote before a formula start."""
    return QUOTE + text if text.startswith(FORMULA_STARTS) or text.startswith(QUOTE) else text


def header(spec: ExperimentSpec) -> list[str]:
    """The columns: unit keys, the replicate key, measures, covariates, provenance."""
    columns = list(spec.unit_keys)
    if spec.replicate_key:
        columns.append(spec.replicate_key)
    return columns + list(spec.measures) + list(spec.covariates) + list(PROVENANCE)


def _cells(spec: ExperimentSpec, row: StoredRow, raw: bool) -> list[Any]:
    cells: list[Any] = [row.unit[k] for k in spec.unit_keys]
    if spec.replicate_key:
        cells.append(row.replicate)
    cells += [row.measures[m] for m in spec.measures]
    cells += [row.covariates.get(c) for c in spec.covariates]
    cells += [row.producer["name"], row.producer["version"], row.producer["run_id"]]
    if raw:
        return cells
    return [neutralise(c) if isinstance(c, str) else c for c in cells]


def csv_chunks(
    spec: ExperimentSpec, rows: Iterable[StoredRow], *, raw: bool = False
) -> Iterator[bytes]:
    """The CSV as UTF-8 chunks of about `CHUNK_BYTES`; `ExportFailed` names a bad row."""
    buffer = io.StringIO()
    # CRLF, as RFC 4180 has it: the writer quotes a cell holding any character of the line
    # terminator, so with "\n" alone a cell holding a bare "\r" went out unquoted and
    # split its row in two for every reader
    writer = csv.writer(buffer, lineterminator="\r\n")
    writer.writerow(header(spec))
    starts: list[int] = []  # where each row of this chunk starts in the buffer
    ids: list[int] = []
    row_id: int | None = None
    try:
        for row in rows:
            row_id = row.id
            starts.append(buffer.tell())
            ids.append(row.id)
            writer.writerow(_cells(spec, row, raw))
            if buffer.tell() > CHUNK_BYTES:
                yield _encoded(spec, buffer.getvalue(), starts, ids)
                buffer.seek(0)
                buffer.truncate()
                starts, ids = [], []
    except ExportFailed:
        raise
    except Exception as exc:
        after = f"after row id {row_id}" if row_id is not None else "before the first row"
        raise ExportFailed(
            f"reading the rows of {spec.name} failed {after}: {type(exc).__name__}: {exc}"
        ) from exc
    yield _encoded(spec, buffer.getvalue(), starts, ids)


def _encoded(spec: ExperimentSpec, text: str, starts: list[int], ids: list[int]) -> bytes:
    try:
        return text.encode("utf-8")
    except UnicodeEncodeError as exc:
        index = bisect.bisect_right(starts, exc.start) - 1
        which = f"row id {ids[index]}" if index >= 0 else "the header"
        raise ExportFailed(
            f"{which} of {spec.name} cannot be written as UTF-8 text ({exc.reason}: "
            f"{text[exc.start:exc.end]!a}); it was stored before ingestion refused such "
            "strings"
        ) from None
