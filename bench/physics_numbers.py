"""Numbers quoted in docs/physics.md: extinction of the nominal atmosphere, the ozone ratio at
4500 m, the aerosol extinction at the platform against LOWTRAN7's profile, the calibration check,
the glow/direct ratios of notes 5.6, and validation summaries.

Run: PYTHONPATH=src .venv/bin/python bench/physics_numbers.py  (writes bench/results/physics.json)
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the targets are stated; set before numpy loads

import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import trapezoid  # noqa: E402

from tti_core.physics import mc_transport as mc  # noqa: E402
from tti_core.physics import phase  # noqa: E402
from tti_core.physics import single_scatter as ss  # noqa: E402
from tti_core.physics import atmosphere as atm  # noqa: E402
from tti_core.physics.atmosphere import Atmosphere, preset, preset_levels  # noqa: E402
from tti_core.physics.engagement import Engagement  # noqa: E402
from tti_core.physics.imager import Imager  # noqa: E402
from tti_core.streams.rings import RingGeometry  # noqa: E402
from tti_core.physics.scattering_tables import load_kernel  # noqa: E402
from tti_core.streams.signal_model import SignalModel  # noqa: E402


def extinction(atmosphere: Atmosphere, wavelength_nm: float = 261.25) -> dict:
    optics = atmosphere.optical_properties()
    i = int(np.argmin(np.abs(optics.wavelength_nm - wavelength_nm)))
    k_s, k_a = optics.scattering_per_m[i] * 1e3, optics.absorption_per_m[i] * 1e3
    g_eff = optics.aerosol_scattering_per_m[i] * optics.aerosol_asymmetry / optics.scattering_per_m[i]
    t = optics.direct_transmission(np.array([1000.0, 3000.0, 5000.0]))
    return {"wavelength_nm": float(optics.wavelength_nm[i]), "k_s_per_km": round(k_s, 3), "k_a_per_km": round(k_a, 3),
            "k_e_per_km": round(k_s + k_a, 3), "albedo": round(k_s / (k_s + k_a), 3), "g_eff": round(float(g_eff), 3),
            "band_direct_transmission_1_3_5_km": [float(f"{x:.3g}") for x in t]}


def ozone_ratio_4500() -> dict:
    levels = np.array([preset_levels(n)[0] for n in range(1, 28)])
    rates = np.stack([SignalModel(preset(n))._rates(4500.0) for n in range(1, 28)])
    high, nominal = rates[levels == "high"].mean(axis=0), rates[levels == "nominal"].mean(axis=0)
    direct = [preset(n).optical_properties().direct_transmission(4500.0) for n in (5, 6)]
    return {"rings_high_over_nominal": [float(f"{x:.3g}") for x in high[:3] / nominal[:3]],
            "window_high_over_nominal": float(f"{high[3] / nominal[3]:.3g}"),
            "direct_atm6_over_atm5": float(f"{direct[1] / direct[0]:.3g}")}


def aerosol_at_platform() -> dict:
    """550 nm aerosol extinction at 1.5 km: taking V as local (the model until issue 21) against the
    LOWTRAN7 height profile from the surface (now), and their ratio, for the thesis visibilities."""
    out = {}
    for v in (5.0, 23.0, 50.0):
        local = atm.aerosol_extinction_550_per_km(v)
        profile = atm.aerosol_extinction_at_altitude_550_per_km(v, 1500.0)
        out[f"V={v:g} km"] = {"local_per_km": round(local, 4), "lowtran_profile_per_km": round(profile, 4),
                              "local_over_lowtran": round(local / profile, 2)}
    return out


def calibration() -> dict:
    """The rule of docs/design.md 4: 50 counts per 10 ms frame in the 10 degree window, 50 mW/sr at 2600 m, ATM 5,
    AOA (0, 0). With a 1 m^2 aperture the window holds `counts_per_m2`; the constant is 50 over it,
    and the shipped constant's window count is checked."""
    engagement = Engagement(50.0, 500.0, 2600.0, 0.0, 0.0, preset(5))
    unit = Imager(aperture_efficiency_m2=1.0)
    _, window = RingGeometry(unit.sensor).membership(engagement.line_of_sight)
    parts = unit.expected_components(engagement, 0.0)
    direct, scattered = parts.direct.reshape(-1)[window].sum(), parts.scattered.reshape(-1)[window].sum()
    shipped = Imager()
    return {"counts_per_m2": float(f"{direct + scattered:.4g}"), "direct_share": round(float(direct / (direct + scattered)), 3),
            "derived_aperture_efficiency_m2": float(f"{50.0 / (direct + scattered):.4g}"),
            "shipped_aperture_efficiency_m2": shipped.aperture_efficiency_m2,
            "window_counts_with_shipped": round(float(shipped.expected_frame(engagement, 0.0).reshape(-1)[window].sum()), 3)}


