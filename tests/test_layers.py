"""The import rules of ``cosim``, read from the source (ast; nothing is imported): the
layers point down only, nothing imports the CLI, the core imports only ``errors``,
analysis and interop never import each other, no private name crosses a module, there
are no import cycles, and the master never imports ``components``."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.support import REPO

# layer -> the layers it may import (besides itself and third-party libraries)
ALLOWED = {
    "__init__": set(),
    "errors": set(),
    "core": {"errors"},
    "analysis": {"core", "errors"},
    "interop": {"core", "errors"},
    "study": {"core", "analysis", "errors"},
    "sweep": {"core", "analysis", "errors"},
    "live": {"core", "analysis", "errors"},
    "cli": {"core", "analysis", "interop", "study", "sweep", "live", "errors"},
}


def module_name(path: Path, root: Path) -> str:
    """cosim/interop/osp.py -> cosim.interop.osp; cosim/sweep/__init__.py -> cosim.sweep."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> str:
    """cosim.interop.osp -> interop; cosim -> __init__."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _is_module(root: Path, dotted: str) -> bool:
    path = root.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports(path: Path, root: Path) -> list[tuple[str, list[str], int]]:
    """(absolute module, names taken from it, line) of every import at any depth; relative
    imports resolved, and ``from cosim.core import scenario`` counted as the module."""
    here = module_name(path, root)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, [], node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            names = [alias.name for alias in node.names]
            submodules = [n for n in names if _is_module(root, f"{module}.{n}")]
            found.append((module, [n for n in names if n not in submodules], node.lineno))
            found += [(f"{module}.{n}", [], node.lineno) for n in submodules]
    return found


def violations(root: Path) -> dict[str, list[str]]:
    """Every broken rule in the ``cosim`` package under root, by rule."""
    found = {rule: [] for rule in ("layers", "cli", "core", "analysis-interop", "private", "components", "cycles")}
    edges: dict[str, set[str]] = {}
    for path in sorted((root / "cosim").rglob("*.py")):
        here = module_name(path, root)
        mine = layer(here)
        where = str(path.relative_to(root))
        if mine not in ALLOWED:
            found["layers"].append(f"{where}: layer {mine!r} is not in ALLOWED")
            continue
        tree = ast.parse(path.read_text())
        edges[here] = set()
        for module, names, line in imports(path, root):
            at = f"{where}:{line}: {module}"
            if module.split(".")[0] == "components":
                found["components"].append(at)
            if module.split(".")[0] != "cosim":
                continue
            edges[here].add(module)
            there = layer(module)
            if there != mine and there not in ALLOWED[mine] and not (there == "__init__" and module == "cosim"):
                found["layers"].append(f"{at} ({mine} -> {there})")
            if there == "cli" and mine != "cli":
                found["cli"].append(at)
            if mine == "core" and there not in ("core", "errors", "__init__"):
                found["core"].append(at)
            if {mine, there} == {"analysis", "interop"}:
                found["analysis-interop"].append(at)
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private:
                found["private"].append(f"{at} imports {private}")
            if module.rpartition(".")[2].startswith("_") and not module.endswith("__init__") \
                    and not here.startswith(module.rpartition(".")[0] + "."):
                found["private"].append(f"{at} is private to {module.rpartition('.')[0]}")
        aliases = {alias.asname or alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                   and (node.level or (node.module or "").startswith("cosim")) for alias in node.names}
        for node in ast.walk(tree):  # module_alias._private
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")):
                found["private"].append(f"{where}:{node.lineno}: {node.value.id}.{node.attr}")
    done: set[str] = set()

    def visit(node, stack):
        for nxt in sorted(edges.get(node, ())):
            if node.startswith(nxt + "."):  # a module's own parent package: imported anyway
                continue
            if nxt in stack:
                found["cycles"].append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in done:
                visit(nxt, stack + [nxt])
        done.add(node)
    for start in sorted(edges):
        if start not in done:
            visit(start, [start])
    return found


@pytest.fixture(scope="module")
def found():
    return violations(REPO)


@pytest.mark.parametrize("rule, meaning", [
    ("layers", "every module is in a layer of ALLOWED and imports only the layers below it"),
    ("cli", "nothing outside cosim.cli imports cosim.cli"),
    ("core", "cosim.core imports only cosim.errors (and third-party libraries)"),
    ("analysis-interop", "cosim.analysis and cosim.interop never import each other"),
    ("private", "no _private name (or _private module) is imported from another module"),
    ("components", "the master never imports components (our FMUs are strangers to it)"),
    ("cycles", "no import cycles in cosim"),
])
def test_the_import_rule_holds(found, rule, meaning):
    assert not found[rule], f"{meaning}:\n" + "\n".join(found[rule])


def test_a_tree_that_breaks_every_rule_is_caught(tmp_path):
    files = {
        "cosim/__init__.py": "",
        "cosim/errors.py": "",
        "cosim/core/__init__.py": "",
        "cosim/core/scenario.py": "from ..interop import ssp\n_hidden = 1\n",
        "cosim/core/system.py": "from . import scenario\nx = scenario._hidden\nimport components.models\n",
        "cosim/interop/__init__.py": "",
        "cosim/interop/ssp.py": "from ..analysis import metrics\nfrom ..core.scenario import _hidden\n",
        "cosim/analysis/__init__.py": "",
        "cosim/analysis/metrics.py": "from ..cli import main\nfrom ..interop import ssp\n",
        "cosim/cli/__init__.py": "def main(): pass\n",
        "cosim/plots.py": "",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    found = violations(tmp_path)
    assert all(found[rule] for rule in found), {rule: v for rule, v in found.items() if not v}
    assert any("layer 'plots' is not in ALLOWED" in v for v in found["layers"])
    assert any({"cosim.core.scenario", "cosim.interop.ssp"} <= set(v.split(" -> ")) for v in found["cycles"])
    assert any("scenario._hidden" in v for v in found["private"])


def test_no_test_module_imports_another_test_module():
    """Shared helpers live in tests/support (plain modules) and tests/conftest.py (fixtures)."""
    wrong = []
    for path in sorted((REPO / "tests").rglob("test_*.py")):
        for module, _, line in imports(path, REPO):
            if module.rpartition(".")[2].startswith("test_") or ".conftest" in module or module == "conftest":
                wrong.append(f"{path.relative_to(REPO)}:{line}: {module}")
    assert not wrong, "\n".join(wrong)
