"""Bin means of the four disjoint annuli for any atmosphere, fast enough for a 10 Hz estimator.

The exact physics (SignalModel) costs about 4 ms an atmosphere; an estimator that marginalizes a
continuous atmosphere needs a hundred of them a window. So at one AOA the per-annulus rate
g_X(u) = r_X(e^u) e^u (u = ln range; counts/s per mW/sr per unit ln R, so that the counts of a
bin are J / v * integral g du) is tabulated once from the exact physics on a grid of atmospheres,
per arena (the four aerosol models), over ozone and ln visibility, and interpolated:

- in (ozone, ln visibility): bicubic Hermite in ln g, the slopes from not-a-knot splines along
  each axis. Ozone acts through an exponential attenuation along every path, so ln g is smooth
  in it; its curvature (the spread of path lengths and of the band's cross-sections) is largest
  in clean air, so the ozone nodes are uniform in t = ln(1 + o / OZONE_SCALE_PPB);
- in u: cubic (four-point Lagrange) between nodes LOG_RANGE_STEP apart;
- over each bin: Gauss-Legendre in u (GAUSS_NODES per bin), exact at the bin's edges for the
  slopes in ln T and ln v (the integral's limits move with them).

Accuracy against the exact physics is measured over the whole prior box by
bench/continuous_model_accuracy.py and tested (tests/core/test_continuous_model.py) in units
of the Poisson sd of the brightest window (500 mW/sr). Geometry: the annuli of
joint/model.py (A = ring 1, A + B = window, B + C = ring 2, D = ring 3); the AOA, pixels and frame
period are the model's, fixed.
"""
from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from tti_core.physics import constants as c
from tti_core.physics.atmosphere import Atmosphere
from tti_core.streams.annuli import ANNULUS_RADII_DEG
from tti_core.validation import check_int, check_range

#: The prior box of the continuous atmosphere (docs/design.md 8: the world the nodes meet). Ozone:
#: boundary-layer 5-150 ppb (physics-notes 1.2, smog episodes 100-150) from 0; visibility: the
#: LOWTRAN haze levels 5-50 km widened to 3 and 100 km.
OZONE_PRIOR_PPB = (0.0, 150.0)
VISIBILITY_PRIOR_KM = (3.0, 100.0)
ARENAS = tuple(c.AEROSOL_MODELS)
#: Ozone nodes uniform in t = ln(1 + o / OZONE_SCALE_PPB): dense where the air is clean.
OZONE_SCALE_PPB = 10.0
#: Range span of the tables (m): 100 m at a window's end to 4500 + 2 x 1100 m at its start, with margin.
RANGE_SPAN_M = (50.0, 7000.0)
LOG_RANGE_STEP = 0.05
GAUSS_NODES = 4
#: Points per block of a Jacobian evaluation: a block's temporaries (about 30 kB a point) stay in
#: cache (measured: 1024 points at once 72 us a point, in blocks of 64 39 us).
JACOBIAN_CHUNK = 64


@dataclass(frozen=True)
class Grid:
    """The atmosphere grid: nodes per axis (ozone, ln visibility)."""

    ozone_nodes: int = 13
    visibility_nodes: int = 21

    def ozone_ppb(self) -> np.ndarray:
        t = np.linspace(0.0, math.log1p(OZONE_PRIOR_PPB[1] / OZONE_SCALE_PPB), self.ozone_nodes)
        return OZONE_SCALE_PPB * np.expm1(t)

    def log_visibility(self) -> np.ndarray:
        return np.linspace(math.log(VISIBILITY_PRIOR_KM[0]), math.log(VISIBILITY_PRIOR_KM[1]), self.visibility_nodes)


def ozone_coordinate(ozone_ppb):
    """t = ln(1 + o / OZONE_SCALE_PPB), the axis the ozone nodes are uniform in."""
    return np.log1p(np.asarray(ozone_ppb, dtype=float) / OZONE_SCALE_PPB)


#: Cubic Hermite basis h00, h10, h01, h11 and its slopes, on the powers (1, a, a^2, a^3) of a in [0, 1].
HERMITE = np.array([[1, 0, 0, 0, 0, 1, 0, 0],
                    [0, 1, 0, 0, -6, -4, 6, -2],
                    [-3, -2, 3, -1, 6, 3, -6, 3],
                    [2, 1, -2, 1, 0, 0, 0, 0]], dtype=float)
#: Four-point Lagrange weights at s relative to nodes -1, 0, 1, 2, and their slopes, on the powers
#: (1, s, s^2, s^3).
LAGRANGE = np.array([[0, 6, 0, 0, -2, -3, 6, -1],
                     [-2, -3, 6, -1, 6, -12, 6, 0],
                     [3, -6, 3, 0, -3, 9, -9, 3],
                     [-1, 3, -3, 1, 0, 0, 0, 0]], dtype=float) / 6


