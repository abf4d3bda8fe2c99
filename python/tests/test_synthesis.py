"""labial.Synthesizer against `labial synth`: the same trajectories to the last bit."""

import csv
import io
import logging
import threading
import time

import h5py
import numpy as np
import pytest

import labial
from conftest import fresh_phonemize

# Every option of the command with its flag: (Python options, command-line flags).
OPTION_CASES = [
    ({}, []),
    (
        {"rate": 100.0, "speech_rate": 1.3, "hyperarticulation": 1.2},
        ["--rate", "100", "--speech-rate", "1.3", "--hyper", "1.2"],
    ),
    ({"adaptation": False}, ["--no-adaptation"]),
    ({"method": "bobyqa"}, ["--adaptation-method", "bobyqa"]),
    ({"model": "paper"}, ["--model", "paper"]),
    ({"model": "dominance"}, ["--model", "dominance"]),
    ({"model": "window"}, ["--model", "window"]),
]


def cli_synth(cli, tmp_path, refset, source, flags):
    """The command's CSV text and its HDF5 trajectories (full doubles) for the same input."""
    csv_path, h5_path = tmp_path / "traj.csv", tmp_path / "traj.h5"
    for out in (csv_path, h5_path):
        cli("synth", "--refset", refset, *source, "--out", out, *flags)
    with h5py.File(h5_path, "r") as f:
        (item,) = f["items"].keys()
        values = f["items"][item]["params"][()]
    return csv_path.read_text(), values


def parse_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["time_s", "LA", "PR", "ST", "JA"]
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def same_bits(a, b):
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def csv_like_cli(out):
    """The module's arrays printed as synthesis/trajectory_io.cc prints them ({:.6f}, nan)."""
    lines = ["time_s,LA,PR,ST,JA"]
    for f in range(len(out["time_s"])):
        cells = [f"{out['time_s'][f]:.6f}"]
        for p in ("LA", "PR", "ST", "JA"):
            v = out[p][f]
            cells.append(f"{v:.6f}" if np.isfinite(v) else "nan")
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def check_equal_to_cli(out, text, values):
    for i, p in enumerate(("LA", "PR", "ST", "JA")):
        assert same_bits(out[p], values[:, i]), p
    # The CSV: the same text, and the parsed CSV equals the arrays as the CSV prints them.
    assert csv_like_cli(out) == text
    parsed = parse_csv(text)
    for name in parsed:
        printed = np.array([float(f"{v:.6f}") for v in out[name]])
        assert same_bits(parsed[name], printed), name


@pytest.mark.parametrize("options,flags", OPTION_CASES)
def test_synthesize_equals_cli_bit_for_bit(cli, corpus, refset_path, tmp_path, options, flags):
    refset = labial.ReferenceSet(refset_path)
    synthesizer = labial.Synthesizer(refset, **options)
    annotations = sorted((corpus / "ann").glob("*.TextGrid"))
    if options:  # every annotation as given, two with each option
        annotations = [corpus / "ann" / "s001.TextGrid", corpus / "ann" / "vccv_isty.TextGrid"]
    for annotation in annotations:
        text, values = cli_synth(cli, tmp_path, refset_path, ["--in", annotation], flags)
        out = synthesizer.synthesize(labial.read_annotation(annotation))
        check_equal_to_cli(out, text, values)
        assert synthesizer.to_csv(labial.read_annotation(annotation, lang="fr")) == text


def test_synthesize_text_equals_cli(cli, refset_path, tmp_path):
    sentence = "Le petit chat boit du lait."
    text, values = cli_synth(cli, tmp_path, refset_path, ["--text", sentence], [])
    out = labial.Synthesizer(labial.ReferenceSet(refset_path)).synthesize(
        fresh_phonemize(sentence, "fr"))
    check_equal_to_cli(out, text, values)


def test_bit_comparison_fails_on_one_ulp(cli, corpus, refset_path, tmp_path):
    annotation = corpus / "ann" / "s001.TextGrid"
    text, values = cli_synth(cli, tmp_path, refset_path, ["--in", annotation], [])
    out = labial.Synthesizer(labial.ReferenceSet(refset_path)).synthesize(
        labial.read_annotation(annotation))
    out["LA"][5] = np.nextafter(out["LA"][5], np.inf)
    with pytest.raises(AssertionError):
        check_equal_to_cli(out, text, values)


