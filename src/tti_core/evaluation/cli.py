"""tti-eval: run an evaluation campaign, write a case set, or build the report.

  tti-eval run (--cases FILE | --set NAME) [--where COL=V1,V2 ...] [--reps N]
               [--estimators K1,K2] [--path fast|full] [--workers N | --scheduler ADDR]
               [--out DIR] [--checkpoint] [--no-progress]
  tti-eval cases --set NAME [--where ...] [--reps N] --out FILE
  tti-eval report --thesis DIR [--offgrid DIR] [--full DIR] [--joint DIR] [--bench FILE] [--out DIR]
  tti-eval list

Bad input (a cases file with an unknown column, a value out of range, no rows; an unknown
estimator or set) prints one line naming the row and the column and exits with status 2. A
campaign that stops (a worker process died, the dask scheduler cannot be reached) prints one line
on what happened and how far it got, writes no results, and exits with status 1; with
--checkpoint the same command resumes it.
The formats are documented in docs/evaluation.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .cases import NAMED_SETS, CaseError, named_set, read_cases, select, with_reps, write_cases
from .estimators import DEFAULT_KEYS, ESTIMATORS
from .metrics import group, pool
from .runner import CampaignError

BAD_INPUT = 2
#: Exit status of a campaign that stopped (a worker died, no scheduler): the checkpoint resumes it.
CAMPAIGN_STOPPED = 1


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tti-eval", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def case_options(p, required_out: bool):
        source = p.add_mutually_exclusive_group(required=True)
        source.add_argument("--cases", type=Path, help="cases CSV (docs/evaluation.md)")
        source.add_argument("--set", choices=sorted(NAMED_SETS), help="a named case set")
        p.add_argument("--where", action="append", default=[], metavar="COL=V1,V2",
                       help="keep the cases whose COL is one of the values (repeatable)")
        p.add_argument("--reps", type=int, default=None, help="repetitions for every estimator (overrides)")
        p.add_argument("--out", type=Path, required=required_out, default=None if required_out else Path("eval-out"))

    run = sub.add_parser("run", help="evaluate estimators on a set of cases")
    case_options(run, required_out=False)
    run.add_argument("--estimators", default=",".join(DEFAULT_KEYS),
                     help=f"comma-separated keys (default {','.join(DEFAULT_KEYS)}; all: {','.join(ESTIMATORS)})")
    run.add_argument("--path", choices=("fast", "full"), default="fast",
                     help="fast: Poisson draws from the noiseless means; full: rendered images and the rings code")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    where.add_argument("--scheduler", default=None, help="dask.distributed scheduler address, e.g. tcp://host:8786")
    run.add_argument("--checkpoint", action="store_true",
                     help="keep finished chunks in OUT/chunks and reuse them when the same run is started again")
    run.add_argument("--no-progress", action="store_true")
    cases = sub.add_parser("cases", help="write a named set (or a selection of it) as a cases CSV")
    case_options(cases, required_out=True)
    report = sub.add_parser("report", help="write figures and summary.md from campaign directories")
    report.add_argument("--thesis", type=Path, required=True, help="output directory of `run --set thesis`")
    report.add_argument("--offgrid", type=Path, default=None, help="output directory of `run --set offgrid`")
    report.add_argument("--full", type=Path, default=None,
                        help="output directory of a `run --path full` on cases of the thesis set (fast vs full)")
    report.add_argument("--bench", type=Path, default=None, help="bench/results/eval.json (steady-state costs)")
    report.add_argument("--joint", type=Path, default=None,
                        help="output directory of a run with the joint estimator (e.g. --set thesis-small)")
    report.add_argument("--out", type=Path, default=Path("docs/results"))
    sub.add_parser("list", help="list the estimators and the named sets")
    return parser


def _load(args) -> tuple[list, str]:
    cases = read_cases(args.cases) if args.cases else named_set(args.set)
    cases = with_reps(select(cases, args.where), args.reps)
    if not cases:
        raise CaseError(f"--where {' '.join(args.where)}: no case matches")
    return cases, str(args.cases) if args.cases else args.set


def summary_lines(rows: list[dict], timing: dict) -> list[str]:
    """One line per estimator: pooled availability, rms, rms/CRLB, coverage, cost."""
    lines = [f"{'estimator':14s} {'cases':>6s} {'valid':>7s} {'rms s':>8s} {'rms/CRLB':>9s} {'coverage':>9s} "
             f"{'conf':>6s} {'ms/call':>8s}"]
    for (key,), members in group(rows, "estimator").items():
        p = pool(members)
        cost = timing.get("estimators", {}).get(key, {}).get("ms_per_call", math.nan)
        lines.append(f"{key:14s} {p['cases']:6d} {p['valid_fraction']:7.1%} {p['rms_s']:8.3f} "
                     f"{p['median_rms_over_crlb']:9.2f} {p['coverage']:9.1%} {p['mean_confidence']:6.2f} {cost:8.2f}")
    return lines


def _run(args) -> int:
    from tti_core.physics.scattering_tables import physics_hash

    from .results import write_campaign
    from .runner import run

    keys = [k.strip() for k in args.estimators.split(",") if k.strip()]
    unknown = [k for k in keys if k not in ESTIMATORS]
    if unknown or not keys:
        raise CaseError(f"--estimators: unknown key {unknown[0] if unknown else '(none)'!r}; "
                        f"accepted: {', '.join(ESTIMATORS)}")
    cases, source = _load(args)
    physics = physics_hash()  # of the tables the workers will load
    campaign = run(cases, keys, path=args.path, workers=args.workers, scheduler=args.scheduler,
                   progress=not args.no_progress, checkpoint=args.out / "chunks" if args.checkpoint else None)
    meta = {"source": source, "where": args.where, "reps_override": args.reps, "estimators": keys,
            "path": args.path, "cases": len(cases), "physics_hash": physics}
    paths = write_campaign(campaign, args.out, meta)
    timing = {"estimators": {k: {"ms_per_call": 1e3 * campaign.seconds[k] / max(campaign.calls[k], 1)}
                             for k in campaign.seconds}}
    print("\n".join(summary_lines(campaign.rows, timing)))
    resumed = f" ({campaign.resumed_chunks} of {campaign.chunks} chunks reloaded)" if campaign.resumed_chunks else ""
    print(f"{len(cases)} cases in {campaign.wall_s:.1f} s on {campaign.workers} worker(s){resumed}; wrote "
          + ", ".join(str(p) for p in paths))
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "cases":
            cases, _ = _load(args)
            print(f"wrote {len(cases)} cases to {write_cases(cases, args.out)}")
            return 0
        if args.command == "report":
            from .report import build_report

            for path in build_report(args.thesis, args.offgrid, args.out, args.full, args.bench, args.joint):
                print(f"wrote {path}")
            return 0
        for key, est in ESTIMATORS.items():
            print(f"estimator {key:14s} {est.stream:7s} {est.method:32s} {est.label}")
        for name, build in NAMED_SETS.items():
            print(f"set {name:14s} {build.__doc__.splitlines()[0]}")
        return 0
    except (CaseError, FileNotFoundError) as err:
        print(f"tti-eval: error: {err}", file=sys.stderr)
        return BAD_INPUT
    except CampaignError as err:
        print(f"tti-eval: stopped: {err}", file=sys.stderr)
        return CAMPAIGN_STOPPED


if __name__ == "__main__":
    raise SystemExit(main())
