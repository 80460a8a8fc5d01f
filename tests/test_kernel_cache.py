"""The kernels' numba cache is cleared when any kernel source changes (not only a
function's own file, which is all numba checks)."""

from __future__ import annotations

from pathlib import Path

import pytest

cache = pytest.importorskip("wingfield.kernels._cache")


def _entries(directory: Path, *names: str) -> None:
    for name in names:
        (directory / name).write_bytes(b"compiled")


def test_entries_are_cleared_when_an_inlined_helper_changes(tmp_path: Path) -> None:
    sources_dir = tmp_path / "kernels"
    sources_dir.mkdir()
    stepper = sources_dir / "stepper.py"
    helper = sources_dir / "_pair.py"
    stepper.write_text("def step(): ...\n")
    helper.write_text("def pair(): return 1\n")
    sources = [stepper, helper]
    directory = tmp_path / "cache"
    directory.mkdir()
    kept = ("other.function-3.py311.nbi", "stepper.py311.pyc")
    _entries(directory, "stepper.step-1.py311.nbi", "stepper.step-1.py311.1.nbc", *kept)
    # no fingerprint yet: whatever is cached may be stale
    assert cache.clear_stale_entries(directory, sources)
    assert sorted(entry.name for entry in directory.iterdir()) == sorted(
        (*kept, cache.FINGERPRINT_NAME)
    )
    # compiled again, and the sources unchanged: kept
    _entries(directory, "stepper.step-1.py311.nbi", "stepper.step-1.py311.1.nbc")
    assert not cache.clear_stale_entries(directory, sources)
    assert (directory / "stepper.step-1.py311.nbi").exists()
    # the helper the step inlines is edited; the step's own file is not
    helper.write_text("def pair(): return 2\n")
    assert cache.clear_stale_entries(directory, sources)
    assert not (directory / "stepper.step-1.py311.nbi").exists()
    assert not (directory / "stepper.step-1.py311.1.nbc").exists()
    assert all((directory / name).exists() for name in kept)


def test_a_missing_cache_directory_is_created_and_stamped(tmp_path: Path) -> None:
    source = tmp_path / "field.py"
    source.write_text("x = 1\n")
    directory = tmp_path / "not" / "yet"
    assert cache.clear_stale_entries(directory, [source])
    # the first compilation is then kept by the next import
    _entries(directory, "field.kernel-9.py311.nbi")
    assert not cache.clear_stale_entries(directory, [source])
    assert (directory / "field.kernel-9.py311.nbi").exists()


def test_an_unwritable_cache_directory_is_left_alone(tmp_path: Path) -> None:
    source = tmp_path / "field.py"
    source.write_text("x = 1\n")
    blocked = tmp_path / "a-file"
    blocked.write_text("not a directory")
    assert not cache.clear_stale_entries(blocked / "cache", [source])


def test_the_cache_directory_is_where_numba_keeps_the_kernels() -> None:
    stepper = pytest.importorskip("wingfield.kernels.stepper")
    assert cache.cache_directory() == Path(stepper._swarm_step_parallel._cache._cache_path)
    stamp = cache.cache_directory() / cache.FINGERPRINT_NAME
    sources = sorted(Path(stepper.__file__).parent.glob("*.py"))
    assert stamp.read_text().strip() == cache.sources_fingerprint(sources)
