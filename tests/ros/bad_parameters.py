"""The table of bad command-line values for test_bad_parameters: every node and runner
executable, every parameter, each refused value one row.

A row is (executable, arguments, word): `word` (usually the parameter's name) must appear in the
one line the executable prints. Node rows are --ros-args (`-p name:=value` as typed; `{tmp}`
placeholders are filled from the test's files, see `files`); runner rows are plain options.
"""
from __future__ import annotations

from pathlib import Path

#: executable -> (package, module:function of its console script)
EXECUTABLES = {
    "uv_imager": ("tti_sensor_sim", "tti_sensor_sim.uv_imager:main"),
    "aoa_rings": ("tti_estimator", "tti_estimator.aoa_rings:main"),
    "param_match": ("tti_estimator", "tti_estimator.param_match:main"),
    "curve_fit": ("tti_estimator", "tti_estimator.curve_fit:main"),
    "fusion": ("tti_estimator", "tti_estimator.fusion:main"),
    "tracker": ("tti_estimator", "tti_estimator.tracker:main"),
    "pipeline": ("tti_bringup", "tti_bringup.pipeline:main"),
    "demo": ("tti_bringup", "tti_bringup.demo:main"),
    "reference_bags": ("tti_bringup", "tti_bringup.reference_bags:main"),
}
RUNNERS = ("pipeline", "demo", "reference_bags")


def _p(node: str, *rules: str) -> list[tuple[str, list[str], str]]:
    """Rows of one parameter each: 'name:=value' -> (node, ['--ros-args', '-p', rule], name)."""
    return [(node, ["--ros-args", "-p", rule], rule.split(":=")[0]) for rule in rules]


#: uv_imager: every scenario key and run parameter out of range, of the wrong type, or empty.
UV_IMAGER = _p("uv_imager", *"""\
intensity_mw_sr:=0.0 intensity_mw_sr:=-5.0 intensity_mw_sr:=.nan intensity_mw_sr:=.inf intensity_mw_sr:=2e7
intensity_mw_sr:=50 intensity_mw_sr:=abc intensity_mw_sr:= velocity_mps:=0.0 velocity_mps:=6000.0 velocity_mps:=-.inf
start_range_m:=-1.0 start_range_m:=60000.0 start_tti_s:=-1.0 start_tti_s:=601.0 atmosphere:=28 atmosphere:=-1
atmosphere:=2.5 atmosphere:=x ozone_ppb:=-1.0 ozone_ppb:=301.0 visibility_km:=1.0 visibility_km:=301.0
arena:=moon arena:= arena:=5 altitude_m:=-1.0 altitude_m:=12000.0 azimuth_deg:=181.0 azimuth_deg:=-181.0
azimuth_deg:=.nan elevation_deg:=91.0 elevation_deg:=-90.5 n_pixels:=7 n_pixels:=2049 n_pixels:=0 n_pixels:=16.0
frame_rate_hz:=0.5 frame_rate_hz:=1001.0 seed:=-1 seed:=1.5 stop_range_m:=-1.0 duration_s:=-1.0
duration_s:=3601.0 psf_sigma_px:=0.0 psf_sigma_px:=11.0 dark_counts_per_pixel_s:=-1.0 bit_depth:=7 bit_depth:=17
start_time_s:=-1.0 start_time_s:=5e9 wait_for_subscribers:=-1 wait_for_subscribers:=101 wait_timeout_s:=-1.0
start_delay_s:=61.0 max_frames_ahead:=-1 qos_reliability:=sometimes qos_reliability:= realtime:=maybe
realtime:=2 lossless:=x stamp_from_clock:=1.0""".split()) + [
    ("uv_imager", ["--ros-args", "-p", "start_range_m:=100.0", "-p", "stop_range_m:=200.0"], "stop_range_m"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/missing.yaml"], "missing.yaml"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/a_directory"], "a_directory"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/garbage.yaml"], "garbage.yaml"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/list.yaml"], "list.yaml"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/unknown_key.yaml"], "unknown_key.yaml"),
    ("uv_imager", ["--ros-args", "-p", "scenario_file:={tmp}/bad_value.yaml"], "velocity_mps"),
]

