"""DESIGN §3 checked: every module imports, the import graph has no cycle, and the
arrows between the packages point only the way the design draws them
(docs/architecture.md): every package has an allow-list (`RULES`) of what it may reach,
so an arrow the design does not draw fails whatever its direction.

The graph is built statically with ``ast`` from every ``.py`` file of the packages, so
an import inside a function counts as much as one at the top of a module; only imports
under ``if TYPE_CHECKING:`` are left out of the cycle check (they never run). An edge
goes to the module an import names (``from pkg import name`` is ``pkg.name`` when that
is a module, else ``pkg``), never to the parents that Python initialises on the way.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("schemas", "gate_client", "gate_service", "producers", "calibration")


@dataclass(frozen=True)
class Import:
    """One import statement's effect: ``source`` imports ``target`` (resolved, absolute)."""

    source: str
    target: str
    path: str
    line: int
    text: str
    type_only: bool

    def describe(self) -> str:
        return f"{self.source} imports {self.target} ({self.path}:{self.line}: `{self.text}`)"


def in_package(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def module_files(root: Path, packages: Iterable[str]) -> dict[str, Path]:
    """Dotted module name → its file, for every ``.py`` file under each package folder."""
    modules: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    if isinstance(test, ast.Name):
        return test.id == "TYPE_CHECKING"
    return isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"


def _base_of(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The absolute module a ``from ... import`` reads from, relative levels resolved."""
    if node.level == 0:
        return node.module or ""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    if node.level > 1:
        parts = parts[: len(parts) - (node.level - 1)]
    if node.module:
        parts += node.module.split(".")
    return ".".join(parts)


class _ImportCollector(ast.NodeVisitor):
    def __init__(self, module: str, path: str, is_package: bool, known: set[str]) -> None:
        self.module, self.path, self.is_package, self.known = module, path, is_package, known
        self.type_only = 0
        self.found: list[Import] = []

    def _add(self, node: ast.stmt, target: str) -> None:
        text = ast.unparse(node)
        self.found.append(
            Import(self.module, target, self.path, node.lineno, text, self.type_only > 0)
        )

    def visit_If(self, node: ast.If) -> None:
        if not _is_type_checking(node.test):
            self.generic_visit(node)
            return
        self.type_only += 1
        for statement in node.body:
            self.visit(statement)
        self.type_only -= 1
        for statement in node.orelse:
            self.visit(statement)

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(node, alias.name)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = _base_of(node, self.module, self.is_package)
        for alias in node.names:
            candidate = f"{base}.{alias.name}"
            self._add(node, candidate if candidate in self.known else base)


def collect_imports(root: Path, packages: Iterable[str]) -> list[Import]:
    """Every import in every module of the packages, at any depth of the code."""
    files = module_files(root, packages)
    known = set(files)
    found: list[Import] = []
    for module, path in files.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        relative = str(path.relative_to(root))
        collector = _ImportCollector(module, relative, path.name == "__init__.py", known)
        collector.visit(tree)
        found += collector.found
    return found


def _project_module(target: str, known: set[str]) -> str | None:
    """The longest known module that ``target`` names or lies in (``import a.b.C`` → a.b)."""
    parts = target.split(".")
    for end in range(len(parts), 0, -1):
        name = ".".join(parts[:end])
        if name in known:
            return name
    return None


def import_graph(root: Path, packages: Iterable[str]) -> dict[str, dict[str, list[Import]]]:
    """module → {imported project module → the imports that make the edge}; no self-edges."""
    packages = tuple(packages)
    known = set(module_files(root, packages))
    graph: dict[str, dict[str, list[Import]]] = {module: {} for module in known}
    for found in collect_imports(root, packages):
        target = _project_module(found.target, known)
        if found.type_only or target is None or target == found.source:
            continue
        edge = graph[found.source].setdefault(target, [])
        if found not in edge:  # one entry per statement, not per imported name
            edge.append(found)
    return graph


def find_cycles(graph: dict[str, dict[str, list[Import]]] | dict[str, set[str]]) -> list[list[str]]:
    """One concrete cycle ``[a, b, ..., a]`` per strongly connected component of size > 1.

    Tarjan's algorithm finds the components; inside each, a breadth-first search from its
    smallest module finds the shortest way back to it.
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for succ in sorted(graph.get(node, ())):
            if succ not in index:
                connect(succ)
                low[node] = min(low[node], low[succ])
            elif succ in on_stack:
                low[node] = min(low[node], index[succ])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted(graph):
        if node not in index:
            connect(node)

    cycles = []
    for component in components:
        members = set(component)
        start = min(component)
        came_from: dict[str, str] = {}
        frontier = [start]
        while start not in came_from:
            following = []
            for node in frontier:
                for succ in sorted(graph.get(node, ())):
                    if succ in members and succ not in came_from:
                        came_from[succ] = node
                        following.append(succ)
            frontier = following
        path = [start]
        node = came_from[start]
        while node != start:
            path.append(node)
            node = came_from[node]
        path.append(start)
        cycles.append(path[::-1])
    return sorted(cycles)


# --- the project itself -------------------------------------------------------------


def test_every_module_imports() -> None:
    walked: set[str] = set()
    failures: dict[str, str] = {}

    def on_error(name: str) -> None:
        failures[name] = repr(sys.exc_info()[1])

    for package in PACKAGES:
        top = importlib.import_module(package)
        walked.add(package)
        for info in pkgutil.walk_packages(top.__path__, package + ".", onerror=on_error):
            walked.add(info.name)
    for name in sorted(walked):
        if name.rsplit(".", 1)[-1] == "__main__":
            continue  # a __main__ module is the program itself: importing it runs it
        try:
            importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - every failure is reported below
            failures[name] = f"{type(exc).__name__}: {exc}"
    assert not failures, "modules that do not import:\n" + "\n".join(
        f"  {name}: {why}" for name, why in sorted(failures.items())
    )
    # the static graph below sees exactly the modules Python can import
    assert walked == set(module_files(ROOT, PACKAGES))


def test_the_import_graph_has_no_cycle() -> None:
    graph = import_graph(ROOT, PACKAGES)
    cycles = find_cycles(graph)
    lines = []
    for cycle in cycles:
        lines.append("  " + " -> ".join(cycle))
        for source, target in zip(cycle, cycle[1:], strict=False):
            lines += [f"      {found.describe()}" for found in graph[source][target]]
    assert not cycles, "import cycles:\n" + "\n".join(lines)


def _outside_project(target: str) -> bool:
    return not any(in_package(target, package) for package in PACKAGES)


def _numpy_scipy_stdlib(target: str) -> bool:
    top = target.split(".")[0]
    return top in sys.stdlib_module_names or top in {"numpy", "scipy"}


def _no_http_client(target: str) -> bool:
    return target.split(".")[0] not in {"httpx", "requests", "urllib3", "aiohttp"}


def _any_library(target: str) -> bool:
    return True


GS = "gate_service"


@dataclass(frozen=True)
class Rule:
    """What the modules of ``package`` may import: the project packages in ``reaches``
    (and their own package), and the outside libraries ``libraries`` accepts.

    A module follows the rule of the longest ``package`` that contains it, so a
    sub-package's rule replaces its parent's.
    """

    package: str
    reaches: tuple[str, ...]
    words: str
    libraries: Callable[[str], bool] = _any_library

    def allows(self, target: str) -> bool:
        if _outside_project(target):
            return self.libraries(target)
        if in_package(target, self.package):
            return True
        # ``gate_service`` names the package's own module (its version), not all of it
        return any(target == p if p == GS else in_package(target, p) for p in self.reaches)


#: Every package's allow-list (DESIGN §3, docs/architecture.md): what it may reach.
#: ``gate_service`` itself (its ``__version__``) and its small root modules are listed
#: by name; anything not listed is refused.
RULES: tuple[Rule, ...] = (
    Rule("schemas", (), "schemas imports nothing of ours"),
    Rule(f"{GS}.stats", (), "stats imports numpy, scipy and stdlib only", _numpy_scipy_stdlib),
    Rule(
        f"{GS}.claims",
        ("schemas", f"{GS}.stats", f"{GS}.units", f"{GS}.hashing"),
        "claims reach stats and schemas (and the unit collapse), never db, api or web",
    ),
    Rule(f"{GS}.ingest", ("schemas",), "ingest imports only schemas (db calls it)"),
    Rule(
        f"{GS}.db",
        (
            "schemas",
            f"{GS}.ingest",
            f"{GS}.units",
            f"{GS}.hashing",
            f"{GS}.errors",
            f"{GS}.settings",
        ),
        "db reaches schemas and ingest's prepared batches, never claims, verdicts or api",
    ),
    Rule(
        f"{GS}.verdicts",
        ("schemas", f"{GS}.claims", f"{GS}.stats", f"{GS}.db", f"{GS}.errors", f"{GS}.hashing", GS),
        "verdicts run claims on db snapshots; never api, web or cli",
    ),
    Rule(
        f"{GS}.api",
        (
            "schemas",
            f"{GS}.verdicts",
            f"{GS}.db",
            f"{GS}.web",
            f"{GS}.errors",
            f"{GS}.settings",
            f"{GS}.hashing",
            GS,
        ),
        "api reaches verdicts and schemas (and the store), never claims or stats",
    ),
    Rule(
        f"{GS}.web",
        ("schemas", f"{GS}.verdicts", f"{GS}.api", f"{GS}.db", f"{GS}.errors", f"{GS}.hashing", GS),
        "web reaches verdicts and schemas (and the store), never claims or stats",
    ),
    Rule(
        f"{GS}.cli",
        (
            "schemas",
            "gate_client",
            "producers",
            f"{GS}.api",
            f"{GS}.db",
            f"{GS}.server",
            f"{GS}.settings",
            f"{GS}.errors",
            f"{GS}.verdicts.units_needed",
            GS,
        ),
        "cli starts the service and talks to it with the client, never claims or stats "
        "(but the units-needed formulas of `gate plan` and `gate check --markdown`, which "
        "read a verdict's fields or need no data; the claim page shows the same)",
    ),
    Rule(
        f"{GS}.cli.report",
        (
            "schemas",
            "producers",
            f"{GS}.cli",
            f"{GS}.server",
            f"{GS}.settings",
            f"{GS}.errors",
            f"{GS}.claims.predictors",
            GS,
        ),
        "the report talks to the service like the cli; its one descriptive plain-fit row "
        "(Table 2 row 3) refits the gate's own model definitions (claims.predictors)",
    ),
    Rule(
        f"{GS}.server",
        (f"{GS}.api", f"{GS}.db", f"{GS}.settings", f"{GS}.errors"),
        "server runs the app",
    ),
    Rule(f"{GS}.units", ("schemas", f"{GS}.hashing"), "units collapses rows to units"),
    Rule(f"{GS}.hashing", ("schemas",), "hashing hashes canonical JSON"),
    Rule(f"{GS}.errors", (), "errors imports nothing of ours"),
    Rule(f"{GS}.settings", (), "settings imports nothing of ours"),
    Rule(GS, (), "the package itself only names its version"),
    Rule(
        "calibration",
        ("schemas", f"{GS}.claims", f"{GS}.stats", f"{GS}.units", f"{GS}.verdicts"),
        "calibration studies the evaluators, never the service's HTTP, store or CLI",
    ),
    Rule(
        "gate_client",
        ("schemas", "producers.client"),
        "the client imports schemas and its transport (producers.client), never the service",
    ),
    Rule("producers", ("schemas",), "producers talk to the service over HTTP only"),
    Rule(
        "producers.embodiment",
        ("schemas", "producers.base"),
        "simulation code never imports the HTTP client (the runner posts)",
        _no_http_client,
    ),
    Rule(
        "producers.synthetic",
        ("schemas", "producers.base"),
        "simulation code never imports the HTTP client (the runner posts)",
        _no_http_client,
    ),
)


def rule_for(module: str, rules: Iterable[Rule] = RULES) -> Rule | None:
    """The rule of the longest package that contains ``module`` (None: no rule)."""
    found = [r for r in rules if in_package(module, r.package)]
    return max(found, key=lambda r: len(r.package), default=None)


def rule_violations(
    imports: Iterable[Import], rule: Rule, rules: Iterable[Rule] = RULES
) -> list[str]:
    """The imports of the modules that follow ``rule`` that it does not allow, one line per
    statement. Type-only imports count here: they tie the layers together just the same."""
    rules = tuple(rules)
    found = [i for i in imports if rule_for(i.source, rules) == rule and not rule.allows(i.target)]
    return list(dict.fromkeys(i.describe() for i in found))


def boundary_violations(
    imports: Iterable[Import], package: str, allowed: Callable[[str], bool]
) -> list[str]:
    """The imports from inside ``package`` that ``allowed`` refuses, one line per statement."""
    found = [i for i in imports if in_package(i.source, package) and not allowed(i.target)]
    return list(dict.fromkeys(i.describe() for i in found))


def test_every_module_has_a_rule() -> None:
    missing = sorted(m for m in module_files(ROOT, PACKAGES) if rule_for(m) is None)
    assert not missing, "modules no allow-list covers:\n" + "\n".join(f"  {m}" for m in missing)


@pytest.mark.parametrize("rule", RULES, ids=[r.package for r in RULES])
def test_package_boundaries(rule: Rule) -> None:
    violations = rule_violations(collect_imports(ROOT, PACKAGES), rule)
    assert not violations, f"{rule.words}; violated by:\n" + "\n".join(f"  {v}" for v in violations)


EMBODIMENT = "producers.embodiment"
#: The embodiment producer's sub-packages, lowest first; its other modules (``producer``,
#: ``plans``, the package itself) are the top. A module may import its own layer and
#: those below it, never one above (the sub-packages' docstrings say the same).
EMBODIMENT_LAYERS: tuple[str, ...] = ("sim", "tasks", "policies", "experiments")


def embodiment_layer(module: str) -> int | None:
    """The layer index of a module of the embodiment producer (the top is
    ``len(EMBODIMENT_LAYERS)``), or None for a module outside it."""
    if not in_package(module, EMBODIMENT):
        return None
    part = module[len(EMBODIMENT) + 1 :].split(".")[0]
    if part in EMBODIMENT_LAYERS:
        return EMBODIMENT_LAYERS.index(part)
    return len(EMBODIMENT_LAYERS)


def _at_or_below(layer: str) -> Callable[[str], bool]:
    ceiling = EMBODIMENT_LAYERS.index(layer)

    def allowed(target: str) -> bool:
        found = embodiment_layer(target)
        return found is None or found <= ceiling

    return allowed


#: (sub-package, what it may import, the rule in words): sim <- tasks <- policies <-
#: experiments <- producer/plans.
EMBODIMENT_BOUNDARIES: list[tuple[str, Callable[[str], bool], str]] = [
    (
        f"{EMBODIMENT}.{layer}",
        _at_or_below(layer),
        f"embodiment.{layer} imports only "
        + (", ".join(EMBODIMENT_LAYERS[: i + 1]) + " of the embodiment producer"),
    )
    for i, layer in enumerate(EMBODIMENT_LAYERS)
]


@pytest.mark.parametrize(
    ("package", "allowed", "rule"), EMBODIMENT_BOUNDARIES, ids=[b[0] for b in EMBODIMENT_BOUNDARIES]
)
def test_embodiment_layers(package: str, allowed: Callable[[str], bool], rule: str) -> None:
    assert (ROOT / package.replace(".", "/") / "__init__.py").is_file(), f"{package}: missing"
    violations = boundary_violations(collect_imports(ROOT, PACKAGES), package, allowed)
    assert not violations, f"{rule}; violated by:\n" + "\n".join(f"  {v}" for v in violations)


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_uses(root: Path, packages: Iterable[str]) -> list[str]:
    """Where a module reaches into another's private names: ``from m import _name`` and
    ``m._name`` on a name bound to module ``m``, for ``m`` a module of ``packages`` other
    than the one reading it (issue 23: a private name stays in its module)."""
    files = module_files(root, packages)
    known = set(files)
    found = []
    for module, path in files.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        where = str(path.relative_to(root))
        bound: dict[str, str] = {}  # local name -> the project module it is bound to
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _base_of(node, module, path.name == "__init__.py")
                if _project_module(base, known) is None:
                    continue
                for alias in node.names:
                    if _private(alias.name) and base != module:
                        found.append(f"{where}:{node.lineno}: `{ast.unparse(node)}`")
                    if f"{base}.{alias.name}" in known:
                        bound[alias.asname or alias.name] = f"{base}.{alias.name}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in known and alias.asname:
                        bound[alias.asname] = alias.name
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr):
                owner = bound.get(node.value.id) if isinstance(node.value, ast.Name) else None
                if owner is not None and owner != module:
                    found.append(f"{where}:{node.lineno}: `{ast.unparse(node)}`")
    return sorted(found)


def test_no_private_name_is_used_across_modules() -> None:
    uses = private_uses(ROOT, PACKAGES)
    assert not uses, "private names used outside their module:\n" + "\n".join(uses)


def test_private_uses_finds_both_forms(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "def _hidden(): ...\ndef shown(): ...\n_x = _hidden()\n",
            "pkg/b.py": "from pkg.a import _hidden, shown\n",
            "pkg/c.py": "from pkg import a\nimport pkg.a as aa\nx = a._hidden\ny = aa.shown\n",
            "pkg/d.py": "from .a import shown\nfrom os import _exit\nimport pkg.a\n",
        },
    )
    assert private_uses(tmp_path, ["pkg"]) == [
        "pkg/b.py:1: `from pkg.a import _hidden, shown`",
        "pkg/c.py:3: `a._hidden`",
    ]


