"""labial.smooth against scipy.interpolate.make_smoothing_spline, called the same way."""

import os
import pathlib

import numpy as np
import pytest
from scipy.interpolate import _bsplines, make_smoothing_spline

import labial


def noisy(n, seed=3):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 2.0, n))
    return x, np.sin(3 * x) + 0.1 * rng.standard_normal(n)


@pytest.mark.parametrize("lam", [1e-5, 1e-3, 0.1])
def test_same_lam_same_curve_as_scipy(lam):
    x, y = noisy(200)
    spline, used = labial.smooth(x, y, lam=lam)
    assert used == lam == spline.lam
    t = np.linspace(x[0], x[-1], 777)
    ours, theirs = spline(t), make_smoothing_spline(x, y, lam=lam)(t)
    # scipy solves a B-spline system whose conditioning worsens with lam: 1e-8 of the range.
    assert np.max(np.abs(ours - theirs)) < 1e-7 * np.ptp(y)


def scipy_gcv_lam(x, y):
    """The lam scipy's GCV picks (its minimize_scalar result; scipy does not return it)."""
    found = {}
    original = _bsplines.minimize_scalar

    def spy(*args, **kwargs):
        result = original(*args, **kwargs)
        found["lam"] = result.x
        return result

    _bsplines.minimize_scalar = spy
    try:
        spline = make_smoothing_spline(x, y)
    finally:
        _bsplines.minimize_scalar = original
    return spline, found["lam"]


@pytest.mark.parametrize("seed", [5, 6])
def test_gcv_chooses_scipys_lam(seed):
    x, y = noisy(200, seed=seed)
    spline, lam = labial.smooth(x, y)
    theirs, scipy_lam = scipy_gcv_lam(x, y)
    assert spline.summary["lam_from_gcv"]
    # GCV is flat near its minimum: the two searches stop within a few 1e-3 of each other, where
    # the criterion itself (computed here with scipy's splines, the hat matrix column by column)
    # differs by less than 1e-6.
    assert abs(lam - scipy_lam) < 1e-2 * scipy_lam
    assert gcv(x, y, lam) <= gcv(x, y, scipy_lam) * (1 + 1e-6)
    assert np.max(np.abs(spline(x) - theirs(x))) < 1e-4 * np.ptp(y)


def gcv(x, y, lam):
    """scipy's GCV criterion: n |y - A y|^2 / (n - tr A)^2, A the hat matrix at lam."""
    n = len(x)
    trace = sum(make_smoothing_spline(x, np.eye(n)[j], lam=lam)(x[j]) for j in range(n))
    residual = y - make_smoothing_spline(x, y, lam=lam)(x)
    return n * np.sum(residual**2) / (n - trace) ** 2


def test_gcv_on_real_ema_reaches_below_scipys_search():
    """Real EMA (the Haskins sample's lip aperture, read with scipy.io): scipy's bounded search
    stops at its resolution (lam about 1e-5), while the criterion itself keeps falling to the
    interpolating end of labial's search. labial's lam must score no worse on scipy's GCV."""
    path = pathlib.Path(os.environ.get("LABIAL_SHARED_DATA_DIR", "")) / "ema" / (
        "haskins_F01_B01_S01_R01_N.mat")
    if not path.is_file():
        pytest.skip(f"{path} is absent (the shared real data)")
    from scipy.io import loadmat

    record = next(v for k, v in loadmat(path, squeeze_me=True).items() if not k.startswith("__"))
    names = [str(n) for n in record["NAME"]]
    upper, lower = (record["SIGNAL"][names.index(n)][:, :3] for n in ("UL", "LL"))
    aperture = np.linalg.norm(upper - lower, axis=1)
    x = np.arange(len(aperture)) / float(record["SRATE"][names.index("UL")])
    spline, lam = labial.smooth(x, aperture)
    _, scipy_lam = scipy_gcv_lam(x, aperture)
    assert spline.summary["gcv_interpolates"]
    assert lam < scipy_lam
    # Measured: 1.86e-4 at labial's lam 1e-12, 3.73e-2 at scipy's 4.5e-6.
    assert gcv(x, aperture, lam) < 0.1 * gcv(x, aperture, scipy_lam)


def test_weights_and_derivatives():
    x, y = noisy(120, seed=8)
    w = np.linspace(0.5, 2.0, len(x))
    spline, lam = labial.smooth(x, y, w, lam=1e-3)
    theirs = make_smoothing_spline(x, y, w=w, lam=1e-3)
    assert np.max(np.abs(spline(x) - theirs(x))) < 1e-7 * np.ptp(y)
    assert np.max(np.abs(spline(x, nu=1) - theirs(x, nu=1))) < 1e-6 * np.ptp(theirs(x, nu=1))
    quintic, _ = labial.smooth(x, y, lam=1e-5, degree=5)
    assert quintic.degree == 5 and np.all(np.isfinite(quintic(x)))


def test_gaps_and_shapes():
    x, y = noisy(100)
    y[40:45] = np.nan
    spline, _ = labial.smooth(x, y, lam=1e-3)
    assert np.all(np.isfinite(spline(x)))
    assert spline(x.reshape(10, 10)).shape == (10, 10)
    assert spline.summary["num_used"] == 95


def test_bad_input_names_the_sample():
    x, y = noisy(50)
    x[10] = x[9]
    with pytest.raises(labial.DataError, match="sample 10: time .* is not after the previous"):
        labial.smooth(x, y)
    with pytest.raises(ValueError, match="same length"):
        labial.smooth(x, y[:-1])
    with pytest.raises(ValueError, match="degree"):
        labial.smooth(np.sort(x + np.arange(50)), y, degree=4)
