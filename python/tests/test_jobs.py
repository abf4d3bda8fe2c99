"""train, evaluate and run: the command line's code, with the progress in Python's logging."""

import json
import logging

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
