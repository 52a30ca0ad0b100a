"""The layering of docs/architecture.md, checked on every import of the package (ast).

Every form an armtrack module can reach another is seen: ``import a.b``, ``from a import
b`` (``from armtrack import cli`` is the subpackage ``cli``, not the base layer),
relative imports, ``importlib.import_module("armtrack.x")`` and ``__import__``, and
attribute reads off a module object (``claims._g``). Two rules, and one document:

- no layer imports a later one;
- no package reads another package's underscore names (the base layer included);
- the measured package-to-package imports are the ``a → b`` list of the document.

The checker itself is tested by planting each kind of violation in a copy of the tree.
"""

from __future__ import annotations

import ast
import functools
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "armtrack"
ARCHITECTURE = ROOT / "docs" / "architecture.md"


# ---------------------------------------------------------------------------
# the document


def read_layers(text: str) -> tuple[list[str], list[str]]:
    """The numbered layer list and the base layer's members (``armtrack.errors`` -> ``errors``)."""
    layers = re.findall(r"^\d+\. (\w+) —", text, flags=re.M)
    base_line = re.search(r"^\d+\. base — (.*)$", text, flags=re.M)
    base = re.findall(r"`armtrack\.(\w+)`", base_line.group(1)) if base_line else []
    return layers, base


def read_edges(text: str) -> set[tuple[str, str]]:
    """The ``- a → b`` lines under the ``<!-- edges -->`` marker."""
    block = text.split("<!-- edges", 1)[1] if "<!-- edges" in text else ""
    edges = set()
    for line in block.splitlines()[1:]:
        m = re.match(r"^- (\w+) → (\w+(?:, \w+)*)$", line.strip())
        if m is None:
            if line.strip():
                break  # the list ends at the first line that is not an edge
            continue
        edges |= {(m.group(1), dst) for dst in m.group(2).split(", ")}
    return edges


# ---------------------------------------------------------------------------
# the checker


@dataclass(frozen=True)
class Use:
    """One reach from ``module`` (a file, ``line``) into ``target``, optionally of ``name``."""

    path: Path
    line: int
    module: str
    target: str
    name: str | None = None


class Tree:
    """The modules of one copy of ``src/armtrack`` (a folder), and the layer each belongs to."""

    def __init__(self, src: Path, layers: list[str]):
        self.src, self.layers = src, layers
        self.modules = {self.module_of(p): p for p in sorted(src.rglob("*.py"))}

    def module_of(self, path: Path) -> str:
        parts = path.relative_to(self.src).with_suffix("").parts
        return ".".join(("armtrack",) + parts).removesuffix(".__init__")

    def package(self, module: str) -> str:
        """``armtrack.sim.result`` -> ``sim``; ``armtrack``, its top-level modules and ``docs`` -> ``base``."""
        parts = module.split(".")
        return parts[1] if len(parts) > 1 and parts[1] in self.layers else "base"

    def top_level(self) -> set[str]:
        """Every top-level module and subpackage of ``armtrack`` (``errors``, ``sim``…)."""
        return {m.split(".")[1] for m in self.modules if m.count(".") >= 1}


