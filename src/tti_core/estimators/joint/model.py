"""Exact bin means of the four disjoint annuli A, B, C, D for any (atmosphere, TTI, velocity).

The joint estimator (poisson.py) splits the pixels around the AOA into disjoint annuli
A = [0, 2.5), B = [2.5, 10), C = [10, 14), D = [14, 45) deg: the rho window is A + B, ring 1
is A, ring 2 is B + C and ring 3 is D. A SignalModel with ring_radii_deg = (2.5, 10, 14, 45)
gives their instantaneous rates r_X(R) (counts/s per mW/sr).

Time warp (estimation-notes 3.2). At constant closing velocity v the range is R(t) = v (T - t)
(t from the end of the window), so the expected counts of annulus X over a bin [t0, t1] are

    mu_X = J / v * integral_{R(t1)}^{R(t0)} r_X(R) dR = J / v * (G_X(ln R(t1)) - G_X(ln R(t0)))

with G_X(u) = integral_u^{u_max} r_X(e^w) e^w dw tabulated once per atmosphere on a fine ln R
grid (Simpson on the node intervals, accumulated from the far end so that no difference of
two large numbers loses precision) and interpolated by cubic Hermite (values and exact slopes
-r_X R at the nodes). A bin is then 21 table look-ups per annulus, for any (T, v): no frame
quadrature, no grid in range or velocity.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np

from tti_core.estimators.likelihood import P_FLOOR
from tti_core.streams.annuli import ANNULUS_RADII_DEG, MODES, mode_cells
from tti_core.validation import check_int, check_positive, check_range

#: ln R node spacing of the G tables: Hermite error ~ (h^4 / 384) |G''''|, below 1e-9 relative.
LOG_RANGE_STEP = 0.004
#: Range span of the G tables (m): the physics tables' span (scattering_tables TABLE_RANGE_*).
TABLE_RANGE_M = (50.0, 10_000.0)


class AnnulusTables:
    """Per atmosphere, G_X(ln R) and its slope for the annuli X = A, B, C, D on a uniform ln R grid.

    labels: one name per atmosphere (the preset numbers for the canonical 27).
    """

    def __init__(self, rate_fn: Callable[[int, np.ndarray], np.ndarray], labels: Sequence[int],
                 range_span_m=TABLE_RANGE_M, log_step: float = LOG_RANGE_STEP):
        """rate_fn(k, range_m) -> (..., 4) counts/s per mW/sr of atmosphere position k."""
        low = check_positive("range_span_m[0]", range_span_m[0], "m")
        high = check_range("range_span_m[1]", range_span_m[1], low, unit="m", low_inclusive=False)
        self.log_step = check_positive("log_step", log_step, high=0.1)
        self.labels = np.asarray(labels, dtype=np.int16)
        n = int(np.floor(np.log(high / low) / self.log_step * (1 - 1e-12))) + 1
        self.u0 = float(np.log(low))
        self.u_max = self.u0 + (n - 1) * self.log_step
        u = self.u0 + self.log_step * np.arange(n)
        mid = u[:-1] + 0.5 * self.log_step
        g_nodes, g_mid = [], []
        for k in range(self.labels.size):  # r R = d(integral r dR) / d ln R
            g_nodes.append(rate_fn(k, np.exp(u)) * np.exp(u)[:, None])
            g_mid.append(rate_fn(k, np.exp(mid)) * np.exp(mid)[:, None])
        g, gm = np.stack(g_nodes), np.stack(g_mid)  # (atm, nodes, 4), (atm, nodes - 1, 4)
        if not (np.isfinite(g).all() and (g >= 0).all()):
            raise ValueError("annulus rates must be finite and >= 0 over the table's range span")
        pieces = self.log_step / 6.0 * (g[:, :-1] + 4.0 * gm + g[:, 1:])  # Simpson per interval
        G = np.zeros_like(g)
        G[:, :-1] = np.cumsum(pieces[:, ::-1], axis=1)[:, ::-1]
        d = -self.log_step * g  # h dG/du at the nodes
        # cubic Hermite per node interval in Horner form: G(i + s) = c0 + s (c1 + s (c2 + s c3))
        dG = G[:, 1:] - G[:, :-1]
        coeffs = np.stack([G[:, :-1], d[:, :-1], 3.0 * dG - 2.0 * d[:, :-1] - d[:, 1:],
                           -2.0 * dG + d[:, :-1] + d[:, 1:]], axis=2)  # (atm, intervals, 4 coeffs, 4 annuli)
        self.n_intervals = coeffs.shape[1]
        self.coeffs = coeffs.reshape(-1, 4, 4)

    @property
    def n_atmospheres(self) -> int:
        return int(self.labels.size)

    def cumulative(self, atm: np.ndarray, log_range: np.ndarray) -> np.ndarray:
        """G (..., 4) at ln R = log_range for atmosphere positions atm (broadcast), Hermite."""
        pos = (np.asarray(log_range) - self.u0) / self.log_step
        if pos.size and (pos.min() < 0 or pos.max() > self.n_intervals):
            raise ValueError(f"ranges outside the annulus tables' span {np.exp(self.u0):g}.."
                             f"{np.exp(self.u_max):g} m")
        i = np.minimum(pos.astype(np.int64), self.n_intervals - 1)
        s = pos - i
        powers = np.stack([np.ones_like(s), s, s * s, s * s * s], axis=-1)
        c = np.take(self.coeffs, atm * self.n_intervals + i, axis=0)  # (..., 4 coeffs, 4 annuli)
        return np.einsum("...k,...ka->...a", powers, c)

    def bin_means(self, atm, tti_s, velocity_mps, edges_before_end_s) -> np.ndarray:
        """Expected counts per mW/sr (..., n_bins, 4) of bins between the edges (s before the
        window's end, decreasing: the first bin is the earliest), at TTI tti_s from the end."""
        atm, tti, v = np.broadcast_arrays(np.asarray(atm), np.asarray(tti_s, float), np.asarray(velocity_mps, float))
        log_r = np.log(v[..., None] * (tti[..., None] + np.asarray(edges_before_end_s)))
        G = self.cumulative(atm[..., None], log_r)  # (..., edges, 4), G decreasing in range
        return (G[..., 1:, :] - G[..., :-1, :]) / v[..., None, None]


def check_no_background(models) -> None:
    """The joint likelihood marginalizes the intensity in closed form: no background allowed."""
    for m in models:
        if np.any(m.ring_background_rates != 0):
            raise ValueError("the joint estimator's signal models must have no background (dark or scene "
                             f"counts); got ring background rates {m.ring_background_rates} counts/s")


def tables_from_models(models, labels: Sequence[int], range_span_m=TABLE_RANGE_M) -> AnnulusTables:
    """AnnulusTables of SignalModels built with ring_radii_deg = ANNULUS_RADII_DEG."""
    for m in models:
        radii = tuple(float(r) for r in m.geometry.radii_deg)
        if radii != ANNULUS_RADII_DEG:
            raise ValueError(f"signal model ring radii {radii} must be the annuli {ANNULUS_RADII_DEG} deg")
    check_no_background(models)
    return AnnulusTables(lambda k, r: models[k].ring_rates(r), labels, range_span_m)


@lru_cache(maxsize=8)
def atmosphere_tables(atmospheres: tuple, azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
                      labels: tuple | None = None, n_pixels: int = 128) -> AnnulusTables:
    """The annulus tables of atmospheres (Atmosphere objects) seen at one AOA (deg), cached;
    labels default to 1, 2, ... (about 0.1 s an atmosphere)."""
    from tti_core.physics.imager import Imager
    from tti_core.streams.signal_model import SignalModel

    check_int("n_pixels", n_pixels, 8, 4096)
    imager = Imager(n_pixels=n_pixels, frame_period_s=0.01)
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    models = [SignalModel(a, az, el, ring_radii_deg=ANNULUS_RADII_DEG, imager=imager, n_pixels=n_pixels)
              for a in atmospheres]
    return tables_from_models(models, labels or range(1, len(atmospheres) + 1))


def preset_tables(azimuth_deg: float = 0.0, elevation_deg: float = 0.0) -> AnnulusTables:
    """The annulus tables of the 27 thesis atmospheres (table 3.1), labelled by their numbers."""
    from tti_core.physics.atmosphere import N_PRESETS, preset

    numbers = tuple(range(1, N_PRESETS + 1))
    return atmosphere_tables(tuple(preset(n) for n in numbers), azimuth_deg, elevation_deg, numbers)


CHUNK = 4096  # templates are built this many points at a time


class JointModel:
    """The annulus tables with the window layout, the prior box and the coarse (ln T, ln v) lattice.

    The lattice is where the joint posterior is first scored: per atmosphere, ln T and ln v on
    steps (log_tti_step, log_velocity_step) from the box corner (ln(R_min / v_max), ln v_min),
    the points inside the box R_min <= T v <= R_max, v_min <= v <= v_max.
    """

    def __init__(self, tables: AnnulusTables, n_bins: int = 20, bin_s: float = 0.1,
                 range_bounds_m=(100.0, 4500.0), velocity_bounds_mps=(200.0, 1100.0),
                 log_tti_step: float = 0.05, log_velocity_step: float = 0.1):
        self.tables = tables
        self.n_bins = check_int("n_bins", n_bins, 3, 10_000)
        self.bin_s = check_positive("bin_s", bin_s, "s")
        r_lo = check_positive("range_bounds_m[0]", range_bounds_m[0], "m")
        r_hi = check_range("range_bounds_m[1]", range_bounds_m[1], r_lo, unit="m", low_inclusive=False)
        v_lo = check_positive("velocity_bounds_mps[0]", velocity_bounds_mps[0], "m/s")
        v_hi = check_range("velocity_bounds_mps[1]", velocity_bounds_mps[1], v_lo, unit="m/s", low_inclusive=False)
        self.range_bounds_m, self.velocity_bounds_mps = (r_lo, r_hi), (v_lo, v_hi)
        self.edges_s = self.bin_s * np.arange(self.n_bins, -1, -1, dtype=float)
        self.steps = (check_positive("log_tti_step", log_tti_step, high=1.0),
                      check_positive("log_velocity_step", log_velocity_step, high=1.0))
        self.log_range_bounds = (float(np.log(r_lo)), float(np.log(r_hi)))
        self.log_velocity_bounds = (float(np.log(v_lo)), float(np.log(v_hi)))
        self.origin = (float(np.log(r_lo / v_hi)), float(np.log(v_lo)))
        self._coarse: dict[str, tuple] = {}

    def templates(self, mode: str, atm, log_tti, log_velocity) -> np.ndarray:
        """Expected counts per mW/sr (points, n_bins * cells) of a data mode at (ln T, ln v)."""
        out = []
        for s in range(0, np.size(atm), CHUNK):
            sl = slice(s, s + CHUNK)
            bins = self.tables.bin_means(atm[sl], np.exp(log_tti[sl]), np.exp(log_velocity[sl]), self.edges_s)
            out.append(mode_cells(bins, mode))
        return np.concatenate(out) if out else np.zeros((0, self.n_bins * MODES[mode].shape[1]))

    def in_box(self, log_tti, log_velocity) -> np.ndarray:
        """Whether (ln T, ln v) lies in the prior box (to float rounding)."""
        eps = 1e-9
        log_range = log_tti + log_velocity
        return ((log_range >= self.log_range_bounds[0] - eps) & (log_range <= self.log_range_bounds[1] + eps)
                & (log_velocity >= self.log_velocity_bounds[0] - eps)
                & (log_velocity <= self.log_velocity_bounds[1] + eps))

    def clip_to_box(self, log_tti, log_velocity) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point of the box along ln T at the velocity clipped into its bounds."""
        y = np.clip(log_velocity, *self.log_velocity_bounds)
        x = np.clip(log_tti + y, *self.log_range_bounds) - y
        return x, y

    def coarse(self, mode: str):
        """(atm, ln T, ln v, log p float32, max |log p| per cell, ln sum h per point) of the coarse
        lattice (built on first use)."""
        if mode not in self._coarse:
            nx = int(np.ceil((self.log_range_bounds[1] - self.log_velocity_bounds[0] - self.origin[0])
                             / self.steps[0])) + 1
            ny = int(np.ceil((self.log_velocity_bounds[1] - self.origin[1]) / self.steps[1] - 1e-9)) + 1
            x, y = np.meshgrid(self.origin[0] + self.steps[0] * np.arange(nx),
                               self.origin[1] + self.steps[1] * np.arange(ny), indexing="ij")
            inside = self.in_box(x.ravel(), y.ravel())
            k = self.tables.n_atmospheres
            x, y = np.tile(x.ravel()[inside], k), np.tile(y.ravel()[inside], k)
            atm = np.repeat(np.arange(k), inside.sum())
            h = self.templates(mode, atm, x, y)
            total = h.sum(axis=1)
            log_p = np.log(np.maximum(h / total[:, None], P_FLOOR)).astype(np.float32)
            self._coarse[mode] = (atm, x, y, log_p, np.abs(log_p).max(axis=0).astype(float), np.log(total))
        return self._coarse[mode]


MODELS_KEPT = 8  # default_model's cache: about 18 MB a model with its coarse lattice, the least recently used goes


def default_model(azimuth_deg: float = 0.0, elevation_deg: float = 0.0) -> JointModel:
    """The joint model of the 27 thesis atmospheres at one AOA (deg), built once (about a second)
    and kept among the MODELS_KEPT most recently used."""
    return _model_at(float(azimuth_deg), float(elevation_deg))


@lru_cache(maxsize=MODELS_KEPT)
def _model_at(azimuth_deg: float, elevation_deg: float) -> JointModel:
    return JointModel(preset_tables(azimuth_deg, elevation_deg))
