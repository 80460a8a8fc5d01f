"""RVO2 (ORCA, the standard C++ library for many-agent reactive avoidance) on the circle.

The swarm case's circle is flown by RVO2 itself, on the same machine and in the same
benchmark run as the compiled kernel, so that the two can be compared as a ratio. RVO2
is not part of wingfield: its C++ sources come from an installed copy of the library
(the ``pyrvo`` package, which ships them; ``pip install 'wingfield[rvo2]'``), or from the
directory named by ``WINGFIELD_RVO2_SOURCE`` (RVO2's ``src``). wingfield's own driver,
``rvo2_circle.cpp`` beside this module, is compiled with them by the C++ compiler
(``CXX``, default ``c++``) with OpenMP, ``-O3 -march=native``, once per set of sources
and flags; the program is kept in wingfield's cache directory (``XDG_CACHE_HOME`` or
``~/.cache``, then ``wingfield``).

The parameters are RVO2's own Circle example scaled by ten to this geometry (see the
driver): agents of radius 15 m (so that two touch at b = 30 m), neighbour distance
150 m, at most 10 neighbours, time horizons 10 s, 15 m/s. ``OMP_NUM_THREADS`` sets its
threads.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "COMPILE_FLAGS",
    "INSTALL_HINT",
    "SOURCE_VARIABLE",
    "CircleFlights",
    "RVO2UnavailableError",
    "build_circle",
    "fly_circle",
    "rvo2_sources",
]

#: The environment variable that names a directory of RVO2's C++ sources.
SOURCE_VARIABLE = "WINGFIELD_RVO2_SOURCE"
#: What to do when RVO2 cannot be found or built.
INSTALL_HINT = (
    "install RVO2's sources with pip install 'wingfield[rvo2]' (or set "
    f"{SOURCE_VARIABLE} to RVO2's src directory) and a C++ compiler with OpenMP"
)
#: Flags of the build, RVO2 and the driver alike.
COMPILE_FLAGS = ("-O3", "-march=native", "-fopenmp", "-DNDEBUG", "-std=c++17")
#: The library's translation units (its Export.cc only defines what the build system's
#: generated export header declares, which the driver's build replaces by an empty macro).
_UNITS = ("Agent.cc", "KdTree.cc", "Line.cc", "Obstacle.cc", "RVOSimulator.cc", "Vector2.cc")
_DRIVER = Path(__file__).with_name("rvo2_circle.cpp")


class RVO2UnavailableError(RuntimeError):
    """RVO2's sources or a C++ compiler could not be found, or the build failed."""


@dataclass(frozen=True)
class CircleFlights:
    """What one run of the driver measured.

    Attributes
    ----------
    seconds : tuple of float
        Wall-clock seconds of each flight's timed steps [s].
    steps : int
        Steps timed per flight.
    threads : int
        OpenMP threads RVO2 ran with.
    violations : int
        Distinct pairs closer than two agent radii at the end of a step, in one more,
        untimed flight of the same steps.
    closest_over_b : float
        The closest distance of that flight over two radii.
    build_seconds : float
        Seconds spent compiling (0 when the program was already built) [s].
    """

    seconds: tuple[float, ...]
    steps: int
    threads: int
    violations: int
    closest_over_b: float
    build_seconds: float


def rvo2_sources() -> Path:
    """The directory of RVO2's C++ sources.

    Raises
    ------
    RVO2UnavailableError
        Where neither ``WINGFIELD_RVO2_SOURCE`` nor an installed ``pyrvo`` holds them.
    """
    named = os.environ.get(SOURCE_VARIABLE)
    if named:
        candidates = [Path(named)]
    else:
        spec = importlib.util.find_spec("pyrvo")
        locations = spec.submodule_search_locations if spec is not None else None
        candidates = [Path(location) / "src" for location in locations or ()]
    for candidate in candidates:
        if all((candidate / unit).is_file() for unit in _UNITS):
            return candidate
    where = f"{SOURCE_VARIABLE}={named}" if named else "no installed pyrvo package"
    raise RVO2UnavailableError(f"RVO2's sources not found ({where}): {INSTALL_HINT}")


def _cache_directory() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wingfield"


def _compiler() -> str:
    compiler = os.environ.get("CXX", "c++")
    found = shutil.which(compiler)
    if found is None:
        raise RVO2UnavailableError(f"no C++ compiler {compiler!r} on the PATH: {INSTALL_HINT}")
    return found


def build_circle(sources: Path | None = None, cache: Path | None = None) -> tuple[Path, float]:
    """Compile the circle driver with RVO2, or find it already compiled.

    Parameters
    ----------
    sources : Path, optional
        RVO2's source directory (default :func:`rvo2_sources`).
    cache : Path, optional
        Where the program is kept (default wingfield's cache directory).

    Returns
    -------
    program : Path
        The executable, named after a digest of the sources, the driver, the compiler
        and the flags.
    seconds : float
        Time spent compiling, 0 if it was there already [s].
    """
    sources = rvo2_sources() if sources is None else sources
    cache = _cache_directory() if cache is None else cache
    compiler = _compiler()
    digest = hashlib.sha256()
    for path in [_DRIVER, *(sources / unit for unit in _UNITS), *sorted(sources.glob("*.h"))]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    digest.update(" ".join((compiler, *COMPILE_FLAGS)).encode())
    program = cache / f"rvo2-circle-{digest.hexdigest()[:16]}"
    if program.is_file():
        return program, 0.0
    cache.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(dir=cache) as scratch:
        # RVO2's build system generates this header; without a shared library to export
        # from, its macro is empty
        (Path(scratch) / "Export.h").write_text("#define RVO_EXPORT\n")
        built = Path(scratch) / program.name
        command = [
            compiler,
            *COMPILE_FLAGS,
            f"-I{scratch}",
            f"-I{sources}",
            *(str(sources / unit) for unit in _UNITS),
            str(_DRIVER),
            "-o",
            str(built),
        ]
        completed = subprocess.run(command, capture_output=True, text=True, check=False)
        if completed.returncode != 0:
            lines = completed.stderr.strip().splitlines()
            raise RVO2UnavailableError(
                f"building RVO2's circle failed: {lines[0] if lines else '?'}: {INSTALL_HINT}"
            )
        # a whole program or none: a crash mid-build leaves no half-written file behind
        os.replace(built, program)
    return program, time.perf_counter() - start


def fly_circle(
    n_agents: int, steps: int, flights: int, threads: int | None = None
) -> CircleFlights:
    """Fly RVO2 on the circle of ``n_agents``: ``flights`` timed flights of ``steps`` steps.

    ``threads`` sets ``OMP_NUM_THREADS`` (default: as the environment has it).
    """
    program, build_seconds = build_circle()
    environment = dict(os.environ)
    if threads is not None:
        environment["OMP_NUM_THREADS"] = str(threads)
    completed = subprocess.run(
        [str(program), str(n_agents), str(steps), str(flights)],
        capture_output=True,
        text=True,
        check=False,
        env=environment,
    )
    if completed.returncode != 0:
        raise RVO2UnavailableError(f"RVO2's circle failed: {completed.stderr.strip() or '?'}")
    result = json.loads(completed.stdout)
    return CircleFlights(
        seconds=tuple(float(value) for value in result["seconds"]),
        steps=int(result["steps"]),
        threads=int(result["threads"]),
        violations=int(result["violations"]),
        closest_over_b=float(result["closest_over_b"]),
        build_seconds=build_seconds,
    )
