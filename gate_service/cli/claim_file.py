"""Reading a claim file (YAML or JSON) without trusting it: bounded text, bounded YAML.

A claim file comes from a repository a CI job checks out, so ``gate check`` treats it
as untrusted input and refuses, with one line and exit 2, before anything is posted:

- bytes that are not UTF-8 text (a UTF-8 byte-order mark is accepted), or a file over
  `MAX_FILE_BYTES`;
- YAML that, with its aliases (``*name``) expanded, is nested deeper than `MAX_DEPTH`
  mappings and sequences or holds over `MAX_NODES` nodes: aliases are how a few hundred
  bytes expand into gigabytes ("billion laughs"), since every alias is one more copy
  once the claim is serialised for posting; an alias to a node containing it (a cycle)
  is refused too. Aliases within the bounds are fine (``yaml.safe_dump`` writes them
  for a list two claims share);
- a ``where`` value that is not a scalar or a flat list of at most `MAX_WHERE_VALUES`
  scalars, a string in it over `MAX_WHERE_STRING` characters, or more than
  `MAX_WHERE_KEYS` keys (the wire model's bounds, `schemas.claims`, which the service
  enforces as well; checked here first for a message that names the key).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, NoReturn

import yaml
from yaml.composer import ComposerError
from yaml.events import AliasEvent
from yaml.nodes import Node

from schemas.claims import MAX_WHERE_KEYS, MAX_WHERE_STRING, MAX_WHERE_VALUES

from .errors import CommandError, utf8_text

__all__ = ["MAX_DEPTH", "MAX_FILE_BYTES", "MAX_NODES", "read_claim_file", "where_problem"]

#: Largest claim file read (the paper's file is under 10 kB).
MAX_FILE_BYTES = 8 * 1024 * 1024
#: Deepest nesting of mappings and sequences (a claim needs five or six).
MAX_DEPTH = 32
#: Most nodes (keys, values, collections) of the file with its aliases expanded.
MAX_NODES = 100_000


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, bounding the document as it will be used: aliases expanded.

    Every node counts once per place it appears, so an alias counts the whole subtree it
    names (its expanded size), and an alias deep in the file reaches as deep as its
    subtree goes. The composer builds the tree recursively, one Python frame per level,
    so both are counted there, before Python's own recursion limit is reached.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0  # nodes composed so far, aliases expanded
        self._size: dict[int, int] = {}  # finished node -> expanded size
        self._height: dict[int, int] = {}  # finished node -> expanded height
        self._child_height = [0]  # per open collection: its tallest child so far

    def _refuse(self, problem: str) -> NoReturn:
        raise ComposerError(None, None, problem, self.peek_event().start_mark)

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        if self.check_event(AliasEvent):
            anchor = self.peek_event().anchor
            target = self.anchors.get(anchor) if anchor is not None else None
            if target is not None and id(target) not in self._size:
                self._refuse(f"the alias *{anchor} refers to a node that contains it")
            if target is not None:
                self._nodes += self._size[id(target)]
                self._check(self._depth + self._height[id(target)], alias=True)
                self._child_height[-1] = max(self._child_height[-1], self._height[id(target)])
            return super().compose_node(parent, index)  # an undefined alias: its own error
        self._depth += 1
        self._check(self._depth)
        before = self._nodes
        self._child_height.append(0)
        try:
            node = super().compose_node(parent, index)
        finally:
            tallest = self._child_height.pop()
            self._depth -= 1
        self._nodes += 1
        self._size[id(node)] = self._nodes - before
        self._height[id(node)] = tallest + 1
        self._child_height[-1] = max(self._child_height[-1], tallest + 1)
        self._check(self._depth)
        return node

    def _check(self, depth: int, *, alias: bool = False) -> None:
        if depth > MAX_DEPTH:
            how = " (YAML aliases expanded)" if alias else ""
            self._refuse(f"nested deeper than {MAX_DEPTH} levels{how}")
        if self._nodes > MAX_NODES:
            self._refuse(
                f"over {MAX_NODES} values once its YAML aliases are expanded (one alias "
                "counts everything it names)"
            )


def _text(path: Path) -> str:
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise CommandError(f"{path}: cannot read the claim file: {exc.strerror or exc}") from exc
    if len(raw) > MAX_FILE_BYTES:
        raise CommandError(f"{path}: the claim file is over {MAX_FILE_BYTES} bytes")
    return utf8_text(raw, path, "the claim file is")


def _mark(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}{' '.join(str(problem).split())}"


def read_claim_file(path: Path) -> Any:
    """The parsed content of a YAML or JSON claim file, or a one-line `CommandError`."""
    text = _text(path)
    try:
        loader = _BoundedLoader(text)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        raise CommandError(f"{path}: cannot read the claim file: {_mark(exc)}") from None
    except RecursionError:  # a deep flow collection in the parser itself; never seen
        raise CommandError(
            f"{path}: cannot read the claim file: nested deeper than {MAX_DEPTH} levels"
        ) from None


def _scalar_problem(value: Any) -> str | None:
    if value is None or isinstance(value, bool | int):
        return None
    if isinstance(value, float):
        return None if math.isfinite(value) else f"{value!r} is not a finite number"
    if isinstance(value, str):
        if len(value) > MAX_WHERE_STRING:
            return f"a string of {len(value)} characters (at most {MAX_WHERE_STRING})"
        return None
    return f"a {type(value).__name__} is not a scalar (a string, number, bool or null)"


def where_problem(where: Any) -> str | None:
    """Why a claim's ``where`` is out of bounds (naming the key), or None."""
    if not isinstance(where, dict):
        return None  # the claim's own validation names the type
    if len(where) > MAX_WHERE_KEYS:
        return f"{len(where)} keys (at most {MAX_WHERE_KEYS})"
    for key, value in where.items():
        values = value if isinstance(value, list) else [value]
        if len(values) > MAX_WHERE_VALUES:
            return f"{key}: {len(values)} values (at most {MAX_WHERE_VALUES})"
        for item in values:
            problem = _scalar_problem(item)
            if problem is not None:
                return f"{key}: {problem}"
    return None
