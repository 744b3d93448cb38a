"""A simulated engagement as the uv_imager node and the demo take it: parameters or a YAML file.

A scenario file is a flat YAML mapping with any of the keys of `Scenario` (unknown keys are
refused, naming them), e.g.

    intensity_mw_sr: 50.0
    velocity_mps: 500.0
    start_range_m: 4500.0      # or start_tti_s: 9.0
    atmosphere: 5              # thesis table 3.1 preset; 0 = the explicit values below
    ozone_ppb: 40.0
    visibility_km: 23.0
    arena: rural
    azimuth_deg: 30.0
    elevation_deg: -10.0
    seed: 7
    stop_range_m: 150.0

Every value is validated with a message naming the key and its accepted range.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import yaml

from tti_core.validation import check_choice, check_int, check_range

ARENAS = ("rural", "desert", "maritime", "urban")
#: Pixels per sensor side and frame rates an imager may have: what the simulator accepts and what
#: the ring node takes from a frame (tti_ros.conversions checks incoming frames against these).
N_PIXELS_RANGE = (8, 2048)
FRAME_RATE_HZ_RANGE = (1.0, 1000.0)
#: Latest start of an engagement: its stamps (builtin_interfaces/Time, int32 seconds) must fit
#: 2**31 - 1 s with the longest engagement (start_tti_s 600 s, duration_s 3600 s) after it.
MAX_START_TIME_S = 2.0e9


@dataclass(frozen=True)
class Scenario:
    """Source, kinematics, atmosphere, sensor and run settings of one simulated engagement."""

    intensity_mw_sr: float = 50.0  # in-band radiant intensity (thesis test set: 5..500)
    velocity_mps: float = 500.0  # constant closing velocity
    start_range_m: float = 4500.0  # range at the end of the first frame
    start_tti_s: float = 0.0  # if > 0, sets the start range to velocity * start_tti_s
    atmosphere: int = 5  # preset 1..27 (thesis table 3.1), or 0 for the explicit values
    ozone_ppb: float = 40.0
    visibility_km: float = 23.0
    arena: str = "rural"
    altitude_m: float = 1500.0
    azimuth_deg: float = 0.0  # AOA, body frame (REP-103): from +x toward +y
    elevation_deg: float = 0.0  # up from the x-y plane
    n_pixels: int = 128  # per sensor side
    frame_rate_hz: float = 100.0
    seed: int = 1
    stop_range_m: float = 100.0  # the engagement ends when the range falls below this
    duration_s: float = 0.0  # if > 0, ends after this long at the latest
    psf_sigma_px: float = 0.6  # optics and crosstalk blur of the direct spot
    dark_counts_per_pixel_s: float = 0.0
    bit_depth: int = 16
    start_time_s: float = 1000.0  # header stamp of the first frame's start of integration

    def __post_init__(self):
        check_range("intensity_mw_sr", self.intensity_mw_sr, 0.0, 1e7, "mW/sr", low_inclusive=False)
        check_range("velocity_mps", self.velocity_mps, 0.0, 5000.0, "m/s", low_inclusive=False)
        check_range("start_range_m", self.start_range_m, 0.0, 50_000.0, "m", low_inclusive=False)
        check_range("start_tti_s", self.start_tti_s, 0.0, 600.0, "s")
        check_int("atmosphere", self.atmosphere, 0, 27)
        check_range("ozone_ppb", self.ozone_ppb, 0.0, 300.0, "ppb")
        check_range("visibility_km", self.visibility_km, 2.0, 300.0, "km")
        check_choice("arena", self.arena, ARENAS)
        check_range("altitude_m", self.altitude_m, 0.0, 11_000.0, "m")
        check_range("azimuth_deg", self.azimuth_deg, -180.0, 180.0, "deg")
        check_range("elevation_deg", self.elevation_deg, -90.0, 90.0, "deg")
        check_int("n_pixels", self.n_pixels, *N_PIXELS_RANGE)
        check_range("frame_rate_hz", self.frame_rate_hz, *FRAME_RATE_HZ_RANGE, "Hz")
        check_int("seed", self.seed, 0, 2**63 - 1)
        check_range("stop_range_m", self.stop_range_m, 0.0, 50_000.0, "m")
        check_range("duration_s", self.duration_s, 0.0, 3600.0, "s")
        check_range("psf_sigma_px", self.psf_sigma_px, 0.05, 10.0, "px")
        check_range("dark_counts_per_pixel_s", self.dark_counts_per_pixel_s, 0.0, 1e6, "counts/s")
        check_int("bit_depth", self.bit_depth, 8, 16)
        check_range("start_time_s", self.start_time_s, 0.0, MAX_START_TIME_S, "s")
        if self.start_range_m_effective <= self.stop_range_m:
            raise ValueError(f"start range {self.start_range_m_effective:g} m must exceed stop_range_m "
                             f"{self.stop_range_m:g} m")

    @property
    def start_range_m_effective(self) -> float:
        """Range at the end of the first frame [m]."""
        return self.velocity_mps * self.start_tti_s if self.start_tti_s > 0 else self.start_range_m

    @property
    def frame_period_s(self) -> float:
        return 1.0 / self.frame_rate_hz

    @property
    def n_frames(self) -> int:
        """Frames until the range falls below stop_range_m (or duration_s passes)."""
        span_s = (self.start_range_m_effective - self.stop_range_m) / self.velocity_mps
        if self.duration_s > 0:
            span_s = min(span_s, self.duration_s)
        return int(math.floor(span_s * self.frame_rate_hz + 1e-9)) + 1

    @property
    def atmosphere_label(self) -> str:
        """The atmosphere as a reader wants it: 'preset 5', or 'ozone 25 ppb, visibility 12 km, rural'."""
        if self.atmosphere:
            return f"preset {self.atmosphere}"
        return f"ozone {self.ozone_ppb:g} ppb, visibility {self.visibility_km:g} km, {self.arena}"

    def make_atmosphere(self):
        """The tti_core.physics.atmosphere.Atmosphere: the preset, or the explicit values."""
        from tti_core.physics.atmosphere import Atmosphere, preset
        if self.atmosphere:
            return preset(self.atmosphere)
        return Atmosphere(self.ozone_ppb, self.visibility_km, self.arena, self.altitude_m)

    def to_dict(self) -> dict:
        return asdict(self)

    def with_values(self, **values) -> "Scenario":
        return replace(self, **values)


KEYS = tuple(f.name for f in fields(Scenario))

#: What each key means, with its unit (parameter descriptions of the uv_imager node).
DESCRIPTIONS = {
    "intensity_mw_sr": "source in-band radiant intensity [mW/sr] (thesis test set: 5 to 500)",
    "velocity_mps": "constant closing velocity [m/s]",
    "start_range_m": "range at the end of the first frame [m]",
    "start_tti_s": "if > 0: time to intercept at the end of the first frame [s], overriding start_range_m",
    "atmosphere": "thesis table 3.1 preset 1..27, or 0 to use ozone_ppb, visibility_km, arena, altitude_m",
    "ozone_ppb": "ozone mixing ratio [ppb] (atmosphere 0)",
    "visibility_km": "visibility (meteorological range) [km] (atmosphere 0)",
    "arena": "aerosol arena: rural, desert, maritime or urban (atmosphere 0)",
    "altitude_m": "platform altitude [m] (atmosphere 0)",
    "azimuth_deg": "angle of arrival, azimuth from +x toward +y [deg]",
    "elevation_deg": "angle of arrival, elevation up from the x-y plane [deg]",
    "n_pixels": "pixels per side of each of the six sensors",
    "frame_rate_hz": "frame rate [Hz] (integration period = 1 / rate)",
    "seed": "noise seed: frame k draws from a generator seeded by (seed, k)",
    "stop_range_m": "the engagement ends when the range falls below this [m]",
    "duration_s": "if > 0: end after this long at the latest [s]",
    "psf_sigma_px": "Gaussian optics and crosstalk blur of the direct spot [pixel pitches]",
    "dark_counts_per_pixel_s": "dark counts per pixel per second",
    "bit_depth": "readout bit depth: pixels saturate at 2^bit_depth - 1",
    "start_time_s": "stamp of the first frame's start of integration [s]",
}


def scenario_from_mapping(mapping: dict, base: Scenario = Scenario()) -> Scenario:
    """A Scenario from a mapping of keys; unknown keys or bad values raise ValueError."""
    unknown = sorted(set(mapping) - set(KEYS))
    if unknown:
        raise ValueError(f"unknown scenario key(s): {', '.join(unknown)}; accepted: {', '.join(KEYS)}")
    types = {f.name: f.type for f in fields(Scenario)}
    values = {}
    for key, value in mapping.items():
        kind = types[key]
        if kind in ("float", float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        values[key] = value
    return replace(base, **values)


def load_scenario(path: str | Path, base: Scenario = Scenario()) -> Scenario:
    """Read a scenario YAML file (a flat mapping); errors name the file and the key."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f"scenario file {path}: cannot read it ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"scenario file {path}: expected a mapping of keys to values")
    if _holds_ros_parameters(data):
        raise ValueError(f"scenario file {path}: this is a ROS parameters file (ros__parameters), not a scenario "
                         f"file: give it to a node with --ros-args --params-file {path}")
    try:
        return scenario_from_mapping(data, base)
    except ValueError as err:
        raise ValueError(f"scenario file {path}: {err}") from None


def _holds_ros_parameters(data: dict) -> bool:
    """Whether a mapping is a ROS parameters file: node names down to `ros__parameters`."""
    return "ros__parameters" in data or any(isinstance(v, dict) and _holds_ros_parameters(v) for v in data.values())
