"""Hostile messages for the subscriber fuzz test: seeded, fast, every field's edge values.

Three kinds, mixed in equal shares (`hostile`):
- structured random: every field drawn from a pool of edge values (0, -1, NaN, inf, 1e300, the
  largest integers of the field's type, sizes that disagree with each other);
- hostile streams: runs of messages that are continuous (frame indices and stamps follow on), so
  that an estimator's window fills and its estimator meets the data: sums of 1e15, random sums,
  zeros, one constant, the largest integers;
- byte flips: a good message serialized to CDR, one to eight bytes changed, deserialized again
  (a flip that no longer deserializes is what DDS would drop: another is drawn).
Messages are well-typed, as DDS delivers nothing else. Everything comes from one seeded
numpy Generator, so a failure is reproduced by its seed and index.
"""
from __future__ import annotations

import math

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate, UvFrame
from tti_ros.conversions import frame_to_msg, ns_to_stamp

U32, U64, I32 = 2**32 - 1, 2**64 - 1, 2**31 - 1
FLOATS = (0.0, -0.0, -1.0, 1e-300, 5e-324, 0.01, 0.1, 1.0, 1e9, 1e300, -1e300, math.nan, math.inf, -math.inf,
          1.7976931348623157e308)
INDICES = (0, 1, 9, 10, 2**40, 2**53 + 1, 2**63 - 1, 2**63, U64)
COUNTS = (0, 1, 10**15, 2**53 + 1, 2**63 - 1, 2**63, U64)
SECONDS = (0, 1, 5, I32, -1, -(2**31))
NANOS = (0, 1, 999_999_999, 10**9, U32)


