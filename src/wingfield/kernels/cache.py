"""Keep numba's on-disk cache of the kernels in step with every source they compile in.

numba keys each cached function by its own source file only. The kernels inline helpers
from the package's other modules (the pair of :mod:`~wingfield.kernels.pair` in the step)
and compile in constants of modules outside the package (``MAJOR_AXIS_OFFSET`` of
:mod:`wingfield.fields.cauchy`), so after one of those is edited the cached step would go
on running the old code, silently. On import, the package therefore fingerprints its
sources and the source of every ``wingfield`` module they import
(:func:`kernel_sources`) and, when the fingerprint differs from the one stored beside
the cache, removes the kernels' cache entries: the next call compiles afresh.
"""

from __future__ import annotations

import ast
import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "FINGERPRINT_NAME",
    "cache_directory",
    "clear_stale_entries",
    "kernel_sources",
    "sources_fingerprint",
]

#: The file, in the cache directory, that holds the fingerprint of the cached sources.
FINGERPRINT_NAME = "wingfield-kernels.sha256"


def sources_fingerprint(sources: Sequence[Path]) -> str:
    """SHA-256 over the names and contents of ``sources``, in name order."""
    digest = hashlib.sha256()
    for path in sorted(sources, key=lambda item: item.as_posix()):
        digest.update(path.as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cache_directory() -> Path:
    """Where numba caches this package's functions (it depends on the environment:
    beside the sources, ``NUMBA_CACHE_DIR``, or the user's cache)."""
    from numba.core.caching import FunctionCache

    def probe() -> None:  # a function of this directory, for numba's locator
        pass

    return Path(FunctionCache(probe)._cache_path)  # type: ignore[no-untyped-call]


def clear_stale_entries(
    cache: Path, sources: Sequence[Path], owners: Sequence[Path] | None = None
) -> bool:
    """Remove the cache entries of the functions of ``owners`` (default: ``sources``) from
    ``cache`` if the sources changed since the fingerprint stored there (or none is
    stored).

    Returns whether the fingerprint was renewed (a missing directory is created, so that
    a first compilation is stamped and kept). Failures to read or write the cache
    directory (read-only installs) are ignored: numba cannot write there either.
    """
    fingerprint = sources_fingerprint(sources)
    stamp = cache / FINGERPRINT_NAME
    try:
        if stamp.read_text().strip() == fingerprint:
            return False
    except OSError:
        pass
    stems = tuple(f"{path.stem}." for path in (sources if owners is None else owners))
    try:
        cache.mkdir(parents=True, exist_ok=True)
        for entry in cache.iterdir():
            if entry.suffix in (".nbi", ".nbc") and entry.name.startswith(stems):
                entry.unlink(missing_ok=True)
        # written whole, then renamed: a reader sees the old fingerprint or the new one
        handle, temporary = tempfile.mkstemp(dir=cache, prefix=FINGERPRINT_NAME)
        with os.fdopen(handle, "w") as file:
            file.write(fingerprint + "\n")
        os.replace(temporary, stamp)
    except OSError:
        return False
    return True


def _module_file(root: Path, module: str) -> Path | None:
    parts = module.split(".")[1:]
    candidate = root.joinpath(*parts)
    if candidate.with_suffix(".py").is_file():
        return candidate.with_suffix(".py")
    if (candidate / "__init__.py").is_file():
        return candidate / "__init__.py"
    return None


def kernel_sources() -> list[Path]:
    """The kernels' sources and those of the ``wingfield`` modules they import."""
    package = Path(__file__).parent
    root = package.parent
    sources = {path.resolve() for path in package.glob("*.py")}
    for path in sorted(package.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names = [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                if name.split(".")[0] == "wingfield":
                    found = _module_file(root, name)
                    if found is not None:
                        sources.add(found.resolve())
    return sorted(sources)


def refresh() -> None:
    """:func:`clear_stale_entries` for the kernels' sources and numba's cache of them."""
    owners = sorted(Path(__file__).parent.glob("*.py"))
    clear_stale_entries(cache_directory(), kernel_sources(), owners)
