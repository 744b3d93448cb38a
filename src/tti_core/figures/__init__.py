"""Figures of the physics core: `tti-figures physics [--out docs/figures]`.

matplotlib is imported only inside this package (Agg backend), never by the library proper.
"""
from __future__ import annotations

import argparse
from pathlib import Path


def main(argv=None) -> int:
    """Dispatch `tti-figures <set> [--out DIR]`; the one set so far is `physics`."""
    parser = argparse.ArgumentParser(prog="tti-figures", description=__doc__.split("\n")[0])
    parser.add_argument("set", choices=["physics"], help="which figures to draw")
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), help="output directory")
    args = parser.parse_args(argv)
    from . import physics

    for path in physics.render_all(args.out):
        print(path)
    return 0