def _cubic_powers(a):
    """(1, a, a^2, a^3) (..., 4) of a (...)."""
    a2 = a * a
    return np.stack([np.ones_like(a), a, a2, a2 * a], axis=-1)


@dataclass(frozen=True)
class BinMeans:
    """Expected counts per mW/sr h (points, bins, 4 annuli) and, with the Jacobian, d ln h / d
    (ln T, ln v, ozone ppb, ln visibility) (points, bins, 4 annuli, 4)."""

    h: np.ndarray
    d_log_h: np.ndarray | None = None


class ContinuousStreamModel:
    """ln g of the four annuli on the atmosphere grid at one AOA, and bin means anywhere in the box."""

    def __init__(self, azimuth_deg: float = 0.0, elevation_deg: float = 0.0, n_pixels: int = 128,
                 altitude_m: float = c.THESIS_ALTITUDE_M, grid: Grid = Grid()):
        from tti_core.physics.imager import Imager
        from tti_core.streams.signal_model import SignalModel

        check_int("n_pixels", n_pixels, 8, 4096)
        self.aoa_deg = (float(azimuth_deg), float(elevation_deg))
        self.altitude_m = float(altitude_m)
        self.grid = grid
        self.t_nodes = ozone_coordinate(grid.ozone_ppb())
        self.s_nodes = grid.log_visibility()
        self.h_t, self.h_s = float(self.t_nodes[1] - self.t_nodes[0]), float(self.s_nodes[1] - self.s_nodes[0])
        self.u0 = math.log(RANGE_SPAN_M[0])
        self.n_u = int(math.ceil(math.log(RANGE_SPAN_M[1] / RANGE_SPAN_M[0]) / LOG_RANGE_STEP)) + 1
        u = self.u0 + LOG_RANGE_STEP * np.arange(self.n_u)
        base = SignalModel(Atmosphere(40.0, 23.0, ARENAS[0], self.altitude_m), math.radians(azimuth_deg),
                           math.radians(elevation_deg), ring_radii_deg=ANNULUS_RADII_DEG,
                           imager=Imager(n_pixels=n_pixels, frame_period_s=0.01), n_pixels=n_pixels)
        tables = iter(grid_tables(self.altitude_m, grid))
        log_g = np.empty((len(ARENAS), self.t_nodes.size, self.s_nodes.size, self.n_u, 4))
        for a in range(len(ARENAS)):
            for i in range(self.t_nodes.size):
                for j in range(self.s_nodes.size):
                    log_g[a, i, j] = np.log(base.with_table(next(tables)).ring_rates(np.exp(u)) * np.exp(u)[:, None])
        d_t = CubicSpline(self.t_nodes, log_g, axis=1).derivative()(self.t_nodes)
        d_s = CubicSpline(self.s_nodes, log_g, axis=2).derivative()(self.s_nodes)
        d_ts = CubicSpline(self.s_nodes, d_t, axis=2).derivative()(self.s_nodes)
        # (arena, t node, s node, u node, quantity: f, h_t f_t, h_s f_s, h_t h_s f_ts, annulus): a
        # corner's run of u nodes is one contiguous block, which _log_g gathers with one take
        self.nodes = np.ascontiguousarray(np.stack([log_g, self.h_t * d_t, self.h_s * d_s,
                                                    self.h_t * self.h_s * d_ts], axis=4))
        self._node_rows = self.nodes.reshape(-1, 16)
        gauss_x, gauss_w = np.polynomial.legendre.leggauss(GAUSS_NODES)
        self._gauss = (0.5 * (gauss_x + 1.0), 0.5 * gauss_w)

    @property
    def nbytes(self) -> int:
        return int(self.nodes.nbytes)

    def bin_means(self, arena, ozone_ppb, log_visibility, log_tti, log_velocity, edges_before_end_s,
                  jacobian: bool = False) -> BinMeans:
        """Bin means of points (arena index, ozone, ln V, ln T, ln v arrays, broadcast to (points,))
        for bins between edges_before_end_s (s before the window's end, decreasing: the first bin is
        the earliest), inside the prior box and the table's range span."""
        arena, o, s, x, y = (np.atleast_1d(a) for a in np.broadcast_arrays(arena, ozone_ppb, log_visibility, log_tti,
                                                                          log_velocity))
        edges = np.asarray(edges_before_end_s, dtype=float)
        if jacobian and arena.size > JACOBIAN_CHUNK:  # each point's means are its own: blocks give the same numbers
            parts = [self.bin_means(*(a[k:k + JACOBIAN_CHUNK] for a in (arena, o, s, x, y)), edges, jacobian=True)
                     for k in range(0, arena.size, JACOBIAN_CHUNK)]
            return BinMeans(np.concatenate([b.h for b in parts]), np.concatenate([b.d_log_h for b in parts]))
        # ln R at the bin edges (points, edges) and at each bin's Gauss points (points, bins, gauss):
        # bin b runs from edge b (earlier, farther) to edge b + 1 (later, nearer); h = 1/v integral g du
        tti = np.exp(x)
        later = tti[:, None] + edges[None, :]
        u_edges = y[:, None] + np.log(later)
        far, near = u_edges[:, :-1], u_edges[:, 1:]
        width = far - near
        nodes, gauss_w = self._gauss
        u_gauss = near[..., None] + width[..., None] * nodes
        f, f_t, f_s, f_u = self._log_g(arena, ozone_coordinate(o), s, u_gauss.reshape(u_gauss.shape[0], -1), jacobian)
        g = np.exp(f).reshape(u_gauss.shape + (4,))  # (points, bins, gauss, annulus)
        v = np.exp(y)
        weight = (width[..., None] * gauss_w)[..., None, :] / v[:, None, None, None]  # (points, bins, 1, gauss)
        if not jacobian:
            return BinMeans((weight @ g)[..., 0, :])
        # d u_gauss / d ln T: the limits' d u = T / (T + edge) d ln T, moved to each Gauss point
        du_far, du_near = (tti[:, None] / later)[:, :-1], (tti[:, None] / later)[:, 1:]
        du_x = du_near[..., None] + (du_far - du_near)[..., None] * nodes
        d_width_x = (du_far - du_near) / np.maximum(width, 1e-300)  # d ln width / d ln T
        f_u, f_t, f_s = (a.reshape(g.shape) for a in (f_u, f_t, f_s))
        g_u = g * f_u
        # the bin integrals of g and of g times each slope, in one product: (points, bins, 5, annulus)
        sums = (weight @ np.concatenate([g, g_u * du_x[..., None], g_u, g * f_t, g * f_s], axis=-1))
        sums = sums.reshape(g.shape[:2] + (5, 4))
        h = sums[..., 0, :]
        d_x = sums[..., 1, :] + h * d_width_x[..., None]
        d_y = sums[..., 2, :] - h  # every u moves with ln v; 1/v
        d_o = sums[..., 3, :] / (OZONE_SCALE_PPB + o)[:, None, None]
        d_log_h = np.stack([d_x, d_y, d_o, sums[..., 4, :]], axis=-1) / np.maximum(h, 1e-300)[..., None]
        return BinMeans(h, d_log_h)

    def _log_g(self, arena, t, s, u, jacobian: bool):
        """ln g (points, k, 4) at ln R = u (points, k) for atmospheres (arena, t, s) (points,), and
        with jacobian its slopes in t, s and u (else None)."""
        t_pos = np.clip((t - self.t_nodes[0]) / self.h_t, 0.0, self.t_nodes.size - 1)
        s_pos = np.clip((s - self.s_nodes[0]) / self.h_s, 0.0, self.s_nodes.size - 1)
        i = np.minimum(t_pos.astype(np.int64), self.t_nodes.size - 2)
        j = np.minimum(s_pos.astype(np.int64), self.s_nodes.size - 2)
        # Hermite values and slopes in t and s (points, 2 axes, 8), each (corner, value / slope) as 2 x 2
        basis = (_cubic_powers(np.stack([t_pos - i, s_pos - j], axis=1)) @ HERMITE).reshape(-1, 2, 2, 2, 2)
        values, slopes = basis[:, :, 0], basis[:, :, 1]
        if jacobian:  # the products for the value, d / d t and d / d s
            bt = np.stack([values[:, 0], slopes[:, 0] / self.h_t, values[:, 0]], axis=1)
            bs = np.stack([values[:, 1], values[:, 1], slopes[:, 1] / self.h_s], axis=1)
        else:
            bt, bs = values[:, :1], values[:, 1:]
        # weight of (corner t, corner s, quantity kt + 2 ks) with kt, ks = 0 for a value, 1 for a slope
        weights = (bt[:, :, :, None, None, :] * bs[:, :, None, :, :, None]).reshape(t.size, -1, 16)
        pos = (u - self.u0) / LOG_RANGE_STEP
        if pos.min() < 1 or pos.max() > self.n_u - 2:
            raise ValueError(f"ranges outside the continuous model's span {RANGE_SPAN_M} m")
        # each point's own run of u nodes (its window's ranges), all runs as long as the longest,
        # of its four corners (t, s), (t, s + 1), (t + 1, s), (t + 1, s + 1)
        m0 = np.floor(pos.min(axis=1)).astype(np.int64) - 1
        m_count = int((np.floor(pos.max(axis=1)).astype(np.int64) - m0).max()) + 3
        n_s = self.s_nodes.size
        corners = ((arena * self.t_nodes.size + i) * n_s + j)[:, None] + np.array([0, 1, n_s, n_s + 1])
        rows = np.minimum((corners * self.n_u + m0[:, None])[:, None, :] + np.arange(m_count)[:, None],
                          ((corners + 1) * self.n_u - 1)[:, None, :])  # (points, u, corner)
        # (points, u, corners x quantity, annulus) weighed: (points, u, value / d t / d s, annulus)
        n_q = weights.shape[1]
        at_nodes = weights[:, None] @ self._node_rows.take(rows, axis=0).reshape(t.shape + (m_count, 16, 4))
        k = np.floor(pos).astype(np.int64)
        flat = at_nodes.reshape(t.size * m_count, n_q * 4)
        index = (np.arange(t.size) * m_count)[:, None, None] + (k - m0[:, None] - 1)[..., None] + np.arange(4)
        lagrange = (_cubic_powers(pos - k) @ LAGRANGE).reshape(u.shape + (2, 4))
        if not jacobian:
            return (lagrange[..., :1, :] @ flat.take(index, axis=0))[..., 0, :4], None, None, None
        # (points, k, value / d u, q, annulus)
        out = (lagrange @ flat.take(index, axis=0)).reshape(u.shape + (2, n_q, 4))
        return out[..., 0, 0, :], out[..., 0, 1, :], out[..., 0, 2, :], out[..., 1, 0, :] / LOG_RANGE_STEP


