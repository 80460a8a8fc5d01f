"""Keep numba's on-disk cache of the kernels in step with all of their sources.

numba keys each cached function by the contents of its own source file only. The
kernels inline helpers from the package's other modules (the pair of ``_pair``, the
law of ``_step``), so after one of those is edited the cached step would go on running
the old helper, silently. On import, the package therefore fingerprints every one of its
sources and, when the fingerprint differs from the one stored beside the cache, removes
the kernels' cache entries: the next call compiles afresh.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["FINGERPRINT_NAME", "cache_directory", "clear_stale_entries", "sources_fingerprint"]

#: The file, in the cache directory, that holds the fingerprint of the cached sources.
FINGERPRINT_NAME = "wingfield-kernels.sha256"


def sources_fingerprint(sources: Sequence[Path]) -> str:
    """SHA-256 over the names and contents of ``sources``, in name order."""
    digest = hashlib.sha256()
    for path in sorted(sources, key=lambda item: item.name):
        digest.update(path.name.encode())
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


def clear_stale_entries(cache: Path, sources: Sequence[Path]) -> bool:
    """Remove the cache entries of ``sources``' functions from ``cache`` if the sources
    changed since the fingerprint stored there (or none is stored).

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
    stems = tuple(f"{path.stem}." for path in sources)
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


def refresh() -> None:
    """:func:`clear_stale_entries` for this package's sources and numba's cache of them."""
    clear_stale_entries(cache_directory(), sorted(Path(__file__).parent.glob("*.py")))