class Source:
    """Draws from one seeded generator."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def pick(self, pool):
        return pool[int(self.rng.integers(len(pool)))]

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def float_(self, typical: float) -> float:
        return float(typical * self.rng.uniform(0.5, 2.0)) if self.chance(0.3) else self.pick(FLOATS)

    def int_(self, pool, high: int) -> int:
        return int(self.rng.integers(0, high, endpoint=True, dtype=np.uint64)) if self.chance(0.3) else self.pick(pool)

    def stamp(self, msg) -> None:
        msg.header.stamp.sec = self.pick(SECONDS) if self.chance(0.5) else int(self.rng.integers(0, 10**6))
        msg.header.stamp.nanosec = self.pick(NANOS) if self.chance(0.5) else int(self.rng.integers(0, 10**9))


def flipped_bytes(data: bytes, msg_type, src: Source):
    """The message of msg_type serialized as data, with 1 to 8 bytes changed (redrawn until it deserializes)."""
    while True:
        trial = bytearray(data)
        for _ in range(int(src.rng.integers(1, 9))):
            trial[int(src.rng.integers(len(trial)))] = int(src.rng.integers(256))
        try:
            return deserialize_message(bytes(trial), msg_type)
        except Exception:  # noqa: BLE001 - not deserializable: DDS would not deliver it
            continue


# ---- /uv/frame ----------------------------------------------------------------------------------

def good_frame(k: int, n: int = 8, counts=None) -> UvFrame:
    """A plausible frame k of six n x n sensors (a bright pixel on +x), stamped 10 ms apart."""
    if counts is None:
        counts = np.full((6, n, n), 2, dtype=np.uint16)
        counts[0, n // 2, n // 2] = 2000
    return frame_to_msg(counts, stamp_ns=10**9 + (k + 1) * 10**7, frame_index=k, integration_time_s=0.01,
                        bit_depth=16, saturated_pixels=0)


def random_frame(src: Source) -> UvFrame:
    msg = UvFrame(frame_index=src.int_(INDICES, U64), integration_time_s=src.float_(0.01),
                  bit_depth=src.pick((0, 1, 8, 12, 16, 17, 64, 255)), saturated_pixels=src.int_((0, U32), U32))
    src.stamp(msg)
    n = src.pick((0, 1, 7, 8, 9, 16, 65536, U32))
    for img in msg.images:
        img.height = src.pick((n, n, n + 1, 0, 65536, U32)) & U32
        img.width = src.pick((n, n, max(n - 1, 0), 0, 65536)) & U32
        img.encoding = src.pick(("mono16", "mono16", "mono8", "rgb8", "", "16UC1", "MONO16"))
        img.step = src.pick((2 * n, 2 * n, n, 0, 3, U32)) & U32
        img.is_bigendian = src.pick((0, 0, 1, 255))
        real = min(n, 32)
        img.data = src.rng.integers(0, 256, src.pick((2 * real * real, 0, 5, 2 * real * real + 2)),
                                    dtype=np.uint8).tobytes()
    return msg


def hostile_frames(src: Source, start: int, count: int) -> list[UvFrame]:
    """A continuous run of frames with hostile counts (saturated, random, one hot pixel, zeros)."""
    n = src.pick((8, 16))
    kind = src.pick(("full", "random", "zero", "hot"))
    duration = src.pick((0.01, 0.01, 0.01, 1e300, 1e-300))
    out = []
    for k in range(start, start + count):
        if kind == "full":
            counts = np.full((6, n, n), 65535, dtype=np.uint16)
        elif kind == "random":
            counts = src.rng.integers(0, 65536, (6, n, n), dtype=np.uint16)
        elif kind == "zero":
            counts = np.zeros((6, n, n), dtype=np.uint16)
        else:
            counts = np.zeros((6, n, n), dtype=np.uint16)
            counts[int(src.rng.integers(6)), int(src.rng.integers(n)), int(src.rng.integers(n))] = 65535
        msg = good_frame(k, n, counts)
        msg.integration_time_s = duration
        out.append(msg)
    return out


# ---- /uv/rings and /uv/window -------------------------------------------------------------------

def good_sums(k: int, n_rings: int, value: int = 200) -> RingSums:
    """Plausible sums k of a continuous stream: ring bins of 10 frames (3 rings) or window frames (1)."""
    frames = 10 if n_rings == 3 else 1
    inner, outer = ([0.0, 2.5, 14.0], [2.5, 14.0, 45.0]) if n_rings == 3 else ([0.0], [10.0])
    sums = [5 * value, 3 * value, value][:n_rings] if n_rings == 3 else [value]
    msg = RingSums(first_frame_index=frames * k, last_frame_index=frames * k + frames - 1, frames_binned=frames,
                   integration_time_s=0.01 * frames, ring_inner_radius_deg=inner, ring_outer_radius_deg=outer,
                   sums=sums, pixels=[20, 900, 8000][:n_rings] if n_rings == 3 else [300])
    msg.header.stamp = ns_to_stamp(10**9 + (k + 1) * frames * 10**7)
    return msg


def random_sums(src: Source, n_rings: int) -> RingSums:
    n = src.pick((n_rings, n_rings, 0, n_rings + 1, 4))
    radii = lambda m: [src.float_(10.0) for _ in range(m)]  # noqa: E731
    msg = RingSums(first_frame_index=src.int_(INDICES, U64), last_frame_index=src.int_(INDICES, U64),
                   frames_binned=src.int_((0, 1, 10, U32), U32), integration_time_s=src.float_(0.1),
                   aoa_azimuth_rad=src.pick((0.0, 0.0, 0.3, -math.pi, 4.0, math.nan, math.inf, 1e300)),
                   aoa_elevation_rad=src.pick((0.0, 0.0, -0.2, math.pi / 2, 2.0, math.nan, -math.inf)),
                   ring_inner_radius_deg=radii(src.pick((n, n, 1))), ring_outer_radius_deg=radii(n),
                   sums=[src.int_(COUNTS, U64) for _ in range(n)],
                   pixels=[src.int_((0, 1, U32), U32) for _ in range(src.pick((n, n, 0)))],
                   saturated=src.chance(0.2), status=src.pick((0, 0, 0, 1, 2, 255)))
    src.stamp(msg)
    return msg


def hostile_sums(src: Source, n_rings: int, start: int, count: int) -> list[RingSums]:
    """A continuous run of sums whose values no source gives: 1e15 (beyond what the pixels can
    count), random at a random scale, zero, constant, the largest integers, a geometric growth;
    a run in five has an impossible integration time throughout."""
    kind = src.pick(("1e15", "random", "random", "zero", "constant", "max", "growing"))
    scale = 10 ** int(src.rng.integers(1, 7))
    duration = src.pick((None, None, None, None, 1e300, 5e-324))
    out = []
    for k in range(start, start + count):
        msg = good_sums(k, n_rings)
        if kind == "1e15":
            sums = [10**15] * n_rings
        elif kind == "random":
            sums = [int(x) for x in src.rng.integers(0, scale, n_rings)]
        elif kind == "zero":
            sums = [0] * n_rings
        elif kind == "constant":
            sums = [777] * n_rings
        elif kind == "max":
            sums = [src.pick((2**63 - 1, 2**63, U64))] * n_rings
        else:
            sums = [int(50 * 1.5 ** (k - start))] * n_rings
        msg.sums = [min(int(s), U64) for s in sums]
        if duration is not None:
            msg.integration_time_s = duration
        out.append(msg)
    return out


def hostile_joint(runs: int, seed: int) -> list[tuple[str, RingSums]]:
    """(topic, message) of `runs` hostile runs of both streams over the same 210 frames, in frame
    order (a ring bin after its tenth window frame), each run of one kind in both: for the fusion
    node, whose joint estimator needs the two streams of the same frames."""
    out = []
    for run in range(runs):
        first = 1000 * (run + 1)
        rings = hostile_sums(Source([seed, run]), 3, first // 10, 21)
        window = hostile_sums(Source([seed, run]), 1, first, 210)
        for f, frame in enumerate(window):
            out.append(("/uv/window", frame))
            if f % 10 == 9:
                out.append(("/uv/rings", rings[f // 10]))
    return out


# ---- /tti/<family>/estimate and /confidence ----------------------------------------------------

def good_pair(k: int, tti_s: float = 8.0) -> tuple[TtiEstimate, TtiConfidence]:
    """A valid estimate k of a 10 Hz estimator closing at constant velocity (TTI falling 0.1 s a bin)."""
    stamp = ns_to_stamp(10**9 + (k + 1) * 10**8)
    e = TtiEstimate(method="joint/poisson", valid=True, status=TtiEstimate.STATUS_OK, tti_s=tti_s - 0.1 * k,
                    range_m=4000.0, closing_velocity_mps=500.0, intensity_mw_sr=50.0, atmosphere_index=5,
                    frames_used=20)
    c = TtiConfidence(method="joint/poisson", standard_error_s=0.3, interval_lower_s=e.tti_s - 0.5,
                      interval_upper_s=e.tti_s + 0.5, interval_level=0.9, confidence=0.8,
                      confidence_kind=TtiConfidence.CONFIDENCE_POSTERIOR_20PCT)
    e.header.stamp = c.header.stamp = stamp
    return e, c


def random_pair(src: Source) -> tuple[TtiEstimate, TtiConfidence]:
    e = TtiEstimate(method=src.pick(("joint/poisson", "", "x" * 1000)), valid=src.chance(0.7),
                    status=src.pick((0, 0, 8, 9, 10, 1, 5, 11, 255)), tti_s=src.float_(5.0),
                    range_m=src.float_(2000.0), closing_velocity_mps=src.float_(500.0),
                    intensity_mw_sr=src.float_(50.0), atmosphere_index=src.pick((5, -1, 0, 28, I32, -(2**31))),
                    iterations=src.int_((0, U32), U32), compute_time_s=src.float_(0.001),
                    frames_used=src.int_((0, 20, U32), U32))
    c = TtiConfidence(method=e.method, standard_error_s=src.float_(0.3), interval_lower_s=src.float_(4.0),
                      interval_upper_s=src.float_(6.0), interval_level=src.float_(0.9),
                      confidence=src.float_(0.5), confidence_kind=src.pick((0, 1, 2, 3, 255)),
                      fit_cost=src.float_(60.0))
    src.stamp(e)
    c.header.stamp = e.header.stamp if src.chance(0.7) else c.header.stamp
    return e, c


# ---- the mixed stream --------------------------------------------------------------------------

def _bases(kind: str) -> list[tuple[bytes, type]]:
    """Good messages of kind, serialized once, for the byte flips."""
    if kind == "frame":
        msgs = [good_frame(k, n) for k in range(4) for n in (8, 16)]
    elif kind in ("rings", "window"):
        msgs = [good_sums(k, 3 if kind == "rings" else 1) for k in range(8)]
    else:
        msgs = [good_pair(k)[0 if kind == "estimate" else 1] for k in range(8)]
    return [(serialize_message(m), type(m)) for m in msgs]


def hostile(kind: str, count: int, seed: int) -> list:
    """count hostile messages of kind ('frame', 'rings', 'window', 'estimate', 'confidence'), a
    third structured random, a third in hostile continuous runs, a third byte-flipped."""
    src = Source(seed)
    bases = _bases(kind)
    out: list = []
    k = 0
    while len(out) < count:
        share = len(out) * 3 // count  # 0: random, 1: streams, 2: flips
        k += 1
        if kind == "frame":
            if share == 0:
                out.append(random_frame(src))
            elif share == 1:
                out.extend(hostile_frames(src, 10 * k, 12))
            else:
                out.append(flipped_bytes(*src.pick(bases), src))
        elif kind in ("rings", "window"):
            n_rings = 3 if kind == "rings" else 1
            if share == 0:
                out.append(random_sums(src, n_rings))
            elif share == 1:
                out.extend(hostile_sums(src, n_rings, 25 * k, 21 if n_rings == 3 else 210))
            else:
                out.append(flipped_bytes(*src.pick(bases), src))
        else:
            index = 0 if kind == "estimate" else 1
            if share == 0:
                out.append(random_pair(src)[index])
            elif share == 1:
                out.append(good_pair(k, tti_s=src.float_(8.0))[index])
            else:
                out.append(flipped_bytes(*src.pick(bases), src))
    return out[:count]
