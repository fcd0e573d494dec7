"""On-disk synthesis cache: hits return identical arrays without solving, keys follow
every input, corrupt entries are ignored and replaced, writes are atomic."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from uvpilot.control import synthesis as syn
from uvpilot.control.synthesis import (
    PolytopicProblem,
    TrackingProblem,
    actuator_rate_bounds,
    augment_actuator,
    augment_integral,
)
from uvpilot.control.synthesis_cache import SynthesisCache, cache_key, default_cache_dir

A_DI = np.array([[0.0, 1.0], [0.0, 0.0]])
B_DI = np.array([[0.0], [1.0]])


def _problem(rate_limit: float = 0.5, q: float = 0.1) -> TrackingProblem:
    Aa, Ba, Ga, _ = augment_integral([[-0.5]], [[1.0]], [[1.0]], [[1.0]])
    W = np.array([[1.0]])
    Ab, Bb, Gb = augment_actuator(Aa, Ba, Ga, W, W)
    return TrackingProblem(Ab, Bb, Gb, q * np.eye(3), q * np.eye(1), gamma=None,
                           bounds=actuator_rate_bounds(2, W, W, [rate_limit], 3), r_max=3.0,
                           initial_states=np.diag([1.0, 1.0, 0.2]))


def _forbid_solving(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*_a: object, **_k: object) -> None:
        raise AssertionError("the solver was called on a cache hit")

    monkeypatch.setattr(syn, "synthesize_tracking", boom)
    monkeypatch.setattr(syn, "synthesize_polytopic", boom)
    monkeypatch.setattr(syn, "error_feedback_gain", boom)


def test_second_start_loads_identical_arrays_without_solving(tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    first = SynthesisCache(tmp_path)
    gain = first.tracking(_problem())
    assert (first.solves, first.hits) == (1, 0)
    _forbid_solving(monkeypatch)
    second = SynthesisCache(tmp_path)  # a new process would build a new cache object
    again = second.tracking(_problem())
    assert (second.solves, second.hits) == (0, 1)
    for name in ("K", "P", "X", "Z", "eigenvalues"):
        assert np.array_equal(getattr(again, name), getattr(gain, name)), name
    assert again.gamma == gain.gamma and again.solver == gain.solver and again.r_max == gain.r_max
    assert again.margins == gain.margins and again.lmi_residual == gain.lmi_residual


def test_polytopic_and_error_feedback_round_trip(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    A2 = np.array([[0.0, 1.0], [0.0, -2.0]])
    problem = PolytopicProblem([A_DI, A2], [B_DI, 0.5 * B_DI], None, np.eye(2), np.eye(1))
    cache = SynthesisCache(tmp_path)
    poly = cache.polytopic(problem)
    fb = cache.error_feedback(A_DI, B_DI, decay_rate_per_s=0.5)
    _forbid_solving(monkeypatch)
    other = SynthesisCache(tmp_path)
    poly2 = other.polytopic(problem)
    fb2 = other.error_feedback(A_DI, B_DI, decay_rate_per_s=0.5)
    assert other.hits == 2 and other.solves == 0
    assert np.array_equal(poly2.K, poly.K) and np.array_equal(poly2.X, poly.X)
    assert poly2.lyapunov == "common"
    assert np.array_equal(fb2.F, fb.F) and fb2.decay_rate_per_s == 0.5


@pytest.mark.parametrize(
    "changed",
    [
        lambda: _problem(rate_limit=0.4),        # a limit
        lambda: _problem(q=0.2),                 # a weight
        lambda: _replace(_problem(), r_max=2.5),  # the ellipsoid
        lambda: _replace(_problem(), gamma=9.0),  # the attenuation
        lambda: _replace(_problem(), feedback_states=(0, 1)),
        lambda: _replace(_problem(), A=_problem().A + 1e-12 * np.eye(3)),  # the model, by 1e-12
    ],
)
def test_key_changes_with_every_input(changed) -> None:  # noqa: ANN001
    assert cache_key(changed().cache_payload()) != cache_key(_problem().cache_payload())


def _replace(p: TrackingProblem, **kw: object) -> TrackingProblem:
    from dataclasses import replace

    return replace(p, **kw)


def test_key_is_stable_across_equal_arrays_and_changes_with_the_version(monkeypatch: pytest.MonkeyPatch) -> None:
    a = TrackingProblem(np.asfortranarray(A_DI), B_DI.astype(np.float32), None, np.eye(2, dtype=int), [[1]])
    b = TrackingProblem(A_DI.copy(), B_DI, None, np.eye(2), np.eye(1))
    assert cache_key(a.cache_payload()) == cache_key(b.cache_payload())
    key = cache_key(b.cache_payload())
    assert len(key) == 64 and int(key, 16) >= 0  # a SHA-256 in hex
    monkeypatch.setattr(syn, "SYNTHESIS_VERSION", "test-next")
    assert cache_key(b.cache_payload()) != key


@pytest.mark.parametrize("damage", ["npz-garbage", "json-truncated", "npz-swapped", "json-missing"])
def test_corrupt_entry_is_ignored_and_replaced(tmp_path: Path, damage: str) -> None:
    problem = TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1))
    cache = SynthesisCache(tmp_path)
    gain = cache.tracking(problem)
    key = cache_key(problem.cache_payload())
    npz, meta = cache.paths(key)
    if damage == "npz-garbage":
        npz.write_bytes(b"not a zip file")
    elif damage == "json-truncated":
        meta.write_text(meta.read_text()[:20])
    elif damage == "npz-swapped":  # a valid npz with other numbers: the checksum catches it
        np.savez(npz, K=np.zeros((1, 2)), P=np.eye(2), X=np.eye(2), Z=np.eye(2), eigenvalues=np.zeros(2))
    else:
        meta.unlink()
    assert cache.load(key) is None
    fresh = SynthesisCache(tmp_path)
    again = fresh.tracking(problem)
    assert fresh.solves == 1 and fresh.hits == 0
    np.testing.assert_allclose(again.K, gain.K, rtol=1e-9)
    assert SynthesisCache(tmp_path).load(key) is not None  # replaced by a good entry
    assert json.loads(meta.read_text())["npz_sha256"]


def test_writes_leave_no_temporary_files_and_default_directory(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    cache = SynthesisCache()
    assert cache.directory == tmp_path / "xdg" / "uvpilot" / "synthesis"
    cache.tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1)))
    files = sorted(p.name for p in cache.directory.iterdir())
    assert len(files) == 2 and files[0].endswith(".json") and files[1].endswith(".npz")
    assert not any(name.endswith(".tmp") for name in files)
    assert list(cwd.iterdir()) == []  # never the working directory


def test_default_directory_follows_xdg_cache_home_else_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "uvpilot" / "synthesis"  # read at each call
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == tmp_path / "home" / ".cache" / "uvpilot" / "synthesis"
    for ignored in ("", "relative/cache"):  # the XDG spec: empty or relative means unset
        monkeypatch.setenv("XDG_CACHE_HOME", ignored)
        assert default_cache_dir() == tmp_path / "home" / ".cache" / "uvpilot" / "synthesis"
    assert SynthesisCache(tmp_path / "mine").directory == tmp_path / "mine"  # an explicit directory wins