# --- the graph builder on a tiny tree ------------------------------------------------


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_graph_and_cycle_finder_on_a_synthetic_tree(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "VALUE = 1\n",
            "pkg/a.py": "from . import b\n",
            "pkg/b.py": "def f():\n    from pkg.c import thing\n",
            "pkg/c.py": "from .a import x\nimport os\n",
            "pkg/d.py": (
                "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import a\n"
                "else:\n    from pkg import VALUE\n"
            ),
            "pkg/sub/__init__.py": "",
            "pkg/sub/e.py": "from .. import d\nfrom ..sub import f\nimport pkg.sub.e\n",
            "pkg/sub/f.py": "import pkg.a.thing\n",
            "other/__init__.py": "from pkg.sub import e\n",
        },
    )
    graph = import_graph(tmp_path, ("pkg", "other"))
    edges = {module: set(targets) for module, targets in graph.items()}
    assert edges == {
        "pkg": set(),
        "pkg.a": {"pkg.b"},
        "pkg.b": {"pkg.c"},  # inside a function
        "pkg.c": {"pkg.a"},
        "pkg.d": {"pkg"},  # the TYPE_CHECKING branch is skipped, its else is not
        "pkg.sub": set(),
        "pkg.sub.e": {"pkg.d", "pkg.sub.f"},  # no edge to itself, none to its parents
        "pkg.sub.f": {"pkg.a"},  # a name inside a module resolves to the module
        "other": {"pkg.sub.e"},
    }
    assert find_cycles(graph) == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"]]
    c_imports = [f for f in collect_imports(tmp_path, ("pkg",)) if f.source == "pkg.c"]
    assert [(f.target, f.line, f.text) for f in c_imports] == [
        ("pkg.a", 1, "from .a import x"),
        ("os", 2, "import os"),
    ]
    d_imports = [
        (f.target, f.type_only) for f in collect_imports(tmp_path, ("pkg",)) if f.source == "pkg.d"
    ]
    assert d_imports == [("typing", False), ("pkg.a", True), ("pkg", False)]


