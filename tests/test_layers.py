"""The layering of docs/architecture.md, checked on every import of the package (ast):
no layer imports a later one, and no package imports another package's underscore names."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "armtrack"


def _layers() -> list[str]:
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    return re.findall(r"^\d+\. (\w+) —", text, flags=re.M)


LAYERS = _layers()


def _package(module: str) -> str:
    """``armtrack.sim.result`` -> ``sim``; top-level modules (errors, _validate, docs…) -> ``base``."""
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in LAYERS:
        return parts[1]
    return "base"


def _imports(path: Path):
    """(line, imported module, imported names) of every armtrack import in ``path``."""
    module = "armtrack." + ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("armtrack"):
                    yield module, node.lineno, a.name, []
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = module.split(".")[: -node.level if not path.name == "__init__.py" else len(module.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("armtrack"):
                yield module, node.lineno, target, [a.name for a in node.names]
        elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "__import__" and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and str(arg.value).startswith("armtrack"):
                yield module, node.lineno, arg.value, []


def _all_imports():
    for path in sorted(SRC.rglob("*.py")):
        yield from ((path, *imp) for imp in _imports(path))


def test_the_layer_list_is_read():
    assert LAYERS == ["base", "robots", "planning", "control", "sim", "scenario", "studies", "experiments", "report", "cli"]


def test_no_layer_imports_a_later_one():
    bad = []
    for path, module, line, target, _ in _all_imports():
        src, dst = _package(module), _package(target)
        if LAYERS.index(dst) > LAYERS.index(src):
            bad.append(f"{path.relative_to(ROOT)}:{line}: {src} imports {dst} ({target})")
    assert bad == []


def test_no_package_imports_another_packages_underscore_names():
    bad = []
    for path, module, line, target, names in _all_imports():
        src, dst = _package(module), _package(target)
        if src == dst or dst == "base":
            continue
        # a private module may offer its neighbours public names; its underscore names are its own
        private = [n for n in names if n.startswith("_")]
        if private:
            bad.append(f"{path.relative_to(ROOT)}:{line}: {module} imports {target} {names}")
    assert bad == []
