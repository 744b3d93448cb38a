"""Scattering tables: the shipped Monte Carlo kernel library and per-atmosphere band tables.

Two products (docs/design.md 4; notes 5.7):
- the kernel (data/scattering_kernel.npz): dimensionless next-event tallies (mc_transport) for each
  aerosol asymmetry g of the arenas and Rayleigh fractions f_R in RAYLEIGH_FRACTIONS. One run serves
  every absorption level through path-length reweighting: the run's (w, w Delta) tallies in fine
  Delta bins are reweighted, sum w exp(-a <Delta>), at the ABSORPTION_NODES values of
  a = k_abs / k_s, and the file keeps these per (a node, tau, psi) (smaller, and as exact, as the
  Delta bins themselves); between nodes log(sum) is a cubic spline in a (it is smooth and convex:
  a cumulant generating function).
- a ScatterTable per atmosphere: the band-weighted scattered flux per psi annulus relative to the
  band-weighted direct irradiance, Q(psi; R), on log range nodes. table_for() derives it from the
  kernel for any atmosphere (a and f_R by cubic splines over the nodes, tau by log-log
  interpolation, then the spectral sum); `tti-tables presets` ships the 27 thesis presets
  (data/preset_tables.npz).

Command line: `tti-tables generate [--packets N --seed S --jobs J]`, `tti-tables presets`,
`tti-tables info`.
"""
from __future__ import annotations

import argparse
import hashlib
import io
import json
import sys
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from tti_core import __version__
from tti_core.validation import check_range

from . import constants, diffusion_tail
from . import mc_transport as mc
from .atmosphere import N_PRESETS, Atmosphere, preset

DATA_DIR = Path(__file__).resolve().parent / "data"
KERNEL_PATH = DATA_DIR / "scattering_kernel.npz"
PRESETS_PATH = DATA_DIR / "preset_tables.npz"
KERNEL_FORMAT = 3
DEFAULT_SEED = 1996  # the thesis year [design]
DEFAULT_PACKETS = 230_000
RAYLEIGH_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: a = k_abs / k_s at which the kernel keeps the reweighted tallies: 0, then x sqrt(2) steps to 72
#: (the accepted atmospheres reach a of about 35: ozone 300 ppb in the clearest air).
ABSORPTION_NODES = np.concatenate([[0.0, 0.01, 0.02, 0.05], 0.1 * np.sqrt(2.0) ** np.arange(0, 20)])
ASYMMETRIES = tuple(sorted({m["g"] for m in constants.AEROSOL_MODELS.values()}))
#: Look-angle regions [deg] whose fluxes the kernel also keeps errors for: the sensor's rings (docs/design.md 5.1)
#: and the rest of the sphere. A bin belongs to the region holding its centre.
REGION_EDGES_DEG = (0.0, 2.5, 14.0, 45.0, 180.0)
TABLE_RANGE_MIN_M = 50.0
TABLE_RANGE_MAX_M = 10_000.0
TABLE_RANGE_NODES = 96


def kernel_media(asymmetries=ASYMMETRIES, rayleigh_fractions=RAYLEIGH_FRACTIONS) -> list[mc.PhaseMixture]:
    """Kernel configurations: every g with every f_R < 1, and one pure-Rayleigh medium (g unused)."""
    media = [mc.PhaseMixture(f, g, constants.RAYLEIGH_GAMMA) for g in asymmetries for f in rayleigh_fractions if f < 1]
    if 1.0 in rayleigh_fractions:
        media.append(mc.PhaseMixture(1.0, 0.0, constants.RAYLEIGH_GAMMA))
    return media


# --- deterministic .npz ----------------------------------------------------------------------