def test_cycle_finder_reports_each_component_once() -> None:
    graph = {
        "a": {"b"},
        "b": {"a", "c"},
        "c": {"d"},
        "d": {"e"},
        "e": {"c"},
        "f": {"a"},
    }
    assert find_cycles(graph) == [["a", "b", "a"], ["c", "d", "e", "c"]]
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_each_allow_list_catches_its_violation(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "schemas/__init__.py": (
                "from typing import TYPE_CHECKING\nimport pydantic\n"
                "if TYPE_CHECKING:\n    from gate_service.db import models\n"
            ),
            "gate_service/__init__.py": "",
            "gate_service/stats/__init__.py": "from .a import f\n",
            "gate_service/stats/a.py": (
                "import math\nimport numpy as np\nfrom scipy import stats\n"
                "import pandas\nfrom ..claims import base\n"
            ),
            "gate_service/claims/__init__.py": "",
            "gate_service/claims/base.py": "from ..stats import f\nfrom ..db import models\n",
            "gate_service/db/__init__.py": "",
            "gate_service/db/models.py": "def f():\n    from gate_service.api import app\n",
            "gate_service/api/__init__.py": "",
            "gate_service/api/app.py": "from ..db import models\nfrom ..claims import base\n",
            "gate_service/web/__init__.py": "",
            "gate_service/web/page.py": "from ..verdicts import service\nfrom ..stats import f\n",
            "gate_service/verdicts/__init__.py": "",
            "gate_service/verdicts/service.py": "from ..claims import base\nfrom ..db import models\n",
            "gate_service/ingest/__init__.py": "from ..db import models\n",
            "producers/__init__.py": "import schemas\nimport gate_service.stats.a\n",
            "producers/client.py": "import httpx\nimport schemas\n",
            "producers/embodiment/__init__.py": "import numpy\nfrom producers import client\n",
            "producers/synthetic/__init__.py": "import httpx\n",
            "calibration/__init__.py": "from gate_service.claims import base\nfrom gate_service.api import app\n",
            "gate_client/__init__.py": (
                "import schemas\nfrom producers.client import GateClient\n"
                "from producers import runner\nfrom gate_service.db import models\n"
            ),
        },
    )
    imports = collect_imports(tmp_path, PACKAGES)
    found = {r.package: v for r in RULES if (v := rule_violations(imports, r))}
    # allowed and so not listed: verdicts -> claims and db, web -> verdicts, api -> db,
    # the client's httpx, calibration -> claims, embodiment -> numpy
    assert found == {
        "schemas": [
            "schemas imports gate_service.db.models "
            "(schemas/__init__.py:4: `from gate_service.db import models`)"
        ],
        "gate_client": [
            "gate_client imports producers (gate_client/__init__.py:3: `from producers import runner`)",
            "gate_client imports gate_service.db.models "
            "(gate_client/__init__.py:4: `from gate_service.db import models`)",
        ],
        "gate_service.stats": [
            "gate_service.stats.a imports pandas (gate_service/stats/a.py:4: `import pandas`)",
            "gate_service.stats.a imports gate_service.claims.base "
            "(gate_service/stats/a.py:5: `from ..claims import base`)",
        ],
        "gate_service.claims": [
            "gate_service.claims.base imports gate_service.db.models "
            "(gate_service/claims/base.py:2: `from ..db import models`)"
        ],
        "gate_service.ingest": [
            "gate_service.ingest imports gate_service.db.models "
            "(gate_service/ingest/__init__.py:1: `from ..db import models`)"
        ],
        "gate_service.db": [
            "gate_service.db.models imports gate_service.api.app "
            "(gate_service/db/models.py:2: `from gate_service.api import app`)"
        ],
        "gate_service.api": [
            "gate_service.api.app imports gate_service.claims.base "
            "(gate_service/api/app.py:2: `from ..claims import base`)"
        ],
        "gate_service.web": [
            "gate_service.web.page imports gate_service.stats "
            "(gate_service/web/page.py:2: `from ..stats import f`)"
        ],
        "calibration": [
            "calibration imports gate_service.api.app "
            "(calibration/__init__.py:2: `from gate_service.api import app`)"
        ],
        "producers": [
            "producers imports gate_service.stats.a "
            "(producers/__init__.py:2: `import gate_service.stats.a`)"
        ],
        "producers.embodiment": [
            "producers.embodiment imports producers.client "
            "(producers/embodiment/__init__.py:2: `from producers import client`)"
        ],
        "producers.synthetic": [
            "producers.synthetic imports httpx (producers/synthetic/__init__.py:1: `import httpx`)"
        ],
    }
    # a sub-package's rule replaces its parent's; a module outside every rule has none
    assert (
        getattr(rule_for("producers.embodiment.sim.robots"), "package", None)
        == "producers.embodiment"
    )
    assert getattr(rule_for("producers.client"), "package", None) == "producers"
    assert (
        getattr(rule_for("gate_service.verdicts.pool"), "package", None) == "gate_service.verdicts"
    )
    assert getattr(rule_for("gate_service"), "package", None) == "gate_service"
    assert rule_for("elsewhere.module") is None


