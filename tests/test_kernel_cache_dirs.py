"""Other versions' kernel cache directories: removed once unused for IDLE_DAYS, and only when they are ours.

Time is injected (``now_s``) and the directories' ages are set with ``os.utime``; nothing here compiles.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pytest

import uvpilot.kernels.warm as warm
from uvpilot.kernels.cache import IDLE_DAYS, remove_idle_kernel_dirs
from uvpilot.kernels.cache_locator import KernelCacheLocator

NOW_S = 1_800_000_000.0
DAY_S = 86400.0


def _cache_dir(base: Path, name: str, age_days: float, files: tuple[str, ...] = (
        "scalar.clip-34.py311.nbi", "scalar.clip-34.py311.1.nbc", "warmed-plant-" + "0" * 16)) -> Path:
    d = base / name
    d.mkdir(parents=True)
    for f in files:
        (d / f).write_bytes(b"x")
    stamp = NOW_S - age_days * DAY_S
    for p in [*d.iterdir(), d]:
        os.utime(p, (stamp, stamp))
    return d


def test_only_other_versions_idle_for_the_limit_and_holding_only_cache_files_are_removed(tmp_path) -> None:
    ours = _cache_dir(tmp_path, "0123456789abcdef", 400.0)  # ours is never removed, however old
    idle = _cache_dir(tmp_path, "1111111111111111", IDLE_DAYS + 1.0)
    midwrite = _cache_dir(tmp_path, "2222222222222222", IDLE_DAYS + 5.0,
                          ("gnc.gnc_step-90.py311.nbi.tmp.0a1b2c3d4e5f6a7b", "warmed-gnc-" + "1" * 16))
    recent = _cache_dir(tmp_path, "3333333333333333", IDLE_DAYS - 1.0)
    foreign = _cache_dir(tmp_path, "4444444444444444", 400.0, ("notes.txt",))  # not numba's: not ours
    named = _cache_dir(tmp_path, "kernels_0b7d60e8963c99e7b61ffd9cc1becc08b7bc07c9", 400.0)  # not a DIGEST
    (tmp_path / "5555555555555555").write_text("a file, not a directory")
    removed = remove_idle_kernel_dirs(ours, NOW_S)
    assert removed == [idle, midwrite]
    assert not idle.exists() and not midwrite.exists()
    assert all(d.is_dir() for d in (ours, recent, foreign, named))
    assert (tmp_path / "5555555555555555").is_file()


def test_a_directory_of_the_layout_before_the_kernel_locator_is_ours_too(tmp_path) -> None:
    # numba's own locator filed the code one level down, in kernels_<sha1 of the source directory>
    ours = _cache_dir(tmp_path, "0123456789abcdef", 0.0)
    old = _cache_dir(tmp_path, "1111111111111111", IDLE_DAYS + 1.0, ("warmed-gnc-" + "1" * 16,))
    inner = _cache_dir(old, "kernels_" + "ab" * 20, IDLE_DAYS + 1.0)
    os.utime(old, (inner.stat().st_mtime, inner.stat().st_mtime))
    odd = _cache_dir(tmp_path, "2222222222222222", IDLE_DAYS + 1.0, ())
    _cache_dir(odd, "kernels_not_a_hash", IDLE_DAYS + 1.0)
    os.utime(odd, (inner.stat().st_mtime, inner.stat().st_mtime))
    assert remove_idle_kernel_dirs(ours, NOW_S) == [old]
    assert odd.is_dir()


def test_the_kernels_built_ahead_of_time_are_ours_and_their_use_keeps_the_directory(tmp_path) -> None:
    # uvpilot.kernels.aot: the extension, its signatures (touched by every process that loads it), a failed
    # build's reason and the build lock, in aot/
    ours = _cache_dir(tmp_path, "0123456789abcdef", 0.0)
    built = ("uvpilot_aot_usv_plant.cpython-311-x86_64-linux-gnu.so", "usv-plant.cpython-311-x86_64-linux-gnu.json",
             ".usv-plant.lock")
    idle = _cache_dir(tmp_path, "1111111111111111", IDLE_DAYS + 1.0)
    _cache_dir(idle, "aot", IDLE_DAYS + 1.0, built)
    failed = _cache_dir(tmp_path, "2222222222222222", IDLE_DAYS + 1.0)
    _cache_dir(failed, "aot", IDLE_DAYS + 1.0, ("usv-plant.cpython-311-x86_64-linux-gnu.failed", ".usv-plant.lock"))
    loaded = _cache_dir(tmp_path, "3333333333333333", IDLE_DAYS + 1.0)
    _cache_dir(loaded, "aot", IDLE_DAYS + 1.0, built)
    yesterday = NOW_S - DAY_S  # a SITL loaded it then
    os.utime(loaded / "aot" / "usv-plant.cpython-311-x86_64-linux-gnu.json", (yesterday, yesterday))
    building = _cache_dir(tmp_path, "4444444444444444", IDLE_DAYS + 1.0)
    _cache_dir(building, "aot", IDLE_DAYS + 1.0, ("tmpa1b2c3d4",))  # not one of the built files: left alone
    for d in (idle, failed, loaded, building):
        os.utime(d, (NOW_S - (IDLE_DAYS + 1.0) * DAY_S,) * 2)
    assert remove_idle_kernel_dirs(ours, NOW_S) == [idle, failed]
    assert loaded.is_dir() and building.is_dir()


def test_a_directory_in_use_is_kept_by_its_newest_file(tmp_path) -> None:
    ours = _cache_dir(tmp_path, "0123456789abcdef", 0.0)
    used = _cache_dir(tmp_path, "1111111111111111", IDLE_DAYS + 10.0)
    mark = used / ("warmed-plant-" + "0" * 16)
    os.utime(mark, (NOW_S - DAY_S, NOW_S - DAY_S))  # a warm-up touched its mark yesterday
    assert remove_idle_kernel_dirs(ours, NOW_S) == []
    assert remove_idle_kernel_dirs(ours, NOW_S + IDLE_DAYS * DAY_S) == [used]  # a month later it goes


def test_no_parent_directory_is_nothing_to_remove(tmp_path) -> None:
    assert remove_idle_kernel_dirs(tmp_path / "none" / "0123456789abcdef", NOW_S) == []


def test_the_first_part_warmed_into_a_new_directory_removes_the_idle_ones_and_says_so(
        tmp_path, monkeypatch, caplog) -> None:
    old = _cache_dir(tmp_path, "1111111111111111", IDLE_DAYS + 1.0)
    new = tmp_path / "0123456789abcdef"
    monkeypatch.setattr(KernelCacheLocator, "directory", str(new))
    monkeypatch.setattr(warm, "_PARTS", {name: lambda: None for name in warm.PART_NAMES})  # no compile here
    monkeypatch.setattr(warm.time, "time", lambda: NOW_S)
    with caplog.at_level(logging.INFO, logger="uvpilot.kernels.warm"):
        warm.warm_part("plant")
    assert not old.exists() and warm.part_cached("plant")
    assert f"removed {old}: the compiled kernels of another uvpilot version, unused for 30 days" in caplog.text
    # a directory that already holds a warmed part is not new: its warm-ups look at nothing else
    later = _cache_dir(tmp_path, "2222222222222222", IDLE_DAYS + 1.0)
    warm.warm_part("gnc")
    assert later.is_dir()


@pytest.mark.parametrize("name", ["0123456789ABCDEF", "0123456789abcde", "0123456789abcdef0"])
def test_a_name_that_is_not_a_digest_is_left_alone(tmp_path, name) -> None:
    ours = _cache_dir(tmp_path, "fedcba9876543210", 0.0)
    other = _cache_dir(tmp_path, name, 400.0)
    assert remove_idle_kernel_dirs(ours, NOW_S) == [] and other.is_dir()