def _constant_prefix(node: ast.expr) -> str | None:
    """A module name given as a string, or an f-string's constant dotted head
    (``f"armtrack.control.{m}"`` -> ``armtrack.control``)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr) and node.values and isinstance(node.values[0], ast.Constant):
        return str(node.values[0].value).rsplit(".", 1)[0] if "." in str(node.values[0].value) else None
    return None


def _is_dynamic_import(call: ast.Call) -> str | None:
    """``import_module`` / ``importlib.import_module`` / ``__import__``: which one, else None."""
    f = call.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    return name if name in ("import_module", "__import__") and call.args else None


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def uses(tree: Tree, path: Path):
    """Every :class:`Use` of an armtrack module in ``path``: imports of every form, and
    attribute reads off names bound to armtrack modules (one namespace per file: a name
    once bound to a module is taken as that module everywhere in the file)."""
    module = tree.module_of(path)
    found = _uses(module, path.name == "__init__.py", path.read_text(encoding="utf-8"), frozenset(tree.modules))
    return [Use(path, line, module, target, name) for line, target, name in found]


@functools.lru_cache(maxsize=None)  # each planted copy differs from the tree in one file
def _uses(module: str, is_package: bool, text: str, modules: frozenset) -> tuple:
    """``(line, target, name)`` of every use in the source ``text`` of ``module``."""
    package = module if is_package else module.rpartition(".")[0]
    syntax = ast.parse(text)
    bound: dict[str, str] = {}  # local name -> armtrack module it names
    imported: dict[str, tuple[str, str]] = {}  # local name -> (module, name) of a class or function
    found: list[tuple] = []

    def use(node, target, name=None):
        found.append((node.lineno, target, name))

    def resolve(node: ast.expr) -> str | None:
        """The armtrack module an expression denotes, if any."""
        if isinstance(node, ast.Name):
            return bound.get(node.id)
        if isinstance(node, ast.Attribute):
            owner = resolve(node.value)
            if owner and _is_module(modules, f"{owner}.{node.attr}"):
                return f"{owner}.{node.attr}"
            return None
        if isinstance(node, ast.Call) and _is_dynamic_import(node):
            target = _constant_prefix(node.args[0])
            if target and target.startswith("armtrack"):
                # __import__("a.b") returns a; with a fromlist it returns a.b
                if _is_dynamic_import(node) == "__import__" and not any(
                        k.arg == "fromlist" for k in node.keywords) and len(node.args) < 4:
                    return target.split(".")[0]
                return target
        return None

    # Pass 1: imports, and the names they bind
    for node in ast.walk(syntax):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "armtrack":
                    use(node, a.name)
                    bound[a.asname or "armtrack"] = a.name if a.asname else "armtrack"
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                head = package.split(".")
                head = head[: len(head) - node.level + 1]
                target = ".".join(head + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "armtrack":
                continue
            for a in node.names:
                if _is_module(modules, f"{target}.{a.name}"):  # from armtrack import cli: the subpackage
                    use(node, f"{target}.{a.name}")
                    bound[a.asname or a.name] = f"{target}.{a.name}"
                else:
                    use(node, target, a.name)
                    imported[a.asname or a.name] = (target, a.name)
        elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Call):
            target = resolve(node.value)
            if target:
                for t in node.targets:
                    if isinstance(t, ast.Name):
                        bound[t.id] = target

    # Pass 2: dynamic imports, attribute reads (claims._g), getattr(claims, "_g")
    for node in ast.walk(syntax):
        if isinstance(node, ast.Call) and _is_dynamic_import(node):
            target = _constant_prefix(node.args[0])
            if target and target.split(".")[0] == "armtrack":
                use(node, target)
        elif isinstance(node, ast.Attribute):
            owner = resolve(node.value)
            if owner and not _is_module(modules, f"{owner}.{node.attr}"):
                use(node, owner, node.attr)
            elif isinstance(node.value, ast.Name) and node.value.id in imported and _private(node.attr):
                # SimResult._from_arrays: a class's underscore names are its package's too
                target, name = imported[node.value.id]
                use(node, target, f"{name}.{node.attr}")
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("getattr", "hasattr")
                and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant)):
            owner = resolve(node.args[0])
            if owner:
                use(node, owner, str(node.args[1].value))
    return tuple(found)


def _is_module(modules, name: str) -> bool:
    return name in modules


def check(src: Path, text: str) -> dict[str, list[str]]:
    """The violations of the layering in the tree at ``src`` against the document ``text``.

    Returns
    -------
    dict
        ``"order"`` (a layer importing a later one), ``"private"`` (another package's
        underscore name), ``"unlisted"`` (a top-level module in no layer), ``"edges"``
        (the measured package imports against the document's edge list), each a list
        of lines ``path:line: what``.
    """
    layers, base = read_layers(text)
    tree = Tree(src, layers)
    out: dict[str, list[str]] = {"order": [], "private": [], "unlisted": [], "edges": []}
    measured: dict[tuple[str, str], str] = {}
    for path in tree.modules.values():
        for u in uses(tree, path):
            where = f"{path.relative_to(src.parent)}:{u.line}"
            a, b = tree.package(u.module), tree.package(u.target)
            if layers.index(b) > layers.index(a):
                out["order"].append(f"{where}: {a} imports {b} ({u.target})")
            if a != b and u.name is not None and _private(u.name.rpartition(".")[2]):
                out["private"].append(f"{where}: {u.module} reads {u.target}.{u.name}")
            if a != b and b != "base":
                measured.setdefault((a, b), where)
    for name in sorted(tree.top_level() - set(layers) - set(base)):
        out["unlisted"].append(f"armtrack.{name}: in no layer (the base list or a numbered layer)")
    documented = read_edges(text)
    for a, b in sorted(set(measured) - documented):
        out["edges"].append(f"{measured[a, b]}: {a} → {b} is not in the document's edge list")
    for a, b in sorted(documented - set(measured)):
        out["edges"].append(f"{a} → {b} is in the document's edge list but nothing imports it")
    return out


# ---------------------------------------------------------------------------
# the tree as it is


TEXT = ARCHITECTURE.read_text(encoding="utf-8")
RESULT = check(SRC, TEXT)


def test_the_layer_list_is_read():
    layers, base = read_layers(TEXT)
    assert layers == ["base", "robots", "planning", "control", "sim", "scenario", "studies", "experiments", "report", "cli"]
    assert {"errors", "_validate", "_files", "_jit", "_lazy", "_schema", "docs"} <= set(base)
    assert read_edges(TEXT), "docs/architecture.md has no edge list"


@pytest.mark.parametrize("kind", ["order", "private", "unlisted", "edges"])
def test_the_tree_keeps_the_layering(kind):
    assert RESULT[kind] == []


def test_the_package_docstring_names_the_layers_in_order():
    import armtrack

    layers, _ = read_layers(TEXT)
    at = [armtrack.__doc__.find(f"``{name}``") for name in layers[1:]]
    assert -1 not in at and at == sorted(at), dict(zip(layers[1:], at))


def test_the_readme_layout_names_every_subpackage_and_base_module():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = readme.split("## Layout", 1)[1].split("\n## ", 1)[0]
    tree = Tree(SRC, read_layers(TEXT)[0])
    missing = [name for name in sorted(tree.top_level())
               if f"`{name}/`" not in layout and f"`{name}.py`" not in layout]
    assert missing == [], f"README's Layout does not name {missing}"


def test_where_to_add_names_files_that_exist():
    section = TEXT.split("## Where to add X", 1)[1]
    named = set(re.findall(r"`((?:[\w.]+/)+[\w.]+\.(?:py|toml|md))`", section))
    assert len(named) > 20
    gone = [p for p in sorted(named) if not any((base / p).exists() for base in (ROOT, SRC, ROOT / "src"))]
    assert gone == [], f"docs/architecture.md's Where to add X names files that do not exist: {gone}"


# ---------------------------------------------------------------------------
# the checker, tested: each violation planted in a copy of the tree is reported, alone


PLANTED = {
    # (file, line appended, kind, what the report names)
    "from-package": ("robots/model.py", "from armtrack import cli, report", "order", "robots imports cli"),
    "import_module": ("robots/model.py", 'import importlib\n_m = importlib.import_module("armtrack.cli")',
                      "order", "robots imports cli"),
    "__import__": ("planning/trajectory.py", '_m = __import__("armtrack.studies", fromlist=["x"])',
                   "order", "planning imports studies"),
    "relative": ("robots/model.py", "from ..sim import result as _r", "order", "robots imports sim"),
    "base-underscore": ("sim/result.py", "from armtrack._validate import _fail", "private", "armtrack._validate._fail"),
    "attribute": ("report/html.py", "from armtrack.experiments import claims\n_x = claims._g",
                  "private", "armtrack.experiments.claims._g"),
    "attribute-of-dynamic": ("report/html.py", '_x = __import__("armtrack.sim.result", fromlist=["x"])._secret',
                             "private", "armtrack.sim.result._secret"),
    "getattr": ("cli/plan.py", 'from armtrack.planning import trajectory as _t\n_x = getattr(_t, "_hidden")',
                "private", "armtrack.planning.trajectory._hidden"),
}


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    base = tmp_path_factory.mktemp("tree") / "armtrack"
    shutil.copytree(SRC, base, ignore=shutil.ignore_patterns("__pycache__", "data", "*.toml", "*.md"))
    return base


def test_the_unplanted_copy_is_clean(copy):
    assert {k: v for k, v in check(copy, TEXT).items() if v} == {}


@pytest.mark.parametrize("case", sorted(PLANTED))
def test_a_planted_violation_is_reported_alone(copy, case):
    rel, line, kind, what = PLANTED[case]
    path = copy / rel
    original = path.read_text(encoding="utf-8")
    try:
        path.write_text(original + "\n" + line + "\n", encoding="utf-8")
        found = {k: v for k, v in check(copy, TEXT).items() if v and k != "edges"}
    finally:
        path.write_text(original, encoding="utf-8")
    assert list(found) == [kind], found
    assert len(found[kind]) == (2 if case == "from-package" else 1), found[kind]
    assert what in found[kind][0]
    assert found[kind][0].startswith(f"armtrack/{rel}:")


def test_a_new_edge_and_a_stale_one_are_reported(copy):
    path = copy / "control" / "base.py"
    original = path.read_text(encoding="utf-8")
    try:
        path.write_text(original + "\nfrom armtrack.planning import trajectory as _t\n", encoding="utf-8")
        found = check(copy, TEXT)
    finally:
        path.write_text(original, encoding="utf-8")
    assert [k for k, v in found.items() if v] == ["edges"]  # control after planning: not an order violation
    assert found["edges"] == ["armtrack/control/base.py:%d: control → planning is not in the document's edge list"
                              % (original.count("\n") + 2)]
    marker = next(line for line in TEXT.splitlines() if line.startswith("<!-- edges"))
    stale = TEXT.replace(marker, marker + "\n- robots → cli", 1)
    assert check(copy, stale)["edges"] == ["robots → cli is in the document's edge list but nothing imports it"]


def test_a_top_level_module_in_no_layer_is_reported(copy):
    path = copy / "_stray.py"
    try:
        path.write_text('"""Stray."""\n', encoding="utf-8")
        found = check(copy, TEXT)
    finally:
        path.unlink()
    assert found["unlisted"] == ["armtrack._stray: in no layer (the base list or a numbered layer)"]