def content_sha256(arrays: dict) -> str:
    """SHA-256 over names, dtypes, shapes and bytes of arrays (sorted by name)."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


def write_npz(path: Path, arrays: dict) -> str:
    """np.savez_compressed-compatible file with fixed zip timestamps (same arrays -> same bytes).

    Adds a 'content_sha256' entry (content_sha256 of the other arrays) and returns it.
    """
    digest = content_sha256(arrays)
    entries = dict(arrays, content_sha256=np.array(digest))
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=9) as archive:
        for name, value in entries.items():
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asanyarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, buffer.getvalue())
    return digest


def read_npz(path: Path) -> dict:
    """All arrays of an .npz written by write_npz, checking its content hash."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    stored = str(arrays.pop("content_sha256"))
    if content_sha256(arrays) != stored:
        raise ValueError(f"{path} is corrupt: its content hash does not match")
    arrays["content_sha256"] = stored
    return arrays


# --- the kernel library ----------------------------------------------------------------------


def region_masks(psi_edges_rad) -> np.ndarray:
    """(regions, psi bins) membership of REGION_EDGES_DEG by bin centre (geometric mean of the edges)."""
    edges = np.asarray(psi_edges_rad, dtype=float)
    centres = np.degrees(np.sqrt(edges[1:] * np.maximum(edges[:-1], edges[1] * 1e-3)))
    bounds = np.array(REGION_EDGES_DEG)
    return np.stack([(centres >= lo) & ((centres < hi) | (hi == bounds[-1])) for lo, hi in zip(bounds[:-1], bounds[1:])])


def _region_stderr(run: mc.TransportTallies) -> np.ndarray:
    """(a, tau, region) batch-means errors of the region fluxes (bins in a region are correlated)."""
    masks = region_masks(run.grid.psi_edges_rad)
    regions = np.einsum("batp,rp->batr", run.flux_batches, masks.astype(float))
    return mc.batch_stderr(regions)


def _run_one(args):
    medium, n_packets, seed, grid = args
    return mc.run_transport(medium, n_packets, seed, grid=grid, analytic_first_order=True)


def generate_kernel(n_packets: int = DEFAULT_PACKETS, seed: int = DEFAULT_SEED, jobs: int = 1,
                    media: list[mc.PhaseMixture] | None = None, grid: mc.TallyGrid | None = None,
                    progress: bool = False) -> dict:
    """Run the kernel Monte Carlo for every medium and return the arrays of a kernel file.

    All media use the same seed (common random numbers: the noise is correlated across f_R nodes,
    which keeps the f_R interpolation smooth); jobs worker processes run media in parallel. The first
    order is the exact single-scattering integral (mc_transport.run_transport analytic_first_order);
    first_order_flux keeps it at the error absorption ratios, so that tests can look at the Monte
    Carlo part alone.
    """
    media = media or kernel_media()
    grid = grid or mc.default_grid()
    tasks = [(m, n_packets, seed, grid) for m in media]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = list(_progress(pool.map(_run_one, tasks), len(tasks), progress))
    else:
        results = list(_progress(map(_run_one, tasks), len(tasks), progress))
    laplace = np.stack([mc.excess_path_transform(r.weight, r.weight_delta, ABSORPTION_NODES) for r in results])
    net = [r.net_flux() for r in results]
    return {
        "format": np.array(KERNEL_FORMAT), "code_version": np.array(__version__),
        "seed": np.array(seed), "n_packets": np.array(n_packets),
        "n_batches": np.array(results[0].flux_batches.shape[0]),
        "tau": grid.tau, "psi_edges_rad": grid.psi_edges_rad, "delta_edges": grid.delta_edges,
        "rayleigh_fraction": np.array([m.rayleigh_fraction for m in media]),
        "asymmetry": np.array([m.asymmetry for m in media]),
        "gamma": np.array(constants.RAYLEIGH_GAMMA),
        "absorption_nodes": ABSORPTION_NODES, "excess_path_transform": laplace.astype(np.float32),
        "error_absorption_ratios": np.array(mc.ERROR_ABSORPTION_RATIOS),
        "flux_stderr": np.stack([[r.flux_stderr(a) for a in mc.ERROR_ABSORPTION_RATIOS] for r in results]).astype(np.float32),
        "region_edges_deg": np.array(REGION_EDGES_DEG),
        "region_flux_stderr": np.stack([_region_stderr(r) for r in results]).astype(np.float32),
        "first_order_flux": np.stack([[r.flux(a, order1=True) for a in mc.ERROR_ABSORPTION_RATIOS]
                                      for r in results]).astype(np.float32),
        "diffusion_tail_share": np.array([r.tail_share for r in results], dtype=np.float32),
        "net_flux": np.array([n[0] for n in net], dtype=np.float32),
        "net_flux_stderr": np.array([n[1] for n in net], dtype=np.float32),
        "mc_settings": np.array(json.dumps({
            "estimator": "shell-averaged next event", "shell_mix": mc.SHELL_MIX,
            "shell_theta_min_rad": mc.SHELL_THETA_MIN_RAD, "shell_reach_mfp": mc.SHELL_REACH_MFP,
            "path_cut_transport_mfp": mc.PATH_CUT_TRANSPORT_MFP, "path_cut_min_mfp": mc.PATH_CUT_MIN_MFP,
            "radius_margin_mfp": mc.RADIUS_MARGIN_MFP, "exit_bins_mfp": [mc.EXIT_RADIUS_BIN_MFP, mc.EXIT_PATH_BIN_MFP],
            "diffusion_tail": "M1 closure", "max_mean_cosine": diffusion_tail.MAX_MEAN_COSINE,
            "first_order": "exact single-scattering integral"})),
    }


