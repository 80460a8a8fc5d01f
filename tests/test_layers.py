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

#: Rank of each top-level component of the package, every one on its own: a module may
#: import its own component or one of lower rank, never an outer one (design.md,
#: "Architecture"). ``kernels`` lies below ``sim``, and ``io`` below ``viz``.
RANKS = {
    "scenarios": -1,  # data: the built-in scenario files, which io reads as resources
    "validation": 0,  # the declared constraints of every parameter class
    "geometry": 1,  # vectors, angles, the geometry of one step
    "atomic": 2,  # atomic file writes, for every layer that writes results
    "fields": 3,
    "guidance": 4,
    "models": 5,
    "kernels": 6,  # the compiled twins of fields, guidance, models and the step
    "sim": 7,
    "metrics": 8,
    "campaign": 9,
    "io": 10,
    "viz": 11,
    "reports": 12,  # the reproduction and campaign reports: applications on the library
    "bench": 13,
    "commands": 14,  # the subcommands that cli.py registers
    "cli": 15,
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
    assert {"wingfield.cli", "wingfield.metrics.scenario", "wingfield.sim.simulate"} <= names
    unranked = sorted(
        name for name in names if component(name) is not None and component(name) not in RANKS
    )
    assert not unranked, f"add these components to RANKS (design.md, Architecture): {unranked}"


def test_import_scanner_sees_imports_inside_functions() -> None:
    imports = {module for _, module in runtime_imports(PACKAGE_ROOT / "commands" / "common.py")}
    # the commands import the other layers inside their handlers only
    assert {component(module) for module in imports} >= {"io", "sim", "viz"}
    assert {"wingfield.io.results", "wingfield.atomic"} <= imports
    # ``from wingfield import __version__`` is the package itself, exempt
    cli_imports = {module for _, module in runtime_imports(PACKAGE_ROOT / "cli.py")}
    assert "wingfield" in cli_imports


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
        ("wingfield.guidance", "from wingfield.models import CoordinatedTurn\n", 1),
        ("wingfield.sim.scenario", "import wingfield.metrics\n", 1),
        ("wingfield.metrics", "from wingfield.io.results import metrics_to_dict\n", 1),
        ("wingfield.viz.plots", "from wingfield import cli\n", 1),
        ("wingfield.models.fixed_wing", "from wingfield.guidance import build_law\n", 0),
        ("wingfield.io.results", "from wingfield.viz import save_figure\n", 1),
        ("wingfield.kernels.step", "from wingfield.sim import Scenario\n", 1),
        ("wingfield.sim.compiled", "from wingfield.kernels.step import fly_steps\n", 0),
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
    loaded = _loaded_after(
        "import wingfield.viz, wingfield.viz.backend as m; m.require_matplotlib()"
    )
    assert "matplotlib" in loaded


def test_every_layer_has_a_rank_of_its_own() -> None:
    assert len(set(RANKS.values())) == len(RANKS)
    assert RANKS["kernels"] < RANKS["sim"] and RANKS["io"] < RANKS["viz"]


def _private_imports(source: str, module: str, *, package: bool = False) -> list[str]:
    """Names starting with ``_`` that ``source`` imports from another wingfield module,
    modules starting with ``_`` it imports, and ``_`` attributes it reads from a wingfield
    module it imported."""
    tree = ast.parse(source)
    here = module.split(".")
    parent = here if package else here[:-1]
    found: list[str] = []
    bound: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = parent[: len(parent) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "wingfield":
                continue
            parts = target.split(".")
            if any(part.startswith("_") and not part.startswith("__") for part in parts):
                found.append(f"line {node.lineno}: from {target}")
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    found.append(f"line {node.lineno}: {target}.{alias.name}")
                bound.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "wingfield":
                    bound.add((alias.asname or alias.name).split(".")[0])
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in bound
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            found.append(f"line {node.lineno}: {node.value.id}.{node.attr}")
    return found


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: module_name(p))
def test_module_imports_no_private_name_of_another_module(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    found = _private_imports(text, module_name(path), package=is_package(path))
    assert not found, f"{module_name(path)} reaches into private names: {found}"


def test_private_import_check_flags_private_names_modules_and_attributes() -> None:
    module = "wingfield.io.campaign_file"
    assert _private_imports("from wingfield.io.scenario_file import _read_file\n", module)
    assert _private_imports("from wingfield.viz._backend import figure\n", module)
    assert _private_imports(
        "from wingfield.kernels import step\nx = step._parallel_step\n", module
    )
    assert not _private_imports("from wingfield.io.scenario_file import read_text_file\n", module)
    assert not _private_imports("import numpy as np\nx = np._NoValue\n", module)


#: The most parameters a function of the package may take (``self`` and ``cls`` aside).
MAX_PARAMETERS = 12


def _parameter_counts(source: str) -> list[tuple[int, str, int]]:
    counts = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            arguments = node.args
            names = [a.arg for a in arguments.posonlyargs + arguments.args + arguments.kwonlyargs]
            names += [a.arg for a in (arguments.vararg, arguments.kwarg) if a is not None]
            if names and names[0] in ("self", "cls"):
                names = names[1:]
            counts.append((len(names), getattr(node, "name", "<lambda>"), node.lineno))
    return counts


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: module_name(p))
def test_no_function_takes_more_than_twelve_parameters(path: Path) -> None:
    long = [
        f"{name} (line {line}): {count}"
        for count, name, line in _parameter_counts(path.read_text(encoding="utf-8"))
        if count > MAX_PARAMETERS
    ]
    assert not long, f"{module_name(path)}: functions with more than {MAX_PARAMETERS}: {long}"


def test_parameter_count_sees_every_kind_of_parameter() -> None:
    source = "def f(a, /, b, *c, d, e=1, **f):\n    pass\nclass K:\n    def m(self, x): pass\n"
    assert sorted(count for count, _, _ in _parameter_counts(source)) == [1, 6]
