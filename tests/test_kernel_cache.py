"""The kernels' numba cache is cleared when any kernel source changes (not only a
function's own file, which is all numba checks)."""

from __future__ import annotations

from pathlib import Path

import pytest

cache = pytest.importorskip("wingfield.kernels.cache")


def _entries(directory: Path, *names: str) -> None:
    for name in names:
        (directory / name).write_bytes(b"compiled")


def test_entries_are_cleared_when_an_inlined_helper_changes(tmp_path: Path) -> None:
    sources_dir = tmp_path / "kernels"
    sources_dir.mkdir()
    step = sources_dir / "step.py"
    helper = sources_dir / "pair.py"
    step.write_text("def fly_steps(): ...\n")
    helper.write_text("def pair(): return 1\n")
    sources = [step, helper]
    directory = tmp_path / "cache"
    directory.mkdir()
    kept = ("other.function-3.py311.nbi", "step.py311.pyc")
    _entries(directory, "step.fly_steps-1.py311.nbi", "step.fly_steps-1.py311.1.nbc", *kept)
    # no fingerprint yet: whatever is cached may be stale
    assert cache.clear_stale_entries(directory, sources)
    assert sorted(entry.name for entry in directory.iterdir()) == sorted(
        (*kept, cache.FINGERPRINT_NAME)
    )
    # compiled again, and the sources unchanged: kept
    _entries(directory, "step.fly_steps-1.py311.nbi", "step.fly_steps-1.py311.1.nbc")
    assert not cache.clear_stale_entries(directory, sources)
    assert (directory / "step.fly_steps-1.py311.nbi").exists()
    # the helper the step inlines is edited; the step's own file is not
    helper.write_text("def pair(): return 2\n")
    assert cache.clear_stale_entries(directory, sources)
    assert not (directory / "step.fly_steps-1.py311.nbi").exists()
    assert not (directory / "step.fly_steps-1.py311.1.nbc").exists()
    assert all((directory / name).exists() for name in kept)


def test_an_edited_source_outside_the_package_clears_the_owners_entries(tmp_path: Path) -> None:
    # the kernels (owners) compile in a constant of a module outside their package (as
    # MAJOR_AXIS_OFFSET of fields/cauchy.py): editing it clears the owners' entries only
    package = tmp_path / "kernels"
    package.mkdir()
    owner = package / "pair.py"
    owner.write_text("from wingfield.fields.cauchy import MAJOR_AXIS_OFFSET\n")
    outside = tmp_path / "cauchy.py"
    outside.write_text("MAJOR_AXIS_OFFSET = 1.734\n")
    directory = tmp_path / "cache"
    assert cache.clear_stale_entries(directory, [owner, outside], [owner])
    foreign = ("cauchy.cauchy_force-2.py311.nbi", "cauchy.cauchy_force-2.py311.1.nbc")
    _entries(directory, "pair.cauchy_pair-7.py311.nbi", "pair.cauchy_pair-7.py311.1.nbc", *foreign)
    assert not cache.clear_stale_entries(directory, [owner, outside], [owner])
    outside.write_text("MAJOR_AXIS_OFFSET = 1.8\n")
    assert cache.clear_stale_entries(directory, [owner, outside], [owner])
    assert not (directory / "pair.cauchy_pair-7.py311.nbi").exists()
    assert not (directory / "pair.cauchy_pair-7.py311.1.nbc").exists()
    assert all((directory / name).exists() for name in foreign)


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


def test_the_fingerprint_covers_every_source_the_kernels_compile_in() -> None:
    import wingfield

    package = Path(cache.__file__).parent
    root = Path(wingfield.__file__).parent
    sources = cache.kernel_sources()
    assert sources == sorted(sources)
    # every kernel module, and the modules outside the package they import: the field
    # whose constants the pair compiles in, the laws and models the records come from
    assert {path.resolve() for path in package.glob("*.py")} <= set(sources)
    for outside in ("fields/cauchy.py", "geometry.py", "models/autopilot.py"):
        assert (root / outside).resolve() in sources, outside
    assert (root / "guidance" / "potential_field.py").resolve() in sources
    # nothing the kernels do not import
    assert (root / "cli.py").resolve() not in sources
    assert (root / "viz" / "plots.py").resolve() not in sources


def test_the_cache_directory_is_where_numba_keeps_the_kernels() -> None:
    step = pytest.importorskip("wingfield.kernels.step")
    assert cache.cache_directory() == Path(step.fly_steps._cache._cache_path)
    stamp = cache.cache_directory() / cache.FINGERPRINT_NAME
    assert stamp.read_text().strip() == cache.sources_fingerprint(cache.kernel_sources())