def _progress(iterable, total: int, show: bool):
    if not show:
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc="kernel media", unit="medium")


@lru_cache(maxsize=16)
def _unit_spline(nodes: tuple[float, ...]) -> CubicSpline:
    """The cubic spline through the unit vectors at nodes: evaluated at x, its weights on the nodes
    (built once per node set: building it was a fifth of a table's derivation)."""
    return CubicSpline(np.array(nodes), np.eye(len(nodes)))


@dataclass(frozen=True)
class KernelLibrary:
    """The loaded kernel: grid, media, and log sum w exp(-a <Delta>) per (medium, a node, tau, psi)."""

    tau: np.ndarray
    psi_edges_rad: np.ndarray
    rayleigh_fraction: np.ndarray
    asymmetry: np.ndarray
    absorption_nodes: np.ndarray
    log_transform: np.ndarray
    flux_stderr: np.ndarray
    error_absorption_ratios: np.ndarray
    content_sha256: str
    metadata: dict

    @classmethod
    def from_arrays(cls, arrays: dict) -> "KernelLibrary":
        meta = {k: arrays[k].item() for k in ("format", "code_version", "seed", "n_packets", "n_batches", "mc_settings")}
        transform = arrays["excess_path_transform"].astype(float)
        return cls(tau=arrays["tau"], psi_edges_rad=arrays["psi_edges_rad"],
                   rayleigh_fraction=arrays["rayleigh_fraction"], asymmetry=arrays["asymmetry"],
                   absorption_nodes=arrays["absorption_nodes"], log_transform=np.log(np.maximum(transform, 1e-300)),
                   flux_stderr=arrays["flux_stderr"].astype(float),
                   error_absorption_ratios=arrays["error_absorption_ratios"],
                   content_sha256=str(arrays["content_sha256"]), metadata=meta)

    def _nodes(self, asymmetry: float) -> np.ndarray:
        """Indices of the media on the f_R axis for an asymmetry g (pure Rayleigh included)."""
        fixed_g = np.isclose(self.asymmetry, asymmetry) & (self.rayleigh_fraction < 1)
        if not fixed_g.any():
            listed = ", ".join(f"{g:g}" for g in np.unique(self.asymmetry[self.rayleigh_fraction < 1]))
            raise ValueError(f"asymmetry = {asymmetry:g} is not in the kernel: choose one of {listed}")
        idx = np.flatnonzero(fixed_g | (self.rayleigh_fraction >= 1))
        return idx[np.argsort(self.rayleigh_fraction[idx])]

    def mixture_weights(self, asymmetry: float, rayleigh_fraction) -> tuple[np.ndarray, np.ndarray]:
        """(media indices, cubic-spline weights (n, nodes)) that interpolate tallies to f_R values."""
        idx = self._nodes(asymmetry)
        f_r = np.atleast_1d(np.asarray(rayleigh_fraction, dtype=float))
        for extreme in (f_r.min(), f_r.max()):
            check_range("rayleigh_fraction", extreme, 0.0, 1.0)
        if idx.size == 1:  # a reduced kernel with one medium per g: no f_R dependence to interpolate
            return idx, np.ones((f_r.size, 1))
        return idx, _unit_spline(tuple(self.rayleigh_fraction[idx]))(f_r)

    def absorption_weights(self, absorption_ratio) -> np.ndarray:
        """(n, nodes) cubic-spline weights that interpolate log transforms to a values."""
        a = np.atleast_1d(np.asarray(absorption_ratio, dtype=float))
        for extreme in (a.min(), a.max()):
            check_range("absorption_ratio", extreme, 0.0, float(self.absorption_nodes[-1]))
        return _unit_spline(tuple(self.absorption_nodes))(a)

    def medium_flux(self, medium: int, absorption_ratio: float) -> np.ndarray:
        """(tau, psi) flux per unit intensity of one of the kernel's media at one a (no f_R spline)."""
        along_a = self.absorption_weights(absorption_ratio)[0]
        nodes = self.log_transform[medium]
        return np.exp(np.tensordot(along_a, nodes, axes=1)) * np.exp(-absorption_ratio * self.tau)[:, None]

    def dimensionless_flux(self, asymmetry: float, rayleigh_fraction, absorption_ratio) -> np.ndarray:
        """(n, tau, psi) flux per unit intensity for n pairs of (f_R, a) at one g."""
        f_r = np.atleast_1d(np.asarray(rayleigh_fraction, dtype=float))
        a = np.broadcast_to(np.asarray(absorption_ratio, dtype=float), f_r.shape)
        idx, mix = self.mixture_weights(asymmetry, f_r)
        along_a = self.absorption_weights(a)
        shape = (f_r.size, self.tau.size, self.psi_edges_rad.size - 1)
        out = np.zeros(shape)
        for node, medium in enumerate(idx):
            nodes = self.log_transform[medium]  # (absorption nodes, tau, psi): one GEMM (2.2x einsum's time)
            out += mix[:, node, None, None] * np.exp(along_a @ nodes.reshape(nodes.shape[0], -1)).reshape(shape)
        return out * np.exp(-a[:, None, None] * self.tau[None, :, None])


