"""A track of the intercept time from successive window estimates ("tracker"; issue 9 item 2).

State. At constant closing velocity the intercept happens at one instant t_i, and
TTI(t) = t_i - t. Each window estimate (from any estimator) measures t_i = stamp + tti_s with
standard deviation standard_error_s; the track is their inverse-variance combination, so its
uncertainty shrinks as windows accumulate and TTI is available at any stamp by subtraction.

Independence. Successive sliding windows share 95 % of their frames, so their errors are
strongly correlated and a filter that fuses them all as independent is overconfident. This one
fuses only windows that do not overlap: it keeps interleaved chains, each fusing windows whose
data are disjoint (a window joins the chain whose last window ended at least window_s before this
one began, the most recent such chain, or starts a new one). At 10 Hz there are 20 chains, each
a tiling of the engagement by disjoint 2 s windows, so each uses nearly all the data; a chain's
combination is exact for independent Gaussian measurements. Every update reports the chain it
just updated; the chains are never combined with each other (they share data).

Gating and resets. A new measurement is compared with its chain (or, for a new chain, the
latest output): when (t_meas - t_track)^2 / (P + sd^2) exceeds gate_sigma^2 it is not fused;
resets_after such outliers in a row restart the track from the latest one (TRACK_RESET): the data
say the engagement changed. Also restarting the track: an angle of arrival that moves by more
than aoa_jump_deg (a new source), stamps that go backwards (a replay loop). No usable estimate
for lost_after_s drops the track (a lost source).

Assumptions and where they break. Constant closing velocity over the track: then t_i is a
constant. A manoeuvre or a motor burnout changes the velocity (and the burnout the intensity,
which the window estimators take as constant over a window): t_i moves, the estimates of windows
that straddle the change are biased, the gate rejects them and the track restarts; from the
restart it takes one window length (window_s) before the windows hold only post-change data.
A slow drift can be absorbed by process_noise_s2_per_s (a random walk of t_i, variance per
second), off by default. A source that stops closing has TTIs that grow with time, i.e. t_i
moving later by the elapsed time: the gate rejects, the track restarts, and the new track's
TTI is that of the single windows (large, often at the search bound). Intervals are Gaussian
(tti +- z sd): a chain's measurements are combined as Gaussian, which the window posteriors are
only approximately (skewed at low SNR, where their weights are small).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .estimate import INTERVAL_LEVEL, VALID_STATUSES, ConfidenceKind, Status, Estimate, gaussian_summary, invalid
from .validation import check_positive, check_range

METHOD = "tracker"
#: Estimates the tracker fuses: the valid ones, and a STREAM_FAULT estimate's one-stream value.
USABLE = VALID_STATUSES | {Status.STREAM_FAULT}
MAX_CHAINS = 256


@dataclass
class _Chain:
    """Inverse-variance sums of one tiling of disjoint windows (intercept times in s from the epoch)."""

    last_end_ns: int
    updated_ns: int
    information: float = 0.0  # sum 1 / sd^2
    weighted_s: float = 0.0  # sum t_i / sd^2
    windows: int = 0

    @property
    def intercept_s(self) -> float:
        return self.weighted_s / self.information

    def fuse(self, end_ns: int, intercept_s: float, sd_s: float, inflation_s2: float) -> None:
        """Add one measurement, after inflating the chain's variance by the process noise."""
        if self.windows and inflation_s2 > 0:
            mean, variance = self.intercept_s, 1.0 / self.information + inflation_s2
            self.information, self.weighted_s = 1.0 / variance, mean / variance
        self.information += 1.0 / sd_s**2
        self.weighted_s += intercept_s / sd_s**2
        self.windows += 1
        self.last_end_ns = self.updated_ns = end_ns


