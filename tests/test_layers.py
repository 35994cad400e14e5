"""Imports point down the layers of the package and never reach another package's private names."""

import ast
from pathlib import Path

import pytest

import rewardlearn

ROOT = Path(rewardlearn.__file__).parent

# lowest first; a module may import from its own layer and those below it
LAYERS = [
    ("_validation", "exceptions"),
    ("envs",),
    ("data",),
    ("planning",),
    ("metrics",),
    ("feedback",),
    ("rewards",),
    ("language",),
    ("inference",),
    ("teachers",),
    ("active",),
    ("algorithms", "teaching"),
    ("plotting",),
    ("sweep",),
    ("humans",),
    ("web",),
    ("cli",),
    ("testing",),
]
LEVEL = {name: level for level, names in enumerate(LAYERS) for name in names}


def imports():
    """``(importing package, imported module, names, where)`` of every rewardlearn import."""
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT).parts
        package = parts[0].removesuffix(".py")
        if package in ("__init__", "__main__"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("rewardlearn."):
                names = [alias.name for alias in node.names]
                yield package, node.module, names, f"{path.relative_to(ROOT)}:{node.lineno}"


def test_every_package_has_a_layer():
    packages = {path.name.removesuffix(".py") for path in ROOT.iterdir()}
    packages -= {"__init__", "__main__", "__pycache__", "py.typed", "static"}
    assert packages <= set(LEVEL), sorted(packages - set(LEVEL))


@pytest.mark.parametrize("rule", ["down", "public"])
def test_imports_point_down_and_stay_public(rule):
    wrong = []
    for package, module, names, where in imports():
        target = module.split(".")[1]
        if target == package:
            continue
        if rule == "down" and LEVEL[target] > LEVEL[package]:
            wrong.append(f"{where}: {package} imports {module}, a higher layer")
        private = [part for part in module.split(".")[1:] if part.startswith("_")]
        private += [name for name in names if name.startswith("_")]
        if rule == "public" and [p for p in private if p != "_validation"]:
            wrong.append(f"{where}: {package} imports the private {private} of {module}")
    assert not wrong, "\n".join(wrong)
