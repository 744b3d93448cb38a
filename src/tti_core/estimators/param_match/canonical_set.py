"""The canonical set of the parameter-matching estimators (thesis 3.2, docs/design.md 5.2).

Noiseless 60-vectors (20 bins of 10 Hz x 3 rings, bin-major) per mW/sr for 27 atmospheres x
37 closing velocities x 177 ranges; the range is the range at the END of the last frame
(thesis 3.2.2). Built from the physics core (`tti_core.streams.signal_model.ring_bin_means`), stored
float32 as a compressed npz with its grid axes, the physics hash and the build settings, loaded
once per path and rebuilt when stale.

Console: ``tti-canonical build [--path P]`` and ``tti-canonical info [--path P]``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from tti_core.estimators.likelihood import P_FLOOR

#: Grid of thesis 3.2: table 3.1 atmospheres, 200..1100 m/s and 100..4500 m, both step 25.
ATMOSPHERES = np.arange(1, 28, dtype=np.int16)
VELOCITIES_MPS = np.arange(200.0, 1100.0 + 1.0, 25.0)
RANGES_M = np.arange(100.0, 4500.0 + 1.0, 25.0)


@dataclass(frozen=True)
class BuildSettings:
    """What the templates depend on besides the physics tables; a change makes a set stale."""

    ring_radii_deg: tuple[float, ...] = (2.5, 14.0, 45.0)
    n_bins: int = 20
    frames_per_bin: int = 10
    frame_period_s: float = 0.01
    azimuth_rad: float = 0.0
    elevation_rad: float = 0.0

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "BuildSettings":
        fields = json.loads(text)
        fields["ring_radii_deg"] = tuple(fields["ring_radii_deg"])
        return cls(**fields)


class CanonicalSet:
    """Noiseless ring-bin means per mW/sr on the (atmosphere, velocity, range) grid.

    Views built once here: ``unit`` (unit-norm rows, eq. 3.8), ``log_p`` (log multinomial
    shapes, floored), ``total_per_mw_sr`` (sum of each row), ``tti_s`` (range / velocity), all
    on the flattened entry index (atmosphere-major, range fastest).
    """

    def __init__(self, means_per_mw_sr, atmospheres, velocities_mps, ranges_m, physics_hash: str,
                 settings: BuildSettings = BuildSettings()):
        self.atmospheres = np.asarray(atmospheres, dtype=np.int16)
        self.velocities_mps = np.asarray(velocities_mps, dtype=np.float64)
        self.ranges_m = np.asarray(ranges_m, dtype=np.float64)
        self.physics_hash = str(physics_hash)
        self.settings = settings
        self.grid_shape = (self.atmospheres.size, self.velocities_mps.size, self.ranges_m.size)
        self.vector_shape = (settings.n_bins, 3)
        means = np.ascontiguousarray(means_per_mw_sr, dtype=np.float32)
        if means.shape not in (self.grid_shape + self.vector_shape, (self.n_entries, self.n_elements)):
            raise ValueError(f"means shape {means.shape} does not match the grid "
                             f"{self.grid_shape + self.vector_shape}")
        if not (np.isfinite(means).all() and (means >= 0).all() and (means.sum(axis=-1) > 0).all()):
            raise ValueError("means must be finite, non-negative and not all zero in any entry")
        self.means = means.reshape(self.n_entries, self.n_elements)
        rows = self.means.astype(np.float64)
        self.total_per_mw_sr = rows.sum(axis=1)
        self.unit = (rows / np.linalg.norm(rows, axis=1, keepdims=True)).astype(np.float32)  # eq. 3.8
        shapes = np.maximum(rows / self.total_per_mw_sr[:, None], P_FLOOR)
        self.log_p = np.log(shapes).astype(np.float32)
        _, v, r = self.grid_index(np.arange(self.n_entries))
        self.tti_s = self.ranges_m[r] / self.velocities_mps[v]
        self._memo: dict = {}

    @property
    def n_entries(self) -> int:
        return int(np.prod(self.grid_shape))

    @property
    def n_elements(self) -> int:
        return int(np.prod(self.vector_shape))

    @property
    def nbytes(self) -> int:
        """Memory held by the set and its views (bytes)."""
        arrays = [self.means, self.unit, self.log_p, self.total_per_mw_sr, self.tti_s]
        for view in self._memo.values():  # an array, or a tuple of arrays and scalars
            arrays.extend(v for v in (view if isinstance(view, tuple) else (view,)) if isinstance(v, np.ndarray))
        return sum(a.nbytes for a in arrays)

    def grid_index(self, flat):
        """(atmosphere, velocity, range) positions of flat entry indices."""
        return np.unravel_index(flat, self.grid_shape)

    def memo(self, key, build: Callable[[], object]):
        """A view a matcher derives from this set, built on first use and kept with the set."""
        if key not in self._memo:
            self._memo[key] = build()
        return self._memo[key]

    def save(self, path) -> Path:
        """Write a compressed npz (written aside, then renamed, so a reader never sees half). The
        aside file is this process's own: campaign workers that find the set missing build it at
        once, and with one shared name the second rename found its file gone (tti-eval's error)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, partial = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".partial.npz")
        os.close(handle)
        np.savez_compressed(partial, means_per_mw_sr=self.means.reshape(self.grid_shape + self.vector_shape),
                            atmospheres=self.atmospheres, velocities_mps=self.velocities_mps,
                            ranges_m=self.ranges_m, physics_hash=np.array(self.physics_hash),
                            settings=np.array(self.settings.to_json()))
        os.replace(partial, path)
        return path

    @classmethod
    def read(cls, path) -> "CanonicalSet":
        with np.load(Path(path), allow_pickle=False) as data:
            return cls(data["means_per_mw_sr"], data["atmospheres"], data["velocities_mps"], data["ranges_m"],
                       str(data["physics_hash"]), BuildSettings.from_json(str(data["settings"])))


def tabulate_means(bin_means: Callable, models: Sequence, velocities_mps, ranges_m, settings: BuildSettings,
                   progress: bool = True) -> np.ndarray:
    """Means per mW/sr, shape (models, velocities, ranges, n_bins, 3), one bin_means call a model.

    bin_means has the signature of signal_model.ring_bin_means(model, intensity_mw_sr,
    velocity_mps, range_end_m, n_bins, frames_per_bin) and broadcasts over velocity and range.
    """
    from tqdm import tqdm

    v = np.asarray(velocities_mps, dtype=np.float64)[:, None]
    r = np.asarray(ranges_m, dtype=np.float64)[None, :]
    out = np.empty((len(models), v.size, r.size, settings.n_bins, 3), dtype=np.float32)
    for i, model in enumerate(tqdm(models, desc="canonical set", unit="atm", disable=not progress)):
        out[i] = bin_means(model, 1.0, v, r, n_bins=settings.n_bins, frames_per_bin=settings.frames_per_bin)
    return out


def current_physics_hash() -> str:
    """The hash of the physics tables the set would be built from now."""
    from tti_core.physics.scattering_tables import physics_hash

    return physics_hash()


def build_canonical_set(path=None, progress: bool = True, settings: BuildSettings = BuildSettings()) -> CanonicalSet:
    """Tabulate the thesis grid from the physics core and save it to path (default_path())."""
    from tti_core.physics.atmosphere import preset
    from tti_core.streams.signal_model import SignalModel, ring_bin_means

    models = [SignalModel(preset(int(n)), azimuth_rad=settings.azimuth_rad, elevation_rad=settings.elevation_rad,
                          ring_radii_deg=settings.ring_radii_deg, frame_period_s=settings.frame_period_s)
              for n in ATMOSPHERES]
    means = tabulate_means(ring_bin_means, models, VELOCITIES_MPS, RANGES_M, settings, progress)
    cset = CanonicalSet(means, ATMOSPHERES, VELOCITIES_MPS, RANGES_M, current_physics_hash(), settings)
    cset.save(path or default_path())
    return cset


def default_path() -> Path:
    """$TTI_CACHE_DIR/canonical_set.npz, else ~/.cache/tti_core/canonical_set.npz."""
    root = os.environ.get("TTI_CACHE_DIR")
    return (Path(root) if root else Path.home() / ".cache" / "tti_core") / "canonical_set.npz"


def stale_reason(path, settings: BuildSettings = BuildSettings()) -> str:
    """Why the stored set at path cannot be used ('' when it can)."""
    path = Path(path)
    if not path.is_file():
        return f"{path} does not exist"
    try:
        with np.load(path, allow_pickle=False) as data:
            stored_hash, stored_settings = str(data["physics_hash"]), str(data["settings"])
    except (OSError, ValueError, KeyError) as exc:
        return f"{path} is unreadable ({exc})"
    if stored_hash != current_physics_hash():
        return f"{path} was built from other physics tables (hash {stored_hash})"
    if BuildSettings.from_json(stored_settings) != settings:
        return f"{path} was built with other settings ({stored_settings})"
    return ""


def check_set_path(name: str, path) -> str:
    """path if a canonical set can be read or built there, else ValueError saying why: '' (the
    default), a set file (a stale one is rebuilt in place), or a new file in an existing
    directory. A directory, a file that is not a set (never overwritten) or a missing directory
    is refused, before a build of a minute starts."""
    if not path:
        return path
    where = Path(path).expanduser()
    if where.is_dir():
        raise ValueError(f"{name} = {str(path)!r} is a directory: give the set's file, e.g. {where / 'canonical_set.npz'}")
    if where.exists():
        try:
            with np.load(where, allow_pickle=False) as data:
                missing = {"means_per_mw_sr", "physics_hash", "settings"} - set(data.files)
        except (OSError, ValueError) as exc:
            raise ValueError(f"{name} = {str(path)!r} is not a canonical set ({exc}): it is not overwritten; "
                             "give another path or remove it") from None
        if missing:
            raise ValueError(f"{name} = {str(path)!r} is not a canonical set (no {', '.join(sorted(missing))}): "
                             "it is not overwritten; give another path or remove it")
    elif not where.parent.is_dir():
        raise ValueError(f"{name} = {str(path)!r}: the directory {where.parent} does not exist")
    elif not os.access(where.parent, os.W_OK):
        raise ValueError(f"{name} = {str(path)!r}: the directory {where.parent} is not writable (the set is built there)")
    return path


_LOADED: dict[Path, CanonicalSet] = {}


def load_canonical_set(path=None, progress: bool = False) -> CanonicalSet:
    """The set at path (default_path()), read once per process; rebuilt first if stale or missing."""
    path = Path(path or default_path()).expanduser().resolve()
    if path not in _LOADED:
        reason = stale_reason(path)
        if reason:
            print(f"tti_core.estimators.param_match.canonical_set: rebuilding: {reason}", file=sys.stderr)
            _LOADED[path] = build_canonical_set(path, progress=progress)
        else:
            _LOADED[path] = CanonicalSet.read(path)
    return _LOADED[path]


def describe(cset: CanonicalSet, path: Path) -> str:
    """A few lines for `tti-canonical info`."""
    size = f"{path.stat().st_size / 1e6:.1f} MB on disk" if path.is_file() else "not on disk"
    return "\n".join([
        f"path: {path} ({size}, {cset.nbytes / 1e6:.1f} MB loaded with views)",
        f"entries: {cset.n_entries} = {cset.grid_shape[0]} atmospheres x {cset.grid_shape[1]} velocities "
        f"({cset.velocities_mps[0]:g}..{cset.velocities_mps[-1]:g} m/s) x {cset.grid_shape[2]} ranges "
        f"({cset.ranges_m[0]:g}..{cset.ranges_m[-1]:g} m), vectors {cset.vector_shape}",
        f"physics hash: {cset.physics_hash}",
        f"settings: {cset.settings.to_json()}",
    ])


def main(argv=None) -> int:
    """tti-canonical build|info [--path P]."""
    parser = argparse.ArgumentParser(prog="tti-canonical", description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=("build", "info"))
    parser.add_argument("--path", type=Path, default=None, help=f"npz file (default {default_path()})")
    args = parser.parse_args(argv)
    path = Path(args.path or default_path()).expanduser().resolve()
    if args.command == "build":
        start = time.perf_counter()
        cset = build_canonical_set(path, progress=True)
        print(f"built in {time.perf_counter() - start:.1f} s")
    else:
        reason = stale_reason(path)
        if reason:
            print(f"stale: {reason}; run `tti-canonical build`")
            return 1
        cset = load_canonical_set(path)
    print(describe(cset, path))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