def test_result_arrays_are_views_not_copies(refset_path, corpus):
    out = labial.Synthesizer(labial.ReferenceSet(refset_path)).synthesize(
        labial.read_annotation(corpus / "ann" / "s001.TextGrid"))
    assert set(out) == {"time_s", "LA", "PR", "ST", "JA"}
    for p in ("LA", "PR", "ST", "JA"):
        assert out[p].dtype == np.float64 and out[p].flags.c_contiguous
        assert not out[p].flags.owndata and out[p].base is not None
    # The four parameters are columns of one synthesised matrix, held by one owner.
    assert out["LA"].base is out["JA"].base
    assert len(out["time_s"]) == len(out["LA"]) > 0


def test_unknown_option_is_a_type_error(refset_path):
    refset = labial.ReferenceSet(refset_path)
    with pytest.raises(TypeError, match="unexpected keyword argument 'speed'"):
        labial.Synthesizer(refset, speed=2.0)
    with pytest.raises(TypeError, match="rate"):
        labial.Synthesizer(refset, rate="fast")


def test_option_out_of_range_is_a_value_error(refset_path):
    refset = labial.ReferenceSet(refset_path)
    with pytest.raises(ValueError, match="out of range"):
        labial.Synthesizer(refset, rate=-1.0)
    with pytest.raises(labial.UsageError, match="method='lbfgs'"):
        labial.Synthesizer(refset, method="lbfgs")


def test_unknown_phone_names_its_place(refset_path):
    synthesizer = labial.Synthesizer(labial.ReferenceSet(refset_path))
    phones = [(0.0, 0.1, "a"), (0.1, 0.2, "p"), (0.2, 0.3, "Xq"), (0.3, 0.4, "a")]
    with pytest.raises(labial.DataError, match="interval 3 of tier \"phones\".*'Xq'"):
        synthesizer.synthesize(phones)
    with pytest.raises(TypeError, match=r"phones\[1\]"):
        synthesizer.synthesize([(0.0, 0.1, "a"), (0.1, "late", "p")])


def runs_beside(call):
    """Whether Python code in this thread kept running while `call` ran in another one: the time
    this loop was stepping (steps less than 10 ms apart), against the call's duration. A call
    that holds the GIL stops the loop for all of its duration but a switch interval (5 ms); one
    that releases it leaves the loop running, if slowed by the machine's other work (the call's
    own threads, other tests: a threshold on the longest pause failed under such load)."""
    # Silenced: a message forwarded to logging runs Python code, where the GIL changes hands.
    logger = logging.getLogger("labial")
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)
    duration = {}

    def work():
        start = time.perf_counter()
        call()
        duration["s"] = time.perf_counter() - start

    thread = threading.Thread(target=work)
    stepping, last = 0.0, time.perf_counter()
    thread.start()
    while thread.is_alive():
        now = time.perf_counter()
        if now - last < 0.01:
            stepping += now - last
        last = now
    thread.join()
    logger.setLevel(level)
    assert duration["s"] > 0.2, "the call was too short to tell"
    return stepping > 0.1 * duration["s"]


def test_synthesize_releases_the_gil(refset_path, corpus):
    synthesizer = labial.Synthesizer(labial.ReferenceSet(refset_path), method="bobyqa")
    sentence = labial.read_annotation(corpus / "ann" / "s001.TextGrid")
    span = sentence[-1][1]
    # One long call: the sentence 40 times over.
    phones = [(a + k * span, b + k * span, p) for k in range(40) for a, b, p in sentence]
    assert runs_beside(lambda: synthesizer.synthesize(phones))
    # And the check tells: sorting a long list holds the GIL all along (2 million numbers sorted
    # in 0.18 s on an idle machine, under the 0.2 s that runs_beside needs; 6 million take longer).
    numbers = [float((k * 7919) % 1000003) for k in range(6_000_000)]
    assert not runs_beside(lambda: sorted(numbers))


def test_an_unknown_model_is_refused(refset_path):
    with pytest.raises(ValueError, match="model='lips'"):
        labial.Synthesizer(labial.ReferenceSet(refset_path), model="lips")
