"""Layering (design.md, "Architecture"): dependencies point inward, heavy imports stay lazy."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import wingfield

PACKAGE_ROOT = Path(wingfield.__file__).resolve().parent

#: Rank of each top-level component of the package: a module may import its own rank or lower.
#: fields -> guidance -> models -> sim -> metrics -> campaign -> io/viz -> cli, inner never
#: imports outer.
RANKS = {
    "angles": 0,
    "_validation": 0,
    "_atomic": 0,  # atomic file writes, for every layer that writes results
    "fields": 0,
    "guidance": 1,
    "models": 2,
    "kernels": 3,  # compiled versions of fields, guidance and the model step
    "sim": 3,
    "metrics": 4,
    "campaign": 5,
    "analysis": 5,  # the measurements behind the reproduction report
    "io": 6,
    "viz": 6,
    "scenarios": 6,  # data: the built-in scenario files that io reads
    "bench": 7,
    "commands": 7,  # the subcommands that cli.py registers
    "reproduce": 7,  # wingfield reproduce: figures and the reproduction report
    "cli": 7,
}
HEAVY = ("matplotlib", "scipy", "tqdm", "numba", "pyarrow", "dask", "distributed")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def component(module: str) -> str | None:
    """``wingfield.sim.scenario`` -> ``sim``; the package itself -> ``None``."""
    parts = module.split(".")
    assert parts[0] == "wingfield", module
    return parts[1] if len(parts) > 1 else None


def _type_checking_blocks(tree: ast.AST) -> set[int]:
    """Ids of nodes inside ``if TYPE_CHECKING:`` bodies."""
    inside: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
            if name == "TYPE_CHECKING":
                for statement in node.body:
                    inside.update(id(child) for child in ast.walk(statement))
    return inside


def imports_in(source: str, module: str, *, package: bool = False) -> list[tuple[int, str]]:
    """``(line, module)`` for every ``wingfield`` import in ``source`` that runs, at any depth.

    ``module`` is the dotted name of the module the source belongs to (``package``: it is
    an ``__init__``), used to resolve relative imports. ``from wingfield import name``
    counts as importing ``wingfield.name`` when that is a module, else the package
    ``__init__``. ``if TYPE_CHECKING:`` imports are skipped: they never run.
    """
    tree = ast.parse(source)
    skipped = _type_checking_blocks(tree)
    here = module.split(".")
    parent = here if package else here[:-1]
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found.extend(
                (node.lineno, alias.name)
                for alias in node.names
                if alias.name.split(".")[0] == "wingfield"
            )
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = parent[: len(parent) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "wingfield":
                continue
            for alias in node.names:
                candidate = f"{target}.{alias.name}"
                relative = Path(*candidate.split(".")[1:])
                is_module = (PACKAGE_ROOT / relative).with_suffix(".py").exists() or (
                    PACKAGE_ROOT / relative / "__init__.py"
                ).exists()
                found.append((node.lineno, candidate if is_module else target))
    found.sort()
    return found


def runtime_imports(path: Path) -> list[tuple[int, str]]:
    """The runtime ``wingfield`` imports of one source file."""
    text = path.read_text(encoding="utf-8")
    return imports_in(text, module_name(path), package=is_package(path))


SOURCES = sorted(PACKAGE_ROOT.rglob("*.py"))


def test_every_module_is_found_and_belongs_to_a_ranked_component() -> None:
    names = {module_name(path) for path in SOURCES}
    # a few modules that must be there, so that a wrong root cannot make the test vacuous
    assert {"wingfield.cli", "wingfield.metrics", "wingfield.sim.simulate"} <= names
    unranked = sorted(
        name for name in names if component(name) is not None and component(name) not in RANKS
    )
    assert not unranked, f"add these components to RANKS (design.md, Architecture): {unranked}"


def test_import_scanner_sees_imports_inside_functions() -> None:
    imports = {module for _, module in runtime_imports(PACKAGE_ROOT / "cli.py")}
    # cli imports the other layers inside its handlers only
    assert {component(module) for module in imports} >= {"io", "sim", "viz", "metrics"}
    assert {"wingfield.io.results", "wingfield.io.atomic"} <= imports
    # ``from wingfield import __version__`` is the package itself, exempt
    assert "wingfield" in imports


def test_import_scanner_resolves_relative_and_skips_type_checking_imports() -> None:
    source = (
        "from typing import TYPE_CHECKING\n"
        "import numpy\n"
        "from . import scenario\n"
        "from ..metrics import scenario_metrics\n"
        "if TYPE_CHECKING:\n"
        "    from wingfield.viz import plot_roll\n"
        "def f():\n"
        "    import wingfield.cli\n"
        "    from wingfield import __version__\n"
    )
    found = [module for _, module in imports_in(source, "wingfield.sim.simulate")]
    assert found == ["wingfield.sim.scenario", "wingfield.metrics", "wingfield.cli", "wingfield"]
    from_package = imports_in(
        "from .trajectory import Trajectory\n", "wingfield.sim", package=True
    )
    assert [module for _, module in from_package] == ["wingfield.sim.trajectory"]


def outward_imports(module: str, imports: list[tuple[int, str]]) -> list[str]:
    """The imports of ``module`` that reach a layer of higher rank than its own."""
    own = component(module)
    assert own is not None
    rank = RANKS[own]
    outward = []
    for line, imported in imports:
        target = component(imported)
        if target is None:
            continue  # the package itself (``from wingfield import __version__``)
        assert target in RANKS, f"{module}:{line} imports unranked {imported}"
        if RANKS[target] > rank:
            outward.append(f"line {line}: {imported} ({target}={RANKS[target]} > {own}={rank})")
    return outward


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: module_name(p))
def test_module_imports_only_its_own_layer_or_inner_ones(path: Path) -> None:
    name = module_name(path)
    if component(name) is None:
        pytest.skip("the package __init__ re-exports every layer lazily: exempt")
    outward = outward_imports(name, runtime_imports(path))
    assert not outward, f"{name} imports outer layers: {outward}"


@pytest.mark.parametrize(
    ("module", "source", "expected"),
    [
        ("wingfield.fields.cauchy", "def f():\n    from wingfield.guidance import X\n", 1),
        ("wingfield.guidance", "from wingfield.models import FixedWingParams\n", 1),
        ("wingfield.sim.scenario", "import wingfield.metrics\n", 1),
        ("wingfield.metrics", "from wingfield.io.results import metrics_to_dict\n", 1),
        ("wingfield.viz.plots", "from wingfield import cli\n", 1),
        ("wingfield.models.fixed_wing", "from wingfield.guidance import GuidanceParams\n", 0),
        ("wingfield.io.results", "from wingfield.viz import save_figure\n", 0),
        ("wingfield.metrics", "from wingfield import __version__\n", 0),
    ],
)
def test_layer_check_flags_outward_imports_only(module: str, source: str, expected: int) -> None:
    assert len(outward_imports(module, imports_in(source, module))) == expected


def _loaded_after(statement: str) -> list[str]:
    code = (
        "import json, sys\n"
        f"{statement}\n"
        f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    loaded: list[str] = json.loads(result.stdout)
    return loaded


@pytest.mark.parametrize(
    "statement",
    [
        "import wingfield",
        "import wingfield.cli",
        "import wingfield.cli; wingfield.cli.build_parser()",
    ],
)
def test_importing_the_package_and_cli_stays_light(statement: str) -> None:
    assert _loaded_after(statement) == []


def test_light_import_check_can_see_heavy_modules() -> None:
    # the probe itself must be able to fail: plotting does load matplotlib
    loaded = _loaded_after("import wingfield.viz, wingfield.viz._mpl as m; m.require_matplotlib()")
    assert "matplotlib" in loaded