def test_each_embodiment_layer_catches_an_upward_import(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "producers/__init__.py": "",
            "producers/base.py": "",
            "producers/embodiment/__init__.py": "from .producer import P\n",
            "producers/embodiment/producer.py": "from .experiments import loo\nfrom .. import base\n",
            "producers/embodiment/plans.py": "from producers.embodiment.sim import robots\n",
            "producers/embodiment/sim/__init__.py": "",
            "producers/embodiment/sim/robots.py": "import numpy\n",
            "producers/embodiment/sim/backend.py": (
                "from typing import TYPE_CHECKING\nfrom . import robots\n"
                "if TYPE_CHECKING:\n    from ..tasks.reach import task\n"
            ),
            "producers/embodiment/tasks/__init__.py": "",
            "producers/embodiment/tasks/reach/__init__.py": "",
            "producers/embodiment/tasks/reach/task.py": (
                "from producers.embodiment.sim import backend\n"
                "def f():\n    from producers.embodiment.policies import bc\n"
            ),
            "producers/embodiment/policies/__init__.py": "",
            "producers/embodiment/policies/bc.py": "from ..tasks.reach import task\n",
            "producers/embodiment/experiments/__init__.py": "",
            "producers/embodiment/experiments/loo.py": (
                "from ..policies import bc\nfrom producers.embodiment import plans\n"
            ),
        },
    )
    imports = collect_imports(tmp_path, ("producers",))
    found = {
        package: boundary_violations(imports, package, allowed)
        for package, allowed, _ in EMBODIMENT_BOUNDARIES
    }
    assert found == {
        "producers.embodiment.sim": [
            "producers.embodiment.sim.backend imports producers.embodiment.tasks.reach.task "
            "(producers/embodiment/sim/backend.py:4: `from ..tasks.reach import task`)"
        ],
        "producers.embodiment.tasks": [
            "producers.embodiment.tasks.reach.task imports producers.embodiment.policies.bc "
            "(producers/embodiment/tasks/reach/task.py:3: "
            "`from producers.embodiment.policies import bc`)"
        ],
        "producers.embodiment.policies": [],
        "producers.embodiment.experiments": [
            "producers.embodiment.experiments.loo imports producers.embodiment.plans "
            "(producers/embodiment/experiments/loo.py:2: `from producers.embodiment import plans`)"
        ],
    }
    assert [embodiment_layer(m) for m in ("producers.embodiment", "producers.base")] == [4, None]
