"""train, evaluate and run: the command line's code, with the progress in Python's logging."""

import csv
import json
import logging

import h5py
import numpy as np
import pytest

import labial
from test_synthesis import runs_beside


def same_tables(a, b):
    assert a.keys() == b.keys()
    for name in a:
        if isinstance(a[name], np.ndarray):
            assert np.array_equal(a[name], b[name], equal_nan=True), name
        else:
            assert a[name] == b[name], name


def test_train_equals_the_command(corpus, refset_path, tmp_path, caplog):
    out = tmp_path / "speaker.h5"
    with caplog.at_level(logging.INFO, logger="labial"):
        summary = labial.train(corpus / "manifest.yaml", out)
    ours, theirs = labial.ReferenceSet(out), labial.ReferenceSet(refset_path)
    same_tables(ours.sigmoid_table(), theirs.sigmoid_table())
    same_tables(ours.statistics, theirs.statistics)
    assert repr(ours.models) == repr(theirs.models)  # NaN (unset) stiffness compares by text
    assert summary["sigmoids"] == len(ours) and summary["refset"] == out
    # The progress of loading and fitting came through logging, from the library's threads.
    messages = [r.getMessage() for r in caplog.records if r.name == "labial"]
    assert any("%" in m for m in messages), messages


def test_train_options_and_errors(corpus, tmp_path):
    manifest = corpus / "manifest.yaml"
    transitions = tmp_path / "transitions.csv"
    summary = labial.train(manifest, tmp_path / "s.h5", select=False, threads=2,
                           transitions=transitions)
    assert not summary["selected"]
    assert transitions.read_text().startswith("item,param,key,")
    with pytest.raises(TypeError, match="unexpected keyword argument 'epochs'"):
        labial.train(manifest, tmp_path / "s.h5", epochs=3)
    with pytest.raises(labial.UsageError, match="loss='l3'"):
        labial.train(manifest, tmp_path / "s.h5", loss="l3")
    with pytest.raises(labial.DataError, match="missing.yaml"):
        labial.train(tmp_path / "missing.yaml", tmp_path / "s.h5")


def test_train_edge_fits_flat_or_rejected(corpus, tmp_path):
    """A fit whose movement's centre falls at its window's edge is kept flat by default
    (at_edge = 1), rejected for that reason with edge_as_flat=False: the same transitions."""
    manifest = corpus / "manifest.yaml"

    def rows(name, **kwargs):
        csv_path = tmp_path / (name + ".csv")
        labial.train(manifest, tmp_path / (name + ".h5"), select=False, transitions=csv_path,
                     **kwargs)
        return list(csv.DictReader(csv_path.open()))

    where = lambda r: (r["item"], r["param"], r["key"], r["window_begin_s"])
    flat = rows("flat")
    rejected = rows("rejected", edge_as_flat=False)
    at_edge = {where(r) for r in flat if r["at_edge"] == "1"}
    assert at_edge, "the small corpus has transitions whose movement is centred at an edge"
    assert all(r["accepted"] == "1" and r["flat"] == "1" for r in flat if r["at_edge"] == "1")
    assert {where(r) for r in rejected if "edge" in r["reason"]} == at_edge
    assert all(r["at_edge"] == "0" for r in rejected)


def test_train_measures_each_parameters_lag_or_none(corpus, tmp_path):
    """Training measures each parameter's lag behind the phones (the set's `lag`, the root
    attribute lag_s as h5py reads it); measure_lag=False keeps the phones' own clock."""
    manifest = corpus / "manifest.yaml"
    labial.train(manifest, tmp_path / "lag.h5", select=False)
    labial.train(manifest, tmp_path / "none.h5", select=False, measure_lag=False)
    lag = labial.ReferenceSet(tmp_path / "lag.h5").lag
    assert set(lag) == {"LA", "PR", "ST", "JA"}
    assert all(0.0 <= v < 0.15 for v in lag.values())
    assert any(v > 0.0 for v in lag.values()), "the small corpus's speaker lags on some parameter"
    # The transitions CSV says how much later each transition's samples were read.
    csv_path = tmp_path / "lag.csv"
    labial.train(manifest, tmp_path / "lag2.h5", select=False, transitions=csv_path)
    for row in csv.DictReader(csv_path.open()):
        assert abs(float(row["lag_s"]) - lag[row["param"]]) < 5e-4
    with h5py.File(tmp_path / "lag.h5", "r") as f:
        assert list(f.attrs["lag_s"]) == [lag[p] for p in ("LA", "PR", "ST", "JA")]
        assert f.attrs["format_version"] == 9
    assert set(labial.ReferenceSet(tmp_path / "none.h5").lag.values()) == {0.0}


def test_train_releases_the_gil(corpus, tmp_path):
    manifest, out = corpus / "manifest.yaml", tmp_path / "s.h5"
    assert runs_beside(lambda: labial.train(manifest, out))


def test_evaluate_equals_the_command(cli, corpus, refset_path, tmp_path):
    manifest = corpus / "manifest.yaml"
    cli("evaluate", "--refset", refset_path, "--manifest", manifest, "--out", tmp_path / "cli",
        "--no-plots")
    theirs = json.loads((tmp_path / "cli" / "summary.json").read_text())
    ours = labial.evaluate(labial.ReferenceSet(refset_path), manifest, tmp_path / "py",
                           plots=False)
    by_path = labial.evaluate(refset_path, manifest, tmp_path / "py2", plots=False)
    assert ours["overall"] == theirs["overall"] == by_path["overall"]
    assert ours["parameters"] == theirs["parameters"]
    assert "RMSE" in ours["table"] or "rmse" in ours["table"].lower()
    with pytest.raises(labial.UsageError, match="split='dev'"):
        labial.evaluate(refset_path, manifest, tmp_path / "x", split="dev")


def test_run_is_the_main_job(cli, corpus, tmp_path):
    manifest = corpus / "manifest.yaml"
    summary = labial.run(manifest, tmp_path / "py", report=False, threads=1)
    assert summary["trained"] and summary["evaluated"]
    assert {i["status"] for i in summary["items"]} == {"done"}
    cli("run", manifest, "--out", tmp_path / "cli", "--no-report", "--threads", "1")
    theirs = json.loads((tmp_path / "cli" / "evaluation" / "summary.json").read_text())
    ours = json.loads((tmp_path / "py" / "evaluation" / "summary.json").read_text())
    assert ours["overall"] == theirs["overall"]
    assert summary["overall_rmse_percent"] == pytest.approx(ours["overall"]["rmse_percent"])
    again = labial.run(manifest, tmp_path / "py", report=False, threads=1)
    assert {i["status"] for i in again["items"]} == {"reused"}
    with pytest.raises(labial.UsageError, match="shard"):
        labial.run(manifest, tmp_path / "py", shard="3/2")