@lru_cache(maxsize=1)
def load_kernel(path: Path = KERNEL_PATH) -> KernelLibrary:
    """The shipped kernel (cached)."""
    if not Path(path).exists():
        raise FileNotFoundError(f"{path} is missing: run `tti-tables generate`")
    return KernelLibrary.from_arrays(read_npz(Path(path)))


# --- per-atmosphere tables -------------------------------------------------------------------


@dataclass(frozen=True)
class ScatterTable:
    """Band-weighted scattering of one atmosphere, for an isotropic source of unit in-band intensity.

    direct_irradiance(R) [m^-2] is analytic per spectral bin: sum_i w_i exp(-k_i R) / R^2 / sum w.
    ratio[n, k] = (scattered flux in psi annulus k) / direct_irradiance at range_m[n]; between range
    nodes it is linear in ln R, below the first node proportional to R (the thin-medium limit);
    ranges above the last node are refused.
    """

    atmosphere: Atmosphere
    range_m: np.ndarray
    psi_edges_rad: np.ndarray
    ratio: np.ndarray
    extinction_per_m: np.ndarray
    normalised_weights: np.ndarray

    @property
    def solid_angles_sr(self) -> np.ndarray:
        return mc.annulus_solid_angles(self.psi_edges_rad)

    @property
    def max_range_m(self) -> float:
        return float(self.range_m[-1])

    def direct_irradiance(self, range_m):
        """Band-weighted direct irradiance per unit intensity [m^-2] (shape of range_m)."""
        r = np.asarray(range_m, dtype=float)
        return np.exp(-np.multiply.outer(r, self.extinction_per_m)) @ self.normalised_weights / (r * r)

    def interpolation(self, range_m):
        """(lo, hi, w, scale) arrays: ratio(R) = scale ((1 - w) ratio[lo] + w ratio[hi]).

        scale is R / R_first below the first node (thin-medium limit), else 1.
        """
        r = np.asarray(range_m, dtype=float)
        if np.any(~np.isfinite(r)) or np.any(r <= 0) or np.any(r > self.max_range_m * (1 + 1e-12)):
            bad = r[~(np.isfinite(r) & (r > 0) & (r <= self.max_range_m * (1 + 1e-12)))].flat[0]
            raise ValueError(f"range_m = {bad:g} is out of range: accepted 0 < range_m <= "
                             f"{self.max_range_m:g} m for this atmosphere's scattering table")
        log_first = np.log(self.range_m[0])
        log_step = np.log(self.range_m[1]) - log_first  # the nodes are log-spaced
        position = (np.log(r) - log_first) / log_step
        lo = np.clip(np.floor(position).astype(np.intp), 0, self.range_m.size - 2)
        hi = lo + 1
        w = np.clip(position - lo, 0.0, 1.0)
        below = r < self.range_m[0]
        lo = np.where(below, 0, lo)
        hi = np.where(below, 0, hi)
        w = np.where(below, 0.0, w)
        scale = np.where(below, r / self.range_m[0], 1.0)
        return lo, hi, w, scale

    def interpolate(self, values: np.ndarray, range_m):
        """Interpolate any per-node array values[n, ...] (linear in the ratio) to range_m."""
        lo, hi, w, scale = self.interpolation(range_m)
        extra = (None,) * (values.ndim - 1)
        return scale[(...,) + extra] * ((1.0 - w)[(...,) + extra] * values[lo] + w[(...,) + extra] * values[hi])

    def scatter_flux(self, range_m):
        """Scattered band flux per psi annulus per unit intensity [m^-2], shape range_m.shape + (n_psi,)."""
        ratio = self.interpolate(self.ratio, range_m)  # validates range_m first
        return self.direct_irradiance(range_m)[..., None] * ratio

    def radiance(self, range_m):
        """Band-weighted scattered radiance L(psi; R) per unit intensity [m^-2 sr^-1]."""
        return self.scatter_flux(range_m) / self.solid_angles_sr


