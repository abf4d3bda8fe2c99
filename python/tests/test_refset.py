"""labial.ReferenceSet against what `labial train` reported writing and the file itself."""

import re

import h5py
import numpy as np
import pytest

import labial


def test_reference_set_holds_what_train_wrote(trained):
    path, stdout = trained
    wrote = re.search(r"(\d+) reference sigmoids, (\d+) phoneme statistics, (\d+) vowels", stdout)
    sigmoids, stats, vowels = map(int, wrote.groups())
    refset = labial.ReferenceSet(path)
    assert len(refset) == len(refset.keys) == len(refset.sigmoids) == sigmoids
    assert len(refset.statistics["phoneme"]) == stats
    assert len(refset.statistics["mean_mm"]) == stats
    assert len(refset.vowels) == vowels
    assert refset.models["paper"]["sigmoids"] == sigmoids
    # The paper's junctions per parameter, as the file's /synthesis holds them: chosen by
    # cross-validation (weights 0.5, 0.75, 0.9, 1; width 1; re-levelled or not), or NaN
    # (synthesis's default) where the corpus has too few sentences for a selection.
    with h5py.File(path, "r") as f:
        junction = f["synthesis"].attrs["junction_incoming_weight"]
        blend = f["synthesis"].attrs["junction_blend"]
        relevel = f["synthesis"].attrs["junction_relevel"]
        selected = f["synthesis"].attrs["selected"] == 1
    assert selected == refset.models["paper"]["selected"]
    for i, p in enumerate(["LA", "PR", "ST", "JA"]):
        w = refset.models["paper"]["junction_incoming_weight"][p]
        b = refset.models["paper"]["junction_blend"][p]
        r = refset.models["paper"]["junction_relevel"][p]
        if selected:
            assert w == junction[i] and w in (0.5, 0.75, 0.9, 1.0), p
            assert b == blend[i] and b == 1.0, p
            assert r == relevel[i] and r in (0.0, 1.0), p
        else:
            assert np.isnan(w) and np.isnan(junction[i]), p
            assert np.isnan(b) and np.isnan(blend[i]), p
            assert np.isnan(r) and np.isnan(relevel[i]), p
    # auto's weights per parameter, as the file's /models/weights: on the simplex.
    with h5py.File(path, "r") as f:
        weights = f["models/weights"][...]
    for i, p in enumerate(["LA", "PR", "ST", "JA"]):
        w = refset.models["auto"][p]["weights"]
        assert [w["paper"], w["dominance"], w["window"]] == list(weights[i]), p
        assert min(weights[i]) >= 0 and abs(sum(weights[i]) - 1) < 1e-9, p
        assert refset.models["auto"][p]["model"] == ["paper", "dominance", "window"][
            int(np.argmax(weights[i]))
        ], p
    # The closure and the lips' contact, as the file's /models holds them.
    with h5py.File(path, "r") as f:
        m = f["models"]
        closure = refset.closure
        assert closure["la_mm"] == m.attrs["closure_la_mm"]
        contact = closure["contact"]
        assert contact["closing_mm_per_s"] == m.attrs["contact_closing_mm_per_s"] > 0
        assert contact["margin_s"] == m.attrs["contact_margin_s"] >= 0
        keys = list(m["contact_release_s"].attrs["keys"])
        assert sorted(contact["release_s"]) == sorted(keys)
        for key, median, count in zip(
            keys, m["contact_release_s"][...], m["contact_release_count"][...]
        ):
            assert contact["release_s"][key] == (median, count), key
        # Every bilabial at contact is one of the closure's segments.
        assert 0 < contact["onset_s"]["*"][1] <= closure["segments"]
    assert refset.language == "fr" and refset.speaker == "spk_lookahead"
    assert refset.params == ["LA", "PR", "ST", "JA"]
    for p, r in refset.ranges.items():
        assert r is not None and r[0] < r[1], p


def test_sigmoids_match_the_file(refset_path):
    refset = labial.ReferenceSet(refset_path)
    table = refset.sigmoid_table()
    assert len(table["vi"]) == len(refset)
    for i, key in enumerate(refset.keys):
        s = refset.sigmoid(key)
        assert s == refset.sigmoids[key]
        assert s["key"] == key and key.startswith(s["param"] + ":")
        assert table["vi"][i] == s["vi"] and table["c"][i] == s["c"]
        assert s["c"] > 0 and s["num_samples"] > 0
    with h5py.File(refset_path, "r") as f:
        # Every key of the file (training/REFSET.md) is one of the module's.
        stored = sum(int(f["sigmoids"][p].attrs["count"]) for p in f["sigmoids"])
        first = f["sigmoids"]["LA"]["key"][0]
    assert "LA:" + (first.decode() if isinstance(first, bytes) else first) in refset.sigmoids
    assert stored == len(refset)
    with pytest.raises(KeyError):
        refset.sigmoid("LA:zz zz")
    with pytest.raises(ValueError, match="a key reads"):
        refset.sigmoid("not a key")


def test_statistics_and_constraints_are_consistent(refset_path):
    refset = labial.ReferenceSet(refset_path)
    stats = refset.statistics
    assert np.all(stats["min_mm"] <= stats["mean_mm"] + 1e-12)
    assert np.all(stats["mean_mm"] <= stats["max_mm"] + 1e-12)
    entries = refset.constraints["entries"]
    assert entries and all(e["param"] in ("LA", "PR", "ST", "JA") for e in entries)
    # Bilabials close the lips: /p/ constrains LA for this speaker.
    assert any(e["phoneme"] == "p" and e["param"] == "LA" and e["constrains"] for e in entries)
    assert "a" in refset.vowels and refset.vowels["a"]["mean_mm"].shape == (4,)


def test_a_damaged_file_is_a_value_error_naming_it(tmp_path):
    bad = tmp_path / "broken.h5"
    bad.write_bytes(b"not an HDF5 file at all")
    with pytest.raises(labial.DataError) as error:
        labial.ReferenceSet(bad)
    assert isinstance(error.value, ValueError)
    assert str(bad) in str(error.value) and error.value.file == str(bad)
