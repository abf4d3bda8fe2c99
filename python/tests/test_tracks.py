"""labial.read_tracks against h5py on the same file, and its arrays views on the data read."""

import h5py
import numpy as np
import pytest

import labial


def test_tracks_equal_h5py(corpus):
    path = corpus / "truth" / "s001.h5"
    assert labial.track_items(path) == ["s001"]
    tracks = labial.read_tracks(path, "s001")
    with h5py.File(path, "r") as f:
        item = f["items"]["s001"]
        markers, params = item["markers"], item["params"]
        assert np.array_equal(tracks["markers"]["positions"], markers[()], equal_nan=True)
        assert tracks["markers"]["names"] == [n.decode() if isinstance(n, bytes) else n
                                              for n in item["marker_names"][()]]
        assert tracks["markers"]["rate_hz"] == markers.attrs["rate_hz"]
        assert np.array_equal(tracks["params"]["values"], params[()], equal_nan=True)
        for i, p in enumerate(("LA", "PR", "ST", "JA")):
            assert np.array_equal(tracks["params"][p], params[:, i], equal_nan=True)
        assert np.array_equal(tracks["extras"]["head_pose"]["values"], item["head_pose"][()])
    n = len(tracks["params"]["LA"])
    assert np.allclose(np.diff(tracks["params"]["time_s"]), 1 / 120) and n == 261


def test_track_arrays_are_not_copies(corpus):
    tracks = labial.read_tracks(corpus / "truth" / "s001.h5", "s001")
    params = tracks["params"]
    for a in (params["values"], params["LA"], tracks["markers"]["positions"]):
        assert not a.flags.owndata and a.base is not None and a.flags.writeable
    # LA is the first column of values: the same memory, a write to one shows in the other.
    assert params["LA"].flags.c_contiguous and params["values"].flags.f_contiguous
    assert np.shares_memory(params["LA"], params["values"])
    params["values"][3, 0] = 123.5
    assert params["LA"][3] == 123.5


def test_a_missing_item_names_file_and_item(corpus):
    path = corpus / "truth" / "s001.h5"
    with pytest.raises(labial.DataError, match="item s999"):
        labial.read_tracks(path, "s999")
    with pytest.raises(ValueError, match="nothere.h5"):
        labial.read_tracks(corpus / "nothere.h5", "s001")
