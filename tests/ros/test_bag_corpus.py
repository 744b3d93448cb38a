"""The bag tools against a seeded corpus of broken copies of bags/ring_level (issue 25): cut
files, flipped bytes, metadata.yaml faults, a file listed twice, wrong types, names, schema
names and encodings. Over every variant: no traceback, no hang, and no silent wrong output:

- play (bagio.open_bag, what play checks before its first message) either refuses the bag with
  one-line problems, or replays exactly the original messages, each once;
- with skip_damaged it replays only original messages, unaltered, each at most once;
- bag_info exits 0 exactly when play would replay the bag, 1 otherwise;
- bag_recover writes only original messages, and every message of every chunk that ends before
  a cut; or refuses with one line.

`make test` runs every metadata and schema variant and a seeded sample of cuts and flips; the
full corpus (about 280 variants) is @slow.
"""
import contextlib
import io
import signal
from collections import Counter
from pathlib import Path

import pytest

from bag_corpus import variants
from tti_bringup import bag_info, bag_recover
from tti_ros import mcap_scan
from tti_ros.bagio import BagError, open_bag

BAG = Path(__file__).resolve().parents[2] / "bags" / "ring_level"
SEED = 25
HANG_S = 30


def key(msg):
    return (msg.topic, msg.log_time_ns, msg.data)


@pytest.fixture(scope="module")
def original():
    bag = open_bag(BAG)
    assert not bag.problems, bag.problems
    messages = [key(m) for m in bag.messages()]
    assert len(messages) == sum(t.info.message_count for t in bag.topics.values()) > 2000
    return messages


class Hang(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds):
    def on_alarm(*_):
        raise Hang()
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def chunk_ends(mcap: Path) -> list[tuple[int, int]]:
    """(end offset, messages) of each chunk of the intact file, message indexes included."""
    scan = mcap_scan.scan(mcap)
    offsets = [c.offset for c in scan.chunks] + [scan.size]
    return [(offsets[k + 1], sum(c.counts.values())) for k, c in enumerate(scan.chunks)]


def judge(kind, name, make, original, tmp_path) -> list[str]:
    """Every wrong behaviour of the tools on one variant (empty: all good)."""
    wrong = []
    src = tmp_path / name
    make(BAG, src)
    want = Counter(original)
    try:
        with time_limit(HANG_S):
            try:
                bag = open_bag(src)
            except BagError as err:
                bag = None
                assert "\n" not in str(err)
            if bag is not None and not bag.problems:
                got = [key(m) for m in bag.messages()]
                if got != original:
                    wrong.append(f"silent wrong output: replayed {len(got)} messages, not the {len(original)} recorded")
            if bag is not None:
                if any("\n" in p for p in bag.problems):
                    wrong.append("a problem of more than one line")
                skipped = Counter(key(m) for m in bag.messages(skip_damaged=True))
                if skipped - want:
                    wrong.append(f"skip_damaged replayed {sum((skipped - want).values())} altered or repeated messages")
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                code = bag_info.main([str(src)])
            if code != (0 if bag is not None and not bag.problems else 1):
                wrong.append(f"bag_info exit code {code} for a bag play {'refuses' if code == 0 else 'replays'}")
            out = tmp_path / f"{name}_recovered"
            err = io.StringIO()
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                code = bag_recover.main([str(src), str(out)])
            if code == 0:
                recovered = open_bag(out)
                if recovered.problems:
                    wrong.append(f"bag_recover wrote a bag with problems: {recovered.problems[0]}")
                got = Counter(key(m) for m in recovered.messages(skip_damaged=True))
                if got - want:
                    wrong.append(f"bag_recover wrote {sum((got - want).values())} altered or repeated messages")
                if kind == "cut":
                    cut = next(src.glob("*.mcap")).stat().st_size
                    due = sum(n for end, n in chunk_ends(next(BAG.glob("*.mcap"))) if end <= cut)
                    if sum(got.values()) < due:
                        wrong.append(f"bag_recover recovered {sum(got.values())} of the {due} messages in complete chunks")
            elif code == 1:
                if err.getvalue().count("\n") != 1:
                    wrong.append("bag_recover refused with more than one line")
            else:
                wrong.append(f"bag_recover exit code {code}")
    except Hang:
        wrong.append(f"hang: over {HANG_S} s")
    except Exception as exc:  # noqa: BLE001 - the corpus counts every traceback
        wrong.append(f"traceback: {type(exc).__name__}: {exc}")
    return wrong


def run_corpus(original, tmp_path, n_cuts, n_flips, sample=None):
    corpus = variants(BAG, SEED, n_cuts, n_flips)
    failures = {}
    for kind, name, make in corpus:
        if sample is not None and kind in ("cut", "flip") and name not in sample:
            continue
        wrong = judge(kind, name, make, original, tmp_path)
        if wrong:
            failures[name] = wrong
    return corpus, failures


def test_the_reference_bag_is_fully_checked():
    """The corpus means something only if every part of the bag is covered by a CRC."""
    scan = mcap_scan.scan(next(BAG.glob("*.mcap")))
    assert scan.chunks and all(c.verified for c in scan.chunks)
    assert scan.data_crc_checked and scan.summary_crc_checked and len(scan.chunks) >= 4


def test_seeded_sample_of_the_corpus(original, tmp_path):
    """Every metadata and schema fault, and 16 cuts and 16 flips drawn from the seeded corpus."""
    import random
    corpus = variants(BAG, SEED, 120, 100)
    rng = random.Random(SEED)
    sample = set(rng.sample([n for k, n, _ in corpus if k == "cut"], 16) +
                 rng.sample([n for k, n, _ in corpus if k == "flip"], 16))
    _, failures = run_corpus(original, tmp_path, 120, 100, sample)
    assert not failures, "\n".join(f"{n}: {w}" for n, w in list(failures.items())[:20])


@pytest.mark.slow
def test_full_corpus(original, tmp_path):
    corpus, failures = run_corpus(original, tmp_path, 120, 100)
    assert len(corpus) >= 276
    assert not failures, f"{len(failures)} of {len(corpus)}:\n" + "\n".join(
        f"{n}: {w}" for n, w in list(failures.items())[:30])


def test_a_damaged_length_mid_file_loses_no_chunk(original, tmp_path):
    """A flipped byte in a chunk's length makes the rest of the data section unreadable in
    sequence; the summary (its CRC intact) says where every chunk is, and each still passes its
    own CRC: bag_recover rewrites every message, play refuses the bag."""
    import shutil
    from tti_ros.bagio import recover_bag
    bag = tmp_path / "bag"
    shutil.copytree(BAG, bag)
    mcap = next(bag.glob("*.mcap"))
    chunk = mcap_scan.scan(mcap).chunks[len(mcap_scan.scan(mcap).chunks) // 3]
    data = bytearray(mcap.read_bytes())
    data[chunk.offset + 8] ^= 0x40  # the high byte of the record length: the record "runs past the end"
    mcap.write_bytes(bytes(data))
    assert any("runs past the end" in p for p in open_bag(bag).problems)
    result = recover_bag(bag, tmp_path / "new")
    assert not result.lost and [key(m) for m in open_bag(tmp_path / "new").messages()] == original
