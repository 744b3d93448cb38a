"""Conversions between tti_core arrays and results and tti_msgs messages.

Nodes stay thin: they call these, then tti_core. Incoming messages are checked here and a
malformed one raises `BadMessage` with a one-line reason (docs/design.md 9); nodes count and report it
and keep going. Image data is moved as bytes (`arr.tobytes()`, `np.frombuffer`): assigning a
numpy array to `Image.data` goes element by element and caps a node near 55 Hz
(ROS_WHEELS.md, "the trap").
"""
from __future__ import annotations

import math
from array import array
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import Image

from tti_core.estimate import ConfidenceKind, Status
from tti_core.physics.scenario import FRAME_RATE_HZ_RANGE, N_PIXELS_RANGE
from tti_core.estimate import Estimate
from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate, UvFrame

SENSOR_FRAME_IDS = ("uv_sensor_px", "uv_sensor_nx", "uv_sensor_py", "uv_sensor_ny", "uv_sensor_pz", "uv_sensor_nz")
ARRAY_FRAME_ID = "uv_array"
#: Bounds an incoming message is held to before anything is converted (docs/design.md 9):
FRAME_PERIOD_RANGE_S = (1.0 / FRAME_RATE_HZ_RANGE[1], 1.0 / FRAME_RATE_HZ_RANGE[0])  # one frame's integration
MAX_INDEX = 2**63 - 1  # frame indices fit an int64
MAX_COUNT = 2**53  # counts exact in a float64
FULL_SCALE = 2**16 - 1  # mono16: the most one pixel counts in one frame
MAX_SECONDS = 1e6  # an estimate's TTI-scale fields (11 days: any TTI or uncertainty is far below)
MIN_STANDARD_ERROR_S = 1e-9  # a nanosecond: far below any window's precision


class BadMessage(ValueError):
    """An incoming message that cannot be used; str() is the one-line reason, kind names the
    problem (e.g. 'encoding'), so that each kind is counted and logged on its own."""

    def __init__(self, reason: str, kind: str = "malformed"):
        super().__init__(reason)
        self.kind = kind