#: AOA cells of the continuous model (deg): a model serves the AOAs within half a step of its
#: centre (bench/fusion_aoa_probe.py: 2.5 deg off costs no calibration).
AOA_STEP_DEG = 2.0


def aoa_cell(azimuth_deg: float, elevation_deg: float, step_deg: float = AOA_STEP_DEG) -> tuple[float, float]:
    """The centre (deg) of the AOA cell holding (azimuth, elevation): the nearest grid point."""
    return (float(round(azimuth_deg / step_deg) * step_deg), float(round(elevation_deg / step_deg) * step_deg))


def grid_atmospheres(altitude_m: float, grid: Grid) -> list[Atmosphere]:
    """The grid's atmospheres in the model's order: arena, then ozone, then ln visibility."""
    return [Atmosphere(float(o), math.exp(s), arena, altitude_m)
            for arena in ARENAS for o in grid.ozone_ppb() for s in grid.log_visibility()]


@lru_cache(maxsize=2)
def grid_tables(altitude_m: float, grid: Grid) -> list:
    """The scattering tables of the grid's atmospheres (AOA-independent: every AOA's model projects
    them), cached in this process and on disk ($TTI_CACHE_DIR, else ~/.cache/tti_core), keyed by
    the physics hash: about 4 ms an atmosphere to derive, 4 s for the default grid."""
    from tti_core.physics.scattering_tables import ScatterTable, derive_table, physics_hash

    atmospheres = grid_atmospheres(altitude_m, grid)
    key = hashlib.sha256(repr((physics_hash(), altitude_m, grid)).encode()).hexdigest()[:16]
    root = os.environ.get("TTI_CACHE_DIR")
    path = (Path(root) if root else Path.home() / ".cache" / "tti_core") / f"continuous_grid_{key}.npz"
    try:
        with np.load(path) as data:
            arrays = {name: data[name] for name in data.files}  # each read once: an npz member decompresses per access
        ratio = arrays["ratio"].astype(float)
        return [ScatterTable(atm, arrays["range_m"][k], arrays["psi_edges_rad"], ratio[k], arrays["extinction_per_m"][k],
                             arrays["weights"][k]) for k, atm in enumerate(atmospheres)]
    except (OSError, KeyError, ValueError, IndexError):
        pass  # missing, partial or from other code: derived again below
    # the ratios as the file keeps them (float32), so that a fresh and a cached model are one model
    tables = [replace(t, ratio=t.ratio.astype(np.float32).astype(float)) for t in map(derive_table, atmospheres)]
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(partial, range_m=np.stack([t.range_m for t in tables]), psi_edges_rad=tables[0].psi_edges_rad,
             ratio=np.stack([t.ratio for t in tables]).astype(np.float32),
             extinction_per_m=np.stack([t.extinction_per_m for t in tables]),
             weights=np.stack([t.normalised_weights for t in tables]))
    os.replace(partial, path)  # atomic: a reader never sees half a file
    return tables


@lru_cache(maxsize=4)
def continuous_stream_model(azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
                            altitude_m: float = c.THESIS_ALTITUDE_M) -> ContinuousStreamModel:
    """The model of one AOA (deg) and platform altitude, built once per process (a few seconds)."""
    check_range("altitude_m", altitude_m, 0.0, c.USSA_TROPOPAUSE_M, "m")
    return ContinuousStreamModel(float(azimuth_deg), float(elevation_deg), altitude_m=float(altitude_m))