def _table_range_nodes(atmosphere: Atmosphere, kernel: KernelLibrary) -> np.ndarray:
    k_s = atmosphere.optical_properties().scattering_per_m
    r_max = min(TABLE_RANGE_MAX_M, float(kernel.tau[-1] / k_s.max()))
    return np.geomspace(TABLE_RANGE_MIN_M, r_max, TABLE_RANGE_NODES)


def derive_table(atmosphere: Atmosphere, kernel: KernelLibrary | None = None) -> ScatterTable:
    """Build the ScatterTable of any atmosphere from the kernel (see module docstring)."""
    kernel = kernel or load_kernel()
    optics = atmosphere.optical_properties()
    k_s, a = optics.scattering_per_m, optics.absorption_ratio
    flux = kernel.dimensionless_flux(optics.aerosol_asymmetry, optics.rayleigh_fraction, a)
    tau = kernel.tau
    # scattered / direct for each bin at each kernel tau: flux * tau^2 * exp((1 + a) tau)
    relative = flux * (tau[None, :, None] ** 2) * np.exp((1.0 + a)[:, None, None] * tau[None, :, None])
    log_rel = np.log(np.maximum(relative, 1e-300))
    ranges = _table_range_nodes(atmosphere, kernel)
    tau_at = np.multiply.outer(k_s, ranges)  # (bins, ranges)
    log_tau = np.log(tau)
    hi = np.clip(np.searchsorted(log_tau, np.log(tau_at)), 1, tau.size - 1)
    w = np.clip((np.log(tau_at) - log_tau[hi - 1]) / (log_tau[hi] - log_tau[hi - 1]), None, 1.0)
    bins = np.arange(k_s.size)[:, None]
    interp = np.exp((1.0 - w)[..., None] * log_rel[bins, hi - 1] + w[..., None] * log_rel[bins, hi])
    thin = tau_at < tau[0]
    interp = np.where(thin[..., None], relative[:, 0][:, None, :] * (tau_at / tau[0])[..., None], interp)
    spectral = optics.weights[:, None] * np.exp(-np.multiply.outer(optics.extinction_per_m, ranges))
    spectral /= spectral.sum(axis=0, keepdims=True)
    ratio = np.einsum("ir,irk->rk", spectral, interp)
    return ScatterTable(atmosphere=atmosphere, range_m=ranges, psi_edges_rad=kernel.psi_edges_rad, ratio=ratio,
                        extinction_per_m=optics.extinction_per_m, normalised_weights=optics.weights / optics.weights.sum())