def ns_to_stamp(ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def stamp_to_ns(stamp: Time) -> int:
    """Integer nanoseconds from builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_to_msg(counts: np.ndarray, stamp_ns: int, frame_index: int, integration_time_s: float,
                 bit_depth: int, saturated_pixels: int, frame_id: str = ARRAY_FRAME_ID,
                 sensor_frame_ids: Sequence[str] = SENSOR_FRAME_IDS) -> UvFrame:
    """UvFrame from counts of shape (6, N, N), uint16, sensor order +x, -x, +y, -y, +z, -z; the
    frame in frame_id (the array's body frame), each image in its sensor's frame."""
    counts = np.ascontiguousarray(counts, dtype=np.uint16)
    n = counts.shape[1]
    msg = UvFrame(frame_index=int(frame_index), integration_time_s=float(integration_time_s),
                  saturated_pixels=int(saturated_pixels), bit_depth=int(bit_depth))
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    for k, sensor_frame_id in enumerate(sensor_frame_ids):
        img = msg.images[k]
        img.header.stamp = msg.header.stamp
        img.header.frame_id = sensor_frame_id
        img.height = img.width = n
        img.encoding = "mono16"
        img.is_bigendian = 0
        img.step = 2 * n
        img.data = counts[k].tobytes()
    return msg


def check_stamp(stamp: Time, what: str = "header stamp") -> int:
    """Integer nanoseconds of a stamp, or BadMessage if it is not a time (negative seconds,
    nanoseconds beyond a second)."""
    if stamp.sec < 0 or not 0 <= stamp.nanosec < 1_000_000_000:
        raise BadMessage(f"{what} {stamp.sec} s {stamp.nanosec} ns is not a time (sec >= 0, 0 <= nanosec < 1e9)",
                         "stamp")
    return stamp_to_ns(stamp)


def check_duration(name: str, value_s: float, low_s: float, high_s: float, kind: str) -> float:
    """value_s if finite and within [low_s, high_s], else BadMessage of kind."""
    if not (math.isfinite(value_s) and low_s <= value_s <= high_s):
        raise BadMessage(f"{name} = {value_s:g} s, expected {low_s:g} to {high_s:g} s", kind)
    return float(value_s)


def _check_image(img: Image, k: int, n: int) -> None:
    """Each image's declared geometry is image 0's, and its data are exactly that many mono16 pixels."""
    name = f"image {k} ({SENSOR_FRAME_IDS[k]})"
    if img.encoding != "mono16":
        raise BadMessage(f"{name}: encoding {img.encoding!r}, expected 'mono16'", "encoding")
    if img.height != n or img.width != n:
        raise BadMessage(f"{name}: {img.height}x{img.width} pixels, expected {n}x{n} like image 0", "size")
    if img.step != 2 * n:
        raise BadMessage(f"{name}: step {img.step} bytes, expected {2 * n}", "step")
    if len(img.data) != 2 * n * n:
        raise BadMessage(f"{name}: {len(img.data)} data bytes, expected {2 * n * n}", "data_length")
    if img.is_bigendian not in (0, 1):
        raise BadMessage(f"{name}: is_bigendian {img.is_bigendian}, expected 0 or 1", "endianness")


def check_frame(msg: UvFrame) -> int:
    """Check a UvFrame before anything is allocated or converted: its stamp, integration time
    (one frame period of an imager of FRAME_RATE_HZ_RANGE), bit depth (mono16: 1 to 16) and every
    image's size against image 0's and N_PIXELS_RANGE; return the pixels per side. BadMessage if not."""
    check_stamp(msg.header.stamp)
    if msg.frame_index > MAX_INDEX:
        raise BadMessage(f"frame_index {msg.frame_index} beyond {MAX_INDEX}", "frame_index")
    check_duration("integration_time_s", msg.integration_time_s, *FRAME_PERIOD_RANGE_S, "integration_time")
    if not 0 <= msg.bit_depth <= 16:
        raise BadMessage(f"bit_depth {msg.bit_depth}, expected 1 to 16 (mono16; 0: not given)", "bit_depth")
    n = int(msg.images[0].height)
    if not N_PIXELS_RANGE[0] <= n <= N_PIXELS_RANGE[1]:
        raise BadMessage(f"image 0: {n} pixels per side, expected {N_PIXELS_RANGE[0]} to {N_PIXELS_RANGE[1]}", "size")
    for k, img in enumerate(msg.images):
        _check_image(img, k, n)
    return n


def msg_to_frame(msg: UvFrame) -> np.ndarray:
    """Counts (6, N, N) uint16 from a UvFrame; BadMessage (check_frame) if it is malformed."""
    n = check_frame(msg)
    frames = np.empty((6, n, n), dtype=np.uint16)
    for k, img in enumerate(msg.images):
        frames[k] = np.frombuffer(img.data, dtype=">u2" if img.is_bigendian else "<u2").reshape(n, n)
    return frames


@dataclass(frozen=True)
class RingBin:
    """The content of a RingSums message as arrays (sums in counts, stamps in ns)."""

    stamp_ns: int
    first_frame_index: int
    last_frame_index: int
    frames_binned: int
    integration_time_s: float
    azimuth_rad: float
    elevation_rad: float
    inner_deg: np.ndarray
    outer_deg: np.ndarray
    sums: np.ndarray
    pixels: np.ndarray
    saturated: bool
    status: int

    @property
    def duration_ns(self) -> int:
        """integration_time_s in integer nanoseconds (bounded by msg_to_ring_bin: no overflow)."""
        return int(round(self.integration_time_s * 1e9))


def ring_bin_to_msg(b: RingBin, frame_id: str = ARRAY_FRAME_ID) -> RingSums:
    """RingSums from a RingBin, in frame_id (the frames' own: the AOA is expressed in it)."""
    msg = RingSums(first_frame_index=int(b.first_frame_index), last_frame_index=int(b.last_frame_index),
                   frames_binned=int(b.frames_binned), integration_time_s=float(b.integration_time_s),
                   aoa_azimuth_rad=float(b.azimuth_rad), aoa_elevation_rad=float(b.elevation_rad),
                   ring_inner_radius_deg=[float(x) for x in b.inner_deg],
                   ring_outer_radius_deg=[float(x) for x in b.outer_deg],
                   sums=[int(x) for x in b.sums], pixels=[int(x) for x in b.pixels],
                   saturated=bool(b.saturated), status=int(b.status))
    msg.header.stamp = ns_to_stamp(b.stamp_ns)
    msg.header.frame_id = frame_id
    return msg


def _check_radii(msg: RingSums) -> None:
    """Annuli 0 <= inner < outer <= 180 deg."""
    for inner, outer in zip(msg.ring_inner_radius_deg, msg.ring_outer_radius_deg):
        if not (math.isfinite(inner) and math.isfinite(outer) and 0.0 <= inner < outer <= 180.0):
            raise BadMessage(f"ring sums: ring [{inner:g}, {outer:g}) deg, expected 0 <= inner < outer <= 180",
                             "radii")


def _check_geometry(msg: RingSums, outer_deg) -> None:
    """The outer radii those of the consumer's model."""
    if not np.allclose(msg.ring_outer_radius_deg, outer_deg, rtol=0.0, atol=1e-6):
        got = ", ".join(f"{r:g}" for r in msg.ring_outer_radius_deg)
        raise BadMessage(f"ring sums: outer radii ({got}) deg, the model's are "
                         f"({', '.join(f'{r:g}' for r in outer_deg)}) deg", "geometry")


def _check_binning(msg: RingSums) -> None:
    """Frame indices in order, frames_binned within them, integration time that many frame periods."""
    first, last, frames = msg.first_frame_index, msg.last_frame_index, msg.frames_binned
    if last > MAX_INDEX or first > last or not 1 <= frames <= last - first + 1:
        raise BadMessage(f"ring sums: frames {first}..{last} with frames_binned {frames}: expected "
                         f"first <= last <= {MAX_INDEX} and 1 <= frames_binned <= last - first + 1", "binning")
    low_s, high_s = (frames * p for p in FRAME_PERIOD_RANGE_S)
    check_duration("ring sums: integration_time_s", msg.integration_time_s, low_s, high_s, "binning")


def _check_counts(msg: RingSums, n: int) -> np.ndarray:
    """The sums as int64, each at most MAX_COUNT and, where pixels are given, at most what that many
    pixels give in frames_binned frames at mono16 full scale."""
    sums = np.frombuffer(msg.sums, dtype=np.uint64) if isinstance(msg.sums, array) else np.asarray(msg.sums)
    if sums.size and (sums.max() > MAX_COUNT):
        raise BadMessage(f"ring sums: a sum of {sums.max()} counts, beyond {MAX_COUNT}", "counts")
    sums = sums.astype(np.int64)
    if len(msg.pixels) == n:
        ceiling = np.asarray(msg.pixels, dtype=np.int64) * int(msg.frames_binned) * FULL_SCALE
        if (sums > ceiling).any():
            k = int(np.argmax(sums > ceiling))
            raise BadMessage(f"ring sums: ring {k} holds {sums[k]} counts, more than its {msg.pixels[k]} pixels give "
                             f"in {msg.frames_binned} frames at full scale", "counts")
    return sums


def msg_to_ring_bin(msg: RingSums, n_rings: int | None = None, outer_deg=None) -> RingBin:
    """RingBin from RingSums; BadMessage, before any conversion, if the arrays disagree, a stamp,
    index, duration or count is out of bounds, the sums are not n_rings (when given) or the outer
    radii are not outer_deg (the consumer's model, when given)."""
    n = len(msg.sums)
    if n == 0:
        raise BadMessage("ring sums: no rings", "rings")
    if not (len(msg.ring_inner_radius_deg) == len(msg.ring_outer_radius_deg) == n):
        raise BadMessage(f"ring sums: {n} sums but {len(msg.ring_inner_radius_deg)} inner and "
                         f"{len(msg.ring_outer_radius_deg)} outer radii", "radii")
    _check_radii(msg)
    _check_binning(msg)
    if n_rings is not None and n != n_rings:
        raise BadMessage(f"ring sums: {n} sums, expected {n_rings}", "rings")
    if outer_deg is not None:
        _check_geometry(msg, outer_deg)
    stamp_ns = check_stamp(msg.header.stamp)
    sums = _check_counts(msg, n)
    pixels = np.asarray(msg.pixels, dtype=np.int64) if len(msg.pixels) == n else np.zeros(n, dtype=np.int64)
    return RingBin(stamp_ns=stamp_ns, first_frame_index=int(msg.first_frame_index),
                   last_frame_index=int(msg.last_frame_index), frames_binned=int(msg.frames_binned),
                   integration_time_s=float(msg.integration_time_s), azimuth_rad=float(msg.aoa_azimuth_rad),
                   elevation_rad=float(msg.aoa_elevation_rad),
                   inner_deg=np.asarray(msg.ring_inner_radius_deg, dtype=float),
                   outer_deg=np.asarray(msg.ring_outer_radius_deg, dtype=float),
                   sums=sums, pixels=pixels, saturated=bool(msg.saturated), status=int(msg.status))


def estimate_to_msgs(est: Estimate, stamp_ns: int, window_start_ns: int,
                     frames_used: int, frame_id: str = ARRAY_FRAME_ID) -> tuple[TtiEstimate, TtiConfidence]:
    """The TtiEstimate and TtiConfidence pair for a tti_core estimate (same stamp, method, and
    frame_id: that of the data it came from)."""
    stamp = ns_to_stamp(stamp_ns)
    e = TtiEstimate(method=est.method, valid=bool(est.valid), status=int(est.status), message=est.message,
                    tti_s=float(est.tti_s), range_m=float(est.range_m),
                    closing_velocity_mps=float(est.velocity_mps), intensity_mw_sr=float(est.intensity_mw_sr),
                    atmosphere_index=int(est.atmosphere_index), iterations=int(est.iterations),
                    compute_time_s=float(est.compute_time_s), window_start=ns_to_stamp(window_start_ns),
                    frames_used=int(frames_used))
    e.header.stamp = stamp
    e.header.frame_id = frame_id
    c = TtiConfidence(method=est.method, standard_error_s=float(est.standard_error_s),
                      interval_lower_s=float(est.interval_lower_s), interval_upper_s=float(est.interval_upper_s),
                      interval_level=float(est.interval_level), confidence=float(est.confidence),
                      confidence_kind=int(est.confidence_kind), fit_cost=float(est.fit_cost))
    c.header = e.header
    return e, c


def msgs_to_estimate(e: TtiEstimate, c: TtiConfidence) -> Estimate:
    """The tti_core estimate carried by a TtiEstimate and its TtiConfidence (the inverse of estimate_to_msgs).

    BadMessage if a time field (TTI, standard error, interval ends) is finite yet beyond
    MAX_SECONDS, or a standard error is positive yet below MIN_STANDARD_ERROR_S: no estimator
    gives one, and arithmetic on it overflows (1e300 s squared, 1 / (1e-300 s)^2).
    NaN (not estimated) and inf (a one-sided interval, no precision) are what estimators send.
    An unknown status reads as BAD_INPUT, an unknown confidence kind as NONE.
    """
    for name, value in (("tti_s", e.tti_s), ("standard_error_s", c.standard_error_s),
                        ("interval_lower_s", c.interval_lower_s), ("interval_upper_s", c.interval_upper_s)):
        if math.isfinite(value) and abs(value) > MAX_SECONDS:
            raise BadMessage(f"{name} = {value:g} s, beyond {MAX_SECONDS:g} s", "estimate_value")
    if 0.0 < c.standard_error_s < MIN_STANDARD_ERROR_S:
        raise BadMessage(f"standard_error_s = {c.standard_error_s:g} s, below {MIN_STANDARD_ERROR_S:g} s",
                         "estimate_value")
    try:
        status = Status(e.status)
    except ValueError:
        status = Status.BAD_INPUT
    try:
        kind = ConfidenceKind(c.confidence_kind)
    except ValueError:
        kind = ConfidenceKind.NONE
    return Estimate(method=e.method, status=status, message=e.message, tti_s=e.tti_s, range_m=e.range_m,
                        velocity_mps=e.closing_velocity_mps, intensity_mw_sr=e.intensity_mw_sr,
                        atmosphere_index=e.atmosphere_index, iterations=e.iterations,
                        standard_error_s=c.standard_error_s, interval_lower_s=c.interval_lower_s,
                        interval_upper_s=c.interval_upper_s, interval_level=c.interval_level,
                        confidence=c.confidence, confidence_kind=kind, fit_cost=c.fit_cost,
                        compute_time_s=e.compute_time_s)
