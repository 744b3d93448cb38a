"""Canonical set: grid, views, storage, lazy loading and staleness (thesis 3.2, 3.3)."""
from pathlib import Path

import numpy as np
import pytest

from param_match_toy import TOY_HASH, toy_atmospheres, toy_bin_means, toy_set
from tti_core.estimators.param_match import canonical_set as cs_mod
from tti_core.estimators.param_match.canonical_set import (ATMOSPHERES, RANGES_M, VELOCITIES_MPS, BuildSettings,
                                                           CanonicalSet, tabulate_means)


def test_grid_is_the_thesis_grid():
    assert (ATMOSPHERES.size, VELOCITIES_MPS.size, RANGES_M.size) == (27, 37, 177)
    assert (VELOCITIES_MPS[0], VELOCITIES_MPS[-1], RANGES_M[0], RANGES_M[-1]) == (200, 1100, 100, 4500)
    assert ATMOSPHERES.size * VELOCITIES_MPS.size * RANGES_M.size == 176823


def test_views_of_the_full_toy_set():
    cset = toy_set()
    assert cset.means.shape == cset.unit.shape == cset.log_p.shape == (176823, 60)
    assert cset.means.dtype == cset.unit.dtype == cset.log_p.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(cset.unit.astype(np.float64), axis=1), 1.0, atol=1e-6)  # eq. 3.8
    np.testing.assert_allclose(np.exp(cset.log_p.astype(np.float64)).sum(axis=1), 1.0, atol=1e-5)
    a, v, r = 4, 12, 76  # ATM 5, 500 m/s, 2000 m
    flat = np.ravel_multi_index((a, v, r), cset.grid_shape)
    assert cset.tti_s[flat] == pytest.approx(2000.0 / 500.0)
    assert cset.total_per_mw_sr[flat] == pytest.approx(cset.means[flat].astype(np.float64).sum())
    assert tuple(int(i) for i in cset.grid_index(flat)) == (a, v, r)


def test_tabulate_means_calls_bin_means_once_per_atmosphere_over_the_grid():
    models = toy_atmospheres()[:2]
    velocities, ranges = VELOCITIES_MPS[:3], RANGES_M[5:9]
    means = tabulate_means(toy_bin_means, models, velocities, ranges, BuildSettings(), progress=False)
    assert means.shape == (2, 3, 4, 20, 3) and means.dtype == np.float32
    direct = toy_bin_means(models[1], 1.0, velocities[2], ranges[3])
    np.testing.assert_allclose(means[1, 2, 3], direct, rtol=1e-6)
    # time order: the source approaches, so the last bin is the brightest in ring 1
    assert np.all(np.diff(means[..., 0], axis=-1) > 0)


def small_set(physics_hash=TOY_HASH, settings=BuildSettings()) -> CanonicalSet:
    means = tabulate_means(toy_bin_means, toy_atmospheres()[:2], VELOCITIES_MPS[:4], RANGES_M[:6], settings,
                           progress=False)
    return CanonicalSet(means, ATMOSPHERES[:2], VELOCITIES_MPS[:4], RANGES_M[:6], physics_hash, settings)


def test_save_and_read_round_trip(tmp_path):
    cset = small_set(settings=BuildSettings(azimuth_rad=0.1))
    path = cset.save(tmp_path / "sub" / "set.npz")
    back = CanonicalSet.read(path)
    np.testing.assert_array_equal(back.means, cset.means)
    np.testing.assert_array_equal(back.ranges_m, cset.ranges_m)
    np.testing.assert_array_equal(back.atmospheres, cset.atmospheres)
    assert back.physics_hash == TOY_HASH and back.settings == cset.settings
    assert not list(tmp_path.glob("**/*partial*"))


@pytest.mark.parametrize("means, reason", [
    (np.ones((2, 4, 6, 20, 2)), "shape"),
    (np.full((2, 4, 6, 20, 3), np.nan), "finite"),
    (np.zeros((2, 4, 6, 20, 3)), "zero"),
])
def test_rejects_bad_means(means, reason):
    with pytest.raises(ValueError, match=reason):
        CanonicalSet(means, ATMOSPHERES[:2], VELOCITIES_MPS[:4], RANGES_M[:6], TOY_HASH)


