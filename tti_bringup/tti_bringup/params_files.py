"""The ROS parameters files of every node, written from the nodes' own parameter tables.

    python -m tti_bringup.params_files            # rewrite <package>/config/<node>.params.yaml
    python -m tti_bringup.params_files --check    # exit 1 and name the files that are not current

Each node's file holds every parameter it declares, at its default, with its description, under
`/**: ros__parameters:` (it applies to the node it is given to, whatever its name or namespace);
setup.py installs them into share/<package>/config/. Copy one, change what you need and pass it
with `--ros-args --params-file FILE`. Scenario files (the engagement, `-p scenario_file:=`) are
another kind of file: share/tti_sensor_sim/scenarios/.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tti_ros.parameters import params_file_text

#: Where the packages' sources are: this file is <repository>/tti_bringup/tti_bringup/params_files.py.
REPOSITORY = Path(__file__).resolve().parents[2]


def node_tables() -> dict[tuple[str, str], list]:
    """(package, executable) -> the node's parameter table, in declaration order."""
    from tti_bringup import play, record
    from tti_estimator import aoa_rings, curve_fit, fusion, param_match, tracker
    from tti_estimator.window_node import COMMON_PARAMS
    from tti_sensor_sim import uv_imager

    return {
        ("tti_sensor_sim", "uv_imager"): uv_imager.SCENARIO_PARAMS + uv_imager.RUN_PARAMS,
        ("tti_estimator", "aoa_rings"): aoa_rings.PARAMS,
        ("tti_estimator", "param_match"): param_match.PARAMS + COMMON_PARAMS,
        ("tti_estimator", "curve_fit"): curve_fit.PARAMS + COMMON_PARAMS,
        ("tti_estimator", "fusion"): fusion.PARAMS,
        ("tti_estimator", "tracker"): tracker.PARAMS,
        ("tti_bringup", "record"): record.PARAMS,
        ("tti_bringup", "play"): play.PARAMS,
    }


def file_name(executable: str) -> str:
    return f"{executable}.params.yaml"


def expected_files(root: Path = REPOSITORY) -> dict[Path, str]:
    """Source path -> the text it must hold."""
    return {root / package / "config" / file_name(executable): params_file_text(package, executable, table)
            for (package, executable), table in node_tables().items()}


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="params_files", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a file is not current")
    parser.add_argument("--root", default=str(REPOSITORY), help="the repository (default: this source tree)")
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    stale = []
    for path, text in expected_files(Path(opts.root)).items():
        if path.is_file() and path.read_text() == text:
            continue
        stale.append(path)
        if not opts.check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
    for path in stale:
        print(f"{'not current' if opts.check else 'written'}: {path}")
    return 1 if opts.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