def notes_5_6_comparison() -> dict:
    """Cumulative glow / direct within psi for the notes 5.6 monochromatic nominal case (sea level, 260 nm)."""
    kernel = load_kernel()
    k_s, f_r, k_a = 0.518, 0.270 / 0.518, 1.235
    a = k_a / k_s
    cuts = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 45.0, 180.0]
    upper = np.degrees(kernel.psi_edges_rad[1:])
    flux = kernel.dimensionless_flux(0.72, f_r, a)[0]
    out = {}
    for r_km in (0.5, 1.0, 2.0, 3.0, 5.0):
        tau = k_s * r_km
        row = np.array([np.interp(np.log(tau), np.log(kernel.tau), np.log(np.maximum(flux[:, k], 1e-300)))
                        for k in range(flux.shape[1])])
        direct = np.exp(-(1 + a) * tau) / tau**2
        cumulative = np.cumsum(np.exp(row))
        out[f"{r_km:g} km"] = [round(float(np.interp(c, upper, cumulative) / direct), 3) for c in cuts]
    return {"psi_deg": cuts, "glow_over_direct": out}


def first_order_summary() -> dict:
    grid = mc.default_grid()
    grid = mc.TallyGrid(tau=np.array([0.03, 0.2, 0.8, 2.0]), psi_edges_rad=grid.psi_edges_rad, delta_edges=grid.delta_edges)
    run = mc.run_transport(mc.PhaseMixture(0.5, 0.72, 0.017), 200_000, seed=12, grid=grid, exact_absorption_ratios=(1.0, 3.0),
                           path_cut=20.0)
    upper, lower = np.degrees(grid.psi_edges_rad[1:]), np.degrees(grid.psi_edges_rad[:-1])
    masks = [(upper > lo) & (lower < hi) for lo, hi in [(0.2, 2.5), (2.5, 14), (14, 45), (45, 180)]]
    ratios, reweight = {}, {}
    for a in (0.0, 1.0, 3.0):
        ref = [ss.single_scatter_bin_flux(grid.psi_edges_rad, t, lambda m: phase.mixture(m, 0.5, 0.72, 0.017), a)
               for t in grid.tau]
        ratios[f"a={a:g}"] = [[round(float(run.flux(a, order1=True)[j, m].sum() / ref[j][m].sum()), 3) for m in masks]
                              for j in range(grid.tau.size)]
    for i, a in enumerate((1.0, 3.0)):
        reweight[f"a={a:g}"] = [[round(float(run.flux(a)[j, m].sum() / run.exact_flux[i, j, m].sum()), 4) for m in masks]
                                for j in range(grid.tau.size)]
    net, err = run.net_flux()
    total = (net + np.exp(-grid.tau) / grid.tau**2) * grid.tau**2
    return {"tau": grid.tau.tolist(), "regions_deg": [[0.2, 2.5], [2.5, 14], [14, 45], [45, 180]],
            "order1_mc_over_closed_form": ratios, "reweighted_over_exact_absorption": reweight,
            "net_flux_over_inverse_square": [round(float(x), 4) for x in total],
            "net_flux_stderr": [round(float(x), 4) for x in err * grid.tau**2], "packets": 200_000}


def small_angle_summary() -> dict:
    out = {}
    for tau, packets in ((0.5, 200_000), (1.5, 200_000)):
        grid = mc.default_grid()
        grid = mc.TallyGrid(tau=np.array([tau]), psi_edges_rad=grid.psi_edges_rad, delta_edges=grid.delta_edges)
        run = mc.run_transport(mc.PhaseMixture(0.0, 0.72, 0.017), packets, seed=6, grid=grid, path_cut=20.0)
        lower, upper = grid.psi_edges_rad[:-1], grid.psi_edges_rad[1:]
        rows = []
        for lo, hi in [(0.5, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 8.0), (8.0, 16.0)]:
            mask = (lower >= np.radians(lo) * 0.999) & (upper <= np.radians(hi) * 1.13)
            psi = np.geomspace(lower[mask][0], upper[mask][-1], 400)
            saa = trapezoid(ss.small_angle_radiance(psi, tau, 0.72) * 2 * np.pi * np.sin(psi), psi)
            rows.append(round(float(run.flux()[0, mask].sum() / saa), 3))
        out[f"tau={tau:g}"] = rows
    return {"psi_bands_deg": [[0.5, 1], [1, 2], [2, 4], [4, 8], [8, 16]], "mc_over_saa": out,
            "hg_small_angle_amplitude_(1+g)/(2g)": round((1 + 0.72) / (2 * 0.72), 3)}


def main():
    result = {
        "nominal_1500_m": extinction(preset(5)), "nominal_sea_level": extinction(Atmosphere(40.0, 23.0, "rural", 0.0)),
        "ozone_ratio_4500_m": ozone_ratio_4500(), "aerosol_550_at_1500_m": aerosol_at_platform(),
        "calibration": calibration(),
        "notes_5_6": notes_5_6_comparison(), "first_order": first_order_summary(), "small_angle": small_angle_summary(),
    }
    out = Path(__file__).resolve().parent / "results" / "physics.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
