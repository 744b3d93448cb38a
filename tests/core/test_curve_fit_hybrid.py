"""curve_fit/hybrid (thesis 5.5): the thesis's Newton-Raphson unchanged, started from the
coarse-to-fine canonical-set estimate of the same frames' ring bins; its converged fits leave
the arbitrary 2 s guess for the truth; a missing or bad seed is a STREAM_FAULT, bad frames the fitters'
statuses, never an exception or a warning."""
import numpy as np
import pytest
from curve_fit_cases import STAMPS_S, bad_window_cases, check_bad_window, fit_quietly

from tti_core.estimate import Status
from tti_core.estimators.hybrid import fit_hybrid
from tti_core.estimators.curve_fit.thesis import fit_thesis
from tti_core.estimators.param_match.canonical_set import load_canonical_set
from tti_core.estimators.param_match.thesis import estimate_coarse_to_fine
from tti_core.evaluation.sampling import draw_fast
from tti_core.evaluation.signals import StreamMeans, signal_model, stream_means
from tti_core.physics.atmosphere import preset


@pytest.fixture(scope="module")
def cset():
    return load_canonical_set()


def draws(velocity_mps: float, range_m: float, intensity_mw_sr: float, reps: int, seed: int):
    """reps repetitions of both streams of one case in ATM 5 (the campaigns' fast path)."""
    means = stream_means(signal_model(preset(5)), [intensity_mw_sr], [velocity_mps], [range_m])
    return draw_fast(StreamMeans(rings=means.rings[0], window=means.window[0]), reps, seed)


def test_the_hybrid_is_the_thesis_fit_from_the_ring_seed(cset):
    d = draws(500.0, 1500.0, 50.0, 3, seed=11)
    for zeta in (1.0, 1.07):
        for k in range(3):
            seed = estimate_coarse_to_fine(d.rings[k], cset)
            thesis = fit_thesis(d.window[k], STAMPS_S, zeta=zeta, c3_guess_s=zeta * seed.tti_s)
            hybrid = fit_quietly(lambda c, t: fit_hybrid(d.rings[k], c, t, cset, zeta=zeta), d.window[k], STAMPS_S)
            assert hybrid.method == "curve_fit/hybrid" and hybrid.status is thesis.status
            assert hybrid.tti_s == thesis.tti_s or (np.isnan(hybrid.tti_s) and np.isnan(thesis.tti_s))
            assert f"seed {seed.tti_s:.3f} s" in hybrid.message


def test_the_seed_moves_the_converged_fits_off_the_arbitrary_guess(cset):
    """ATM 5, 50 mW/sr, 500 m/s at 2000 m (TTI 4 s): the thesis fit's converged runs stay near its
    2 s guess (the knee of thesis fig. 4.11: median 2.4 to 2.5 s over six seeds of 100 windows),
    the hybrid's are at the truth (median 3.8 to 4.2 s). Asserted: below 0.7 T against within 15 %."""
    d = draws(500.0, 2000.0, 50.0, 100, seed=12)
    thesis = [e.tti_s for e in (fit_thesis(w, STAMPS_S) for w in d.window) if e.valid]
    hybrid = [e.tti_s for e in (fit_hybrid(z, w, STAMPS_S, cset) for z, w in zip(d.rings, d.window)) if e.valid]
    print(f"\nconverged of 100: thesis {len(thesis)} (median {np.median(thesis):.2f} s), "
          f"hybrid {len(hybrid)} (median {np.median(hybrid):.2f} s); TTI 4 s")
    assert len(thesis) >= 10 and len(hybrid) >= 10
    assert np.median(thesis) < 0.7 * 4.0 and abs(np.median(hybrid) / 4.0 - 1) < 0.15


@bad_window_cases
def test_bad_frames_give_the_fitters_statuses(name, counts, t_s, status, cset):
    rings = draws(500.0, 1500.0, 50.0, 1, seed=13).rings[0]
    check_bad_window(lambda c, t: fit_hybrid(rings, c, t, cset), counts, t_s, status)


@pytest.mark.parametrize("name, rings", [("missing", None), ("NaN", np.full((20, 3), np.nan)),
                                         ("negative", -np.ones((20, 3))), ("zero", np.zeros((20, 3))),
                                         ("short", np.ones((10, 3))), ("not numbers", "rings")])
def test_no_usable_ring_bins_is_a_stream_fault(name, rings, cset):
    window = draws(500.0, 1500.0, 50.0, 1, seed=13).window[0]
    est = fit_quietly(lambda c, t: fit_hybrid(rings, c, t, cset), window, STAMPS_S)
    assert est.status is Status.STREAM_FAULT and not est.valid and "seed" in est.message
