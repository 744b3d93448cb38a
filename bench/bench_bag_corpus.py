"""Outcomes of play's check and bag_recover over the seeded corpus of broken copies of a bag
(tests/ros/bag_corpus.py; the test asserts the branch's 0 tracebacks, hangs and silent wrong
outputs, this counts every outcome).

    scripts/run.sh python bench/bench_bag_corpus.py bags/ring_level
    scripts/run.sh python bench/bench_bag_corpus.py OLD_BAG --old-api --corpus DIR   # from a clone of an older main

Per variant: play is `refused` (one-line problems, or the old play's one-line refusal of a
directory without metadata.yaml), `exact` (every recorded message, once, unaltered),
`silent_wrong` (anything else with exit 0), `traceback` or `hang` (over 30 s); bag_recover is
`recovered` (only original messages written), `refused`, `silent_wrong` (an altered or repeated
message written, or nothing recovered with exit 0), `traceback` or `hang`. `--old-api` uses
only bag_topics, read_bag and recover_bag, which main had before the checked reader (b5c2787),
for the baseline; `--corpus DIR` reads variants written by an earlier run instead of making them.
Writes bench/results/bag_corpus[_LABEL].json.
"""
from __future__ import annotations

import argparse
import importlib
import signal
import sys
import tempfile
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "ros"))
from bench_results import machine, write  # noqa: E402

SEED = 25


class Hang(Exception):
    pass


def _alarm(*_):
    raise Hang()


def key(msg):
    return (msg.topic, msg.log_time_ns, msg.data)


def installed(msgtype: str) -> bool:
    try:
        package, _, name = msgtype.split("/")
        return hasattr(importlib.import_module(f"{package}.msg"), name)
    except (ValueError, ImportError):
        return False


def play_old(bag: Path, original) -> str:
    from tti_ros.bagio import bag_topics, read_bag
    if not (bag / "metadata.yaml").is_file():
        return "refused"
    topics = [t for t, (msgtype, _n, _q) in bag_topics(bag).items() if installed(msgtype)]
    return "exact" if [key(m) for m in read_bag(bag, topics)] == original else "silent_wrong"


def play_new(bag: Path, original) -> str:
    from tti_ros.bagio import BagError, open_bag
    try:
        checked = open_bag(bag)
    except BagError:
        return "refused"
    if checked.problems:
        return "refused"
    return "exact" if [key(m) for m in checked.messages()] == original else "silent_wrong"


def recover(bag: Path, out: Path, want: Counter, old_api: bool) -> str:
    from tti_ros.bagio import read_bag, recover_bag
    refusals = (OSError, ValueError)  # the old tool's one-line errors; BagError is a ValueError
    try:
        recover_bag(bag, out)
    except refusals:
        return "refused"
    if old_api:
        got = Counter(key(m) for m in read_bag(out))
    else:
        from tti_ros.bagio import open_bag
        got = Counter(key(m) for m in open_bag(out).messages(skip_damaged=True))
    return "silent_wrong" if (got - want) or not got else "recovered"


def guarded(fn, *args) -> str:
    signal.alarm(30)
    try:
        return fn(*args)
    except Hang:
        return "hang"
    except Exception:  # noqa: BLE001 - what is counted
        return "traceback"
    finally:
        signal.alarm(0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path, help="the intact bag the corpus is made from")
    parser.add_argument("--old-api", action="store_true", help="use only bag_topics/read_bag/recover_bag")
    parser.add_argument("--corpus", type=Path, help="variants already written (kind__name directories)")
    parser.add_argument("--label", default="")
    opts = parser.parse_args()
    signal.signal(signal.SIGALRM, _alarm)
    from tti_ros.bagio import read_bag
    original = [key(m) for m in read_bag(opts.bag)]
    tmp = Path(tempfile.mkdtemp())
    if opts.corpus is None:
        from bag_corpus import variants
        opts.corpus = tmp / "corpus"
        opts.corpus.mkdir()
        for kind, name, make in variants(opts.bag, SEED, 120, 100):
            make(opts.bag, opts.corpus / f"{kind}__{name}")
    play = play_old if opts.old_api else play_new
    totals = {"play": Counter(), "recover": Counter()}
    per_kind: dict[str, Counter] = {}
    for variant in sorted(opts.corpus.iterdir()):
        kind = variant.name.split("__")[0]
        outcomes = {"play": guarded(play, variant, original),
                    "recover": guarded(recover, variant, tmp / f"out_{variant.name}", Counter(original), opts.old_api)}
        for tool, outcome in outcomes.items():
            totals[tool][outcome] += 1
            per_kind.setdefault(kind, Counter())[f"{tool}_{outcome}"] += 1
    results = {"bag": str(opts.bag), "api": "old" if opts.old_api else "checked", "seed": SEED,
               "variants": sum(totals["play"].values()), "totals": {k: dict(v) for k, v in totals.items()},
               "per_kind": {k: dict(v) for k, v in per_kind.items()}, "machine": machine()}
    write("bag_corpus" + (f"_{opts.label}" if opts.label else ""), results)
    for tool, counts in totals.items():
        print(f"{tool}: {dict(counts)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