def test_default_path_follows_tti_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("TTI_CACHE_DIR", str(tmp_path))
    assert cs_mod.default_path() == tmp_path / "canonical_set.npz"
    monkeypatch.delenv("TTI_CACHE_DIR")
    assert cs_mod.default_path() == Path.home() / ".cache" / "tti_core" / "canonical_set.npz"


@pytest.fixture
def fake_physics(monkeypatch):
    """Physics hash and builder replaced by the toy; returns the list of paths built."""
    built = []
    state = {"hash": TOY_HASH}

    def build(path, progress=True, settings=BuildSettings()):
        built.append(Path(path))
        cset = small_set(state["hash"], settings)
        cset.save(path)
        return cset

    monkeypatch.setattr(cs_mod, "current_physics_hash", lambda: state["hash"])
    monkeypatch.setattr(cs_mod, "build_canonical_set", build)
    monkeypatch.setattr(cs_mod, "_LOADED", {})
    return built, state


def test_load_builds_when_missing_then_reads_once(fake_physics, tmp_path):
    built, _ = fake_physics
    path = tmp_path / "set.npz"
    first = cs_mod.load_canonical_set(path)
    assert built == [path.resolve()] and path.is_file()
    assert cs_mod.load_canonical_set(path) is first  # cached: neither rebuilt nor read again
    cs_mod._LOADED.clear()
    again = cs_mod.load_canonical_set(path)
    assert len(built) == 1 and again is not first  # read from disk, not rebuilt
    np.testing.assert_array_equal(again.means, first.means)


def test_load_rebuilds_when_physics_or_settings_changed(fake_physics, tmp_path):
    built, state = fake_physics
    path = tmp_path / "set.npz"
    small_set().save(path)
    assert cs_mod.stale_reason(path) == ""
    state["hash"] = "toy-rings-2"
    assert "other physics tables" in cs_mod.stale_reason(path)
    assert cs_mod.load_canonical_set(path).physics_hash == "toy-rings-2" and len(built) == 1
    small_set("toy-rings-2", BuildSettings(frames_per_bin=5)).save(path)
    assert "other settings" in cs_mod.stale_reason(path)
    path.write_bytes(b"not an npz")
    assert "unreadable" in cs_mod.stale_reason(path)


def test_info_command(fake_physics, tmp_path, capsys):
    path = tmp_path / "set.npz"
    assert cs_mod.main(["info", "--path", str(path)]) == 1
    assert "does not exist" in capsys.readouterr().out
    small_set().save(path)
    assert cs_mod.main(["info", "--path", str(path)]) == 0
    out = capsys.readouterr().out
    assert "entries: 48 = 2 atmospheres x 4 velocities" in out and TOY_HASH in out


def test_nbytes_counts_the_matchers_memo_views():
    cset = small_set()
    base = cset.nbytes
    assert base == sum(a.nbytes for a in (cset.means, cset.unit, cset.log_p, cset.total_per_mw_sr, cset.tti_s))
    cset.memo("array", lambda: np.zeros(10))
    cset.memo("tuple", lambda: (np.zeros(5, dtype=np.float32), np.zeros((2, 3)), 7))
    assert cset.nbytes == base + 80 + 20 + 48



def test_two_saves_of_one_set_at_once_both_succeed(tmp_path, monkeypatch):
    # Campaign workers that both found the set missing build and save it at the same time. Here the
    # second save runs whole while the first is between writing its aside file and renaming it (with
    # one shared aside name the first rename then found its file gone): both succeed, the set is whole.
    path = tmp_path / "canonical_set.npz"
    small = CanonicalSet(np.ones((1, 1, 1, 20, 3)), [5], [500.0], [2000.0], TOY_HASH)
    write, nested = np.savez_compressed, []

    def write_then_let_another_save(file, **arrays):
        write(file, **arrays)
        if not nested:
            nested.append(file)
            small.save(path)

    monkeypatch.setattr(np, "savez_compressed", write_then_let_another_save)
    small.save(path)
    assert nested and CanonicalSet.read(path).n_entries == 1
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no aside file left