AOA_RINGS = _p("aoa_rings", *"""\
ring_radii_deg:=[2.5,14.0,45.0,60.0] ring_radii_deg:=[2.5,14.0] ring_radii_deg:=[45.0] ring_radii_deg:=[14.0,2.5,45.0]
ring_radii_deg:=[-1.0,14.0,45.0] ring_radii_deg:=[2.5,14.0,181.0] ring_radii_deg:=[2.5,14.0,14.0]
ring_radii_deg:=[2.5,14.0,.nan] ring_radii_deg:=abc ring_radii_deg:=5.0 ring_radii_deg:=[1,2,3]
window_radius_deg:=0.0 window_radius_deg:=-1.0 window_radius_deg:=181.0 window_radius_deg:=.nan window_radius_deg:=10
frames_per_bin:=0 frames_per_bin:=1001 frames_per_bin:=2.5 aoa_frames:=0 aoa_frames:=1001 qos_reliability:=x
frame_silence_s:=-1.0 frame_silence_s:=601.0 frame_silence_s:=.nan frame_silence_s:=abc""".split())

PARAM_MATCH = _p("param_match", *"""\
method:= method:=nope method:=5 method:=Poisson window_length:=19 window_length:=21 window_length:=0
window_length:=20.0 qos_reliability:=best canonical_set_path:=5 worker_nice:=-1 worker_nice:=20
worker_nice:=1.5""".split()) + [
    ("param_match", ["--ros-args", "-p", "canonical_set_path:={tmp}/garbage.npz"], "canonical_set_path"),
    ("param_match", ["--ros-args", "-p", "canonical_set_path:={tmp}/a_directory"], "canonical_set_path"),
    ("param_match", ["--ros-args", "-p", "canonical_set_path:={tmp}/no_such_dir/set.npz"], "canonical_set_path"),
    ("param_match", ["--ros-args", "-p", "canonical_set_path:={tmp}/other.npz"], "canonical_set_path"),
]

CURVE_FIT = _p("curve_fit", *"""\
method:= method:=x method:=Profile window_length:=9 window_length:=10001 window_length:=x
publish_every_frames:=0 publish_every_frames:=10001 zeta:=0.4 zeta:=2.1 zeta:=.nan zeta:=1
local_average_below:=-1.0 local_average_below:=.inf qos_reliability:= method:=Continuous every_window:=maybe
aoa_grid_deg:=46.0 aoa_grid_deg:=-1.0 lag_frames:=0 lag_frames:=10001 canonical_set_path:=5
worker_nice:=20""".split()) + [
    ("curve_fit", ["--ros-args", "-p", "window_length:=150"], "window_length"),  # continuous takes 200
    ("curve_fit", ["--ros-args", "-p", "method:=hybrid", "-p", "publish_every_frames:=15"], "publish_every_frames"),
    ("curve_fit", ["--ros-args", "-p", "method:=hybrid", "-p", "canonical_set_path:={tmp}/a_directory"],
     "canonical_set_path"),
]

FUSION = _p("fusion", *"""\
method:= method:=joint method:=joint/thesis preset_prior_mass:=0.0 preset_prior_mass:=1.0 preset_prior_mass:=-0.1
preset_prior_mass:=.nan aoa_grid_deg:=-1.0 aoa_grid_deg:=46.0 aoa_grid_deg:=2 lag_frames:=0 lag_frames:=10001
qos_reliability:=x worker_nice:=-1""".split())

TRACKER = _p("tracker", *"""\
input:= input:=1x input:=~x input:={x} input:=a//b window_s:=0.0 window_s:=601.0 gate_sigma:=0.4
gate_sigma:=101.0 resets_after:=0 resets_after:=1001 aoa_jump_deg:=0.0 aoa_jump_deg:=181.0 lost_after_s:=0.0
lost_after_s:=601.0 publish_on_frames:=x""".split()) + [
    ("tracker", ["--ros-args", "-p", "input:=bad topic!"], "input"),
]

#: ROS arguments themselves malformed, or a parameter no node has (a typo).
ROS_ARGUMENTS = [
    ("curve_fit", ["--ros-args", "-p", ":=x"], "parameter override"),
    ("curve_fit", ["--ros-args", "-p", "method"], "parameter override"),
    ("fusion", ["--ros-args", "-p", "method:=[1,2"], "parameter override"),
    ("aoa_rings", ["--ros-args", "-r", "bad"], "remap"),
    ("tracker", ["--ros-args", "--params-file", "{tmp}/missing.yaml"], "--params-file"),
    ("tracker", ["--ros-args", "--params-file", "{tmp}/garbage.yaml"], "--params-file"),
    ("uv_imager", ["--ros-args", "--log-level", "bogus"], "log level"),
    ("param_match", ["--ros-args", "-e"], "enclave"),
    ("curve_fit", ["--ros-args", "-p", "mehtod:=thesis"], "mehtod"),
    ("tracker", ["--ros-args", "-p", "tracker:windows_s:=2.0"], "windows_s"),
    ("aoa_rings", ["--ros-args", "-p", "ring_radii:=[2.5,14.0,45.0]"], "ring_radii"),
    ("uv_imager", ["--ros-args", "--params-file", "{tmp}/params_bad_value.yaml"], "velocity_mps"),
]