class TtiTracker:
    """Fuses window estimates message by message: update(stamp_ns, estimate), estimate_at(stamp_ns).

    stamp_ns is the end of the estimate's window (its tti_s is measured from there); window_s is
    the estimator's window length (its data span), which decides which windows are disjoint.
    """

    def __init__(self, window_s: float = 2.0, gate_sigma: float = 4.0, resets_after: int = 3,
                 aoa_jump_deg: float = 5.0, lost_after_s: float = 1.0, process_noise_s2_per_s: float = 0.0):
        self.window_ns = int(round(check_positive("window_s", window_s, "s", high=600.0) * 1e9))
        self.gate_sigma = check_positive("gate_sigma", gate_sigma, high=100.0)
        self.resets_after = int(check_range("resets_after", resets_after, 1, 1000))
        self.aoa_jump_rad = math.radians(check_range("aoa_jump_deg", aoa_jump_deg, 0.0, 180.0, "deg",
                                                     low_inclusive=False))
        self.lost_after_ns = int(round(check_positive("lost_after_s", lost_after_s, "s", high=600.0) * 1e9))
        self.process_noise = check_range("process_noise_s2_per_s", process_noise_s2_per_s, 0.0, 100.0, "s^2/s")
        self.resets = 0
        self.last_reset_reason = ""
        self._clear()

    def _clear(self) -> None:
        self._chains: list[_Chain] = []
        self._latest: _Chain | None = None
        self._epoch_ns: int | None = None
        self._last_stamp_ns: int | None = None
        self._last_good_ns: int | None = None
        self._aoa: tuple[float, float] | None = None
        self._outliers = 0
        self._fresh = False  # the track holds one measurement since a (re)start

    def _restart(self, reason: str) -> None:
        if self._latest is not None:
            self.resets += 1
            self.last_reset_reason = reason
        self._clear()

    def _seconds(self, stamp_ns: int) -> float:
        return (stamp_ns - self._epoch_ns) * 1e-9

    def update(self, stamp_ns: int, estimate: Estimate, azimuth_rad: float | None = None,
               elevation_rad: float | None = None) -> Estimate:
        """Fuse one window estimate ending at stamp_ns; return the track's estimate at stamp_ns."""
        stamp_ns = int(stamp_ns)
        if self._last_stamp_ns is not None and stamp_ns <= self._last_stamp_ns:
            self._restart("stamps went backwards or repeated (a replay loop?)")
        if azimuth_rad is not None and elevation_rad is not None:
            self._check_aoa(float(azimuth_rad), float(elevation_rad))
        self._last_stamp_ns = stamp_ns
        sd = estimate.standard_error_s
        if not (estimate.status in USABLE and math.isfinite(estimate.tti_s) and math.isfinite(sd) and sd > 0):
            if self._last_good_ns is not None and stamp_ns - self._last_good_ns > self.lost_after_ns:
                self._restart("no usable estimate for longer than lost_after_s (source lost)")
            return self.estimate_at(stamp_ns)
        if self._epoch_ns is None:
            self._epoch_ns = stamp_ns
        self._last_good_ns = stamp_ns
        measured = self._seconds(stamp_ns) + estimate.tti_s
        chain = self._chain_for(stamp_ns)
        reference = chain if chain.windows else self._latest
        if reference is not None:
            variance = 1.0 / reference.information + self._inflation(reference, stamp_ns) + sd**2
            if (measured - reference.intercept_s) ** 2 > self.gate_sigma**2 * variance:
                self._outliers += 1
                if self._outliers < self.resets_after:
                    return self.estimate_at(stamp_ns)
                self._restart(f"{self._outliers} estimates in a row outside the {self.gate_sigma:g} sigma gate "
                              "(the engagement changed)")
                return self.update(stamp_ns, estimate, azimuth_rad, elevation_rad)
        self._outliers = 0
        if chain not in self._chains:
            self._chains.append(chain)
            del self._chains[:-MAX_CHAINS]
        self._fresh = self._latest is None
        chain.fuse(stamp_ns, measured, sd, self._inflation(chain, stamp_ns))
        self._latest = chain
        return self.estimate_at(stamp_ns)

    def _check_aoa(self, azimuth_rad: float, elevation_rad: float) -> None:
        if self._aoa is not None:
            (a0, e0), (a1, e1) = self._aoa, (azimuth_rad, elevation_rad)
            cosine = math.sin(e0) * math.sin(e1) + math.cos(e0) * math.cos(e1) * math.cos(a1 - a0)
            if math.acos(max(-1.0, min(1.0, cosine))) > self.aoa_jump_rad:
                self._restart("the angle of arrival jumped (a new source)")
        self._aoa = (azimuth_rad, elevation_rad)

    def _chain_for(self, end_ns: int) -> _Chain:
        """The most recent chain whose last window ended before this window began, else a new one."""
        start_ns = end_ns - self.window_ns
        tolerance_ns = self.window_ns // 1000
        free = [c for c in self._chains if c.last_end_ns <= start_ns + tolerance_ns]
        return max(free, key=lambda c: c.last_end_ns) if free else _Chain(last_end_ns=end_ns, updated_ns=end_ns)

    def _inflation(self, chain: _Chain, stamp_ns: int) -> float:
        return self.process_noise * max(stamp_ns - chain.updated_ns, 0) * 1e-9

    def estimate_at(self, stamp_ns: int) -> Estimate:
        """The track's TTI at stamp_ns (from the latest updated chain), or an invalid estimate."""
        chain = self._latest
        if chain is None:
            return invalid(METHOD, Status.INSUFFICIENT_DATA, "no track: waiting for a usable estimate")
        if int(stamp_ns) - self._last_good_ns > self.lost_after_ns:
            return invalid(METHOD, Status.INSUFFICIENT_DATA, "track coasted longer than lost_after_s without data")
        tti = chain.intercept_s - self._seconds(int(stamp_ns))
        sd = math.sqrt(1.0 / chain.information + self._inflation(chain, int(stamp_ns)))
        lower, upper, confidence = gaussian_summary(tti, sd)
        return Estimate(method=METHOD, status=Status.TRACK_RESET if self._fresh else Status.OK,
                           message=f"{chain.windows} disjoint windows fused", tti_s=tti, iterations=chain.windows,
                           standard_error_s=sd, interval_lower_s=lower, interval_upper_s=upper,
                           interval_level=INTERVAL_LEVEL, confidence=confidence,
                           confidence_kind=ConfidenceKind.POSTERIOR_20PCT)