@lru_cache(maxsize=64)
def table_for(atmosphere: Atmosphere) -> ScatterTable:
    """The ScatterTable of any atmosphere, derived from the shipped kernel and cached."""
    return derive_table(atmosphere)


@lru_cache(maxsize=1)
def physics_hash() -> str:
    """SHA-256 identifying the physics behind every table: the kernel's content and the code and
    constants that turn it into tables (optical properties, band, phase functions, calibration).

    It hashes inputs and source code, never computed floats, so it is the same under every numpy,
    BLAS kernel and CPU (a float's last bits differ between them, the physics does not). It
    changes when the kernel is regenerated or any of these modules is edited, comments included.
    """
    from . import atmosphere, phase, spectrum

    digest = hashlib.sha256(load_kernel().content_sha256.encode())
    for module in (constants, spectrum, atmosphere, phase, mc, sys.modules[__name__]):
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def preset_arrays() -> dict:
    """Arrays of the preset tables file: band radiance L(psi; R) and direct irradiance per preset."""
    tables = [derive_table(preset(n)) for n in range(1, N_PRESETS + 1)]
    return {
        "physics_hash": np.array(physics_hash()), "code_version": np.array(__version__),
        "psi_edges_rad": tables[0].psi_edges_rad,
        "range_m": np.stack([t.range_m for t in tables]),
        "radiance_per_m2_sr": np.stack([t.radiance(t.range_m) for t in tables]).astype(np.float32),
        "direct_irradiance_per_m2": np.stack([t.direct_irradiance(t.range_m) for t in tables]).astype(np.float32),
        "labels": np.array([preset(n).label for n in range(1, N_PRESETS + 1)]),
    }


# --- command line ----------------------------------------------------------------------------


def main(argv=None) -> int:
    """`tti-tables generate | presets | info`: build or describe the shipped tables."""
    parser = argparse.ArgumentParser(prog="tti-tables", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    gen = sub.add_parser("generate", help="run the kernel Monte Carlo and write the kernel file")
    gen.add_argument("--packets", type=int, default=DEFAULT_PACKETS, help="packets per medium")
    gen.add_argument("--seed", type=int, default=DEFAULT_SEED)
    gen.add_argument("--jobs", type=int, default=1, help="worker processes (at most the cores you may use)")
    gen.add_argument("--out", type=Path, default=KERNEL_PATH)
    pre = sub.add_parser("presets", help="derive the 27 preset tables from the kernel")
    pre.add_argument("--out", type=Path, default=PRESETS_PATH)
    sub.add_parser("info", help="print the shipped files' metadata")
    args = parser.parse_args(argv)
    if args.command == "generate":
        start = time.perf_counter()
        arrays = generate_kernel(args.packets, args.seed, args.jobs, progress=True)
        digest = write_npz(args.out, arrays)
        report = {"file": str(args.out), "bytes": args.out.stat().st_size, "seconds": round(time.perf_counter() - start, 1),
                  "media": int(arrays["excess_path_transform"].shape[0]), "packets_per_medium": args.packets, "seed": args.seed,
                  "jobs": args.jobs, "content_sha256": digest}
    elif args.command == "presets":
        start = time.perf_counter()
        digest = write_npz(args.out, preset_arrays())
        report = {"file": str(args.out), "bytes": args.out.stat().st_size, "seconds": round(time.perf_counter() - start, 2),
                  "content_sha256": digest}
    else:
        kernel = load_kernel()
        report = dict(kernel.metadata, mc_settings=json.loads(kernel.metadata["mc_settings"]),
                      content_sha256=kernel.content_sha256, bytes=KERNEL_PATH.stat().st_size, physics_hash=physics_hash())
    json.dump(report, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