PIPELINE = [
    ("pipeline", ["--scenario", "{tmp}/missing.yaml"], "missing.yaml"),
    ("pipeline", ["--scenario", "{tmp}/a_directory"], "a_directory"),
    ("pipeline", ["--scenario", "{tmp}/garbage.yaml"], "garbage.yaml"),
    ("pipeline", ["--scenario", "{tmp}/unknown_key.yaml"], "unknown_key.yaml"),
    ("pipeline", ["--set", "velocity_mps"], "--set"),
    ("pipeline", ["--set", "=5"], "--set"),
    ("pipeline", ["--set", "no_such_key=1"], "no_such_key"),
    ("pipeline", ["--set", "velocity_mps=-5"], "velocity_mps"),
    ("pipeline", ["--set", "velocity_mps=abc"], "velocity_mps"),
    ("pipeline", ["--set", "seed=[1"], "--set"),
    ("pipeline", ["--estimators", "nope"], "nope"),
    ("pipeline", ["--estimators", "param_match,,fusionn"], "fusionn"),
    ("pipeline", ["--record", "{tmp}/existing_bag"], "exists"),
    ("pipeline", ["--processes", "--record", "{tmp}/existing_bag"], "exists"),
    ("pipeline", ["--record", "/proc/x"], "/proc/x"),
    ("pipeline", ["--processes", "--record", "/proc/x/y"], "/proc/x/y"),
    ("pipeline", ["--record", ""], "--record"),
    ("pipeline", ["--bogus-flag"], "--bogus-flag"),
    ("pipeline", ["--fast", "extra_positional"], "extra_positional"),
    ("demo", ["--set", "intensity_mw_sr=0"], "intensity_mw_sr"),
    ("demo", ["--estimators", "track,nope"], "nope"),
    ("demo", ["--scenario", "{tmp}/missing.yaml"], "missing.yaml"),
    ("demo", ["--out", "{tmp}/existing_out"], "exists"),
    ("demo", ["--out", "/proc/x"], "/proc/x"),
    ("demo", ["--processes"], "--processes"),
    ("reference_bags", ["--bags", "{tmp}/garbage.yaml"], "garbage.yaml"),
    ("reference_bags", ["--bags", "/proc/x"], "/proc/x"),
    ("reference_bags", ["--chek"], "--chek"),
]

CASES = UV_IMAGER + AOA_RINGS + PARAM_MATCH + CURVE_FIT + FUSION + TRACKER + ROS_ARGUMENTS + PIPELINE
#: The values issue 25 found a traceback or silent acceptance with (rows of CASES): always run.
FROM_THE_ISSUE = {("param_match", "-p method:="), ("tracker", "-p input:=bad topic!"),
                  ("param_match", "-p canonical_set_path:={tmp}/garbage.npz"),
                  ("param_match", "-p canonical_set_path:={tmp}/a_directory"),
                  ("param_match", "-p canonical_set_path:={tmp}/no_such_dir/set.npz"),
                  ("aoa_rings", "-p ring_radii_deg:=[2.5,14.0,45.0,60.0]"),
                  ("pipeline", "--processes --record {tmp}/existing_bag")}


def key(case) -> tuple[str, str]:
    """(executable, its arguments after --ros-args, as typed)."""
    executable, args, _ = case
    return executable, " ".join(a for a in args if a != "--ros-args")


def files(tmp: Path) -> None:
    """The files the rows' {tmp} placeholders name."""
    (tmp / "a_directory").mkdir()
    (tmp / "existing_bag").mkdir()
    (tmp / "existing_out" / "bag").mkdir(parents=True)
    (tmp / "garbage.yaml").write_text("velocity_mps: [500\n  : :\n")
    (tmp / "garbage.npz").write_bytes(b"not a canonical set\x00\x01" * 50)
    (tmp / "list.yaml").write_text("- 1\n- 2\n")
    (tmp / "unknown_key.yaml").write_text("velocity_mps: 500.0\nwarp_factor: 9\n")
    (tmp / "bad_value.yaml").write_text("velocity_mps: -500.0\n")
    (tmp / "params_bad_value.yaml").write_text("uv_imager:\n  ros__parameters:\n    velocity_mps: -500.0\n")
    import numpy as np
    np.savez(tmp / "other.npz", something_else=np.arange(3))


def arguments(case, tmp: Path) -> list[str]:
    return [a.replace("{tmp}", str(tmp)) for a in case[1]]
