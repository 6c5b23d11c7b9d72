"""The SciPy drop-ins against SciPy itself: values, derivatives, shapes, dtypes and PPoly
coefficients, for every bc_type, axis, trailing shape, nu and extrapolate."""

import threading

import numpy as np
import pytest
import scipy.interpolate as si

import hermite

RTOL = 1e-12


def close(actual, expected, rtol=RTOL):
    """Agreement relative to the values' own scale (SciPy's and ours round differently near
    zero crossings, so an absolute floor of rtol times the largest magnitude)."""
    expected = np.asarray(expected)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    assert actual.dtype == expected.dtype, (actual.dtype, expected.dtype)
    scale = np.nanmax(np.abs(expected)) if expected.size and np.isfinite(expected).any() else 1.0
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * max(scale, 1.0))
    assert np.array_equal(np.isnan(actual), np.isnan(expected))


def knots(n, rng):
    return np.cumsum(rng.uniform(0.3, 1.5, n)) - 1.0


def values(shape, rng):
    return rng.uniform(-2, 2, shape)


def t_inside_and_out(x, rng, m=37):
    span = x[-1] - x[0]
    return np.sort(np.concatenate([rng.uniform(x[0] - 0.3 * span, x[-1] + 0.3 * span, m), x]))


TRAILING = [(), (1,), (2,), (3,), (4,), (5,), (6,), (2, 3), (2, 2, 2), (1, 2, 1, 2)]

BC_TYPES = [
    "not-a-knot",
    "natural",
    "clamped",
    "periodic",
    ("natural", "clamped"),
    ("not-a-knot", "natural"),
    "first-second",  # ((1, v), (2, w)) with v, w of the trailing shape
    "second-first",
]


def bc_for(name, rest, rng):
    if name == "first-second":
        return ((1, values(rest, rng)), (2, values(rest, rng)))
    if name == "second-first":
        return ((2, values(rest, rng)), (1, values(rest, rng)))
    return name


@pytest.mark.parametrize("bc", BC_TYPES, ids=str)
@pytest.mark.parametrize("rest", TRAILING, ids=str)
@pytest.mark.parametrize("n", [2, 3, 4, 9])
def test_cubic_spline_every_bc_type_and_trailing_shape(bc, rest, n):
    rng = np.random.default_rng(n * 100 + len(rest))
    x = knots(n, rng)
    y = values((n,) + rest, rng)
    if bc == "periodic":
        y[-1] = y[0]
    bc_type = bc_for(bc, rest, rng)
    ours = hermite.CubicSpline(x, y, bc_type=bc_type)
    ref = si.CubicSpline(x, y, bc_type=bc_type)
    t = t_inside_and_out(x, rng)
    for nu in (0, 1, 2, 3, 4):
        close(ours(t, nu), ref(t, nu))
    close(ours.c, ref.c, rtol=1e-10)
    assert np.array_equal(ours.x, ref.x)
    pp = si.PPoly(ours.c, ours.x, extrapolate=ref.extrapolate)
    close(pp(t), ref(t), rtol=1e-10)


@pytest.mark.parametrize("axis", [0, 1, 2, -1, -2])
@pytest.mark.parametrize("t_shape", [(7,), (3, 4), ()])
def test_axis_and_t_shapes(axis, t_shape):
    rng = np.random.default_rng(7)
    shape = [3, 4, 5]
    n = shape[axis]
    x = knots(n, rng)
    y = values(shape, rng)
    t = rng.uniform(x[0], x[-1], t_shape)
    for cls, kw in [(hermite.CubicSpline, {}), (hermite.PchipInterpolator, {}),
                    (hermite.Akima1DInterpolator, {"method": "makima"})]:
        ref_cls = getattr(si, cls.__name__)
        ours, ref = cls(x, y, axis=axis, **kw), ref_cls(x, y, axis=axis, **kw)
        for nu in (0, 1, 2):
            close(ours(t, nu), ref(t, nu))
        close(ours.c, ref.c, rtol=1e-10)


@pytest.mark.parametrize("extrapolate", [None, True, False, "periodic"])
@pytest.mark.parametrize("bc", ["not-a-knot", "periodic"])
def test_extrapolate(extrapolate, bc):
    rng = np.random.default_rng(3)
    x = knots(8, rng)
    y = values((8, 2), rng)
    y[-1] = y[0]
    t = t_inside_and_out(x, rng, 60)
    ref = si.CubicSpline(x, y, bc_type=bc, extrapolate=extrapolate)
    ours = hermite.CubicSpline(x, y, bc_type=bc, extrapolate=extrapolate)
    for nu in (0, 1, 2):
        close(ours(t, nu), ref(t, nu))
    # and given at call time, overriding the object's
    base = hermite.CubicSpline(x, y, bc_type=bc)
    base_ref = si.CubicSpline(x, y, bc_type=bc)
    close(base(t, 0, extrapolate), base_ref(t, 0, extrapolate))


@pytest.mark.parametrize("rest", [(), (2,), (3, 2)], ids=str)
def test_hermite_pchip_akima(rest):
    rng = np.random.default_rng(11)
    n = 12
    x = knots(n, rng)
    y = values((n,) + rest, rng)
    # flat runs and steps, where the local rules have their special cases
    y[3:6] = y[3]
    dydx = values((n,) + rest, rng)
    t = t_inside_and_out(x, rng)
    pairs = [
        (hermite.CubicHermiteSpline(x, y, dydx), si.CubicHermiteSpline(x, y, dydx)),
        (hermite.PchipInterpolator(x, y), si.PchipInterpolator(x, y)),
        (hermite.Akima1DInterpolator(x, y), si.Akima1DInterpolator(x, y)),
        (hermite.Akima1DInterpolator(x, y, method="makima"),
         si.Akima1DInterpolator(x, y, method="makima")),
        (hermite.Akima1DInterpolator(x, y, extrapolate=True),
         si.Akima1DInterpolator(x, y, extrapolate=True)),
    ]
    for ours, ref in pairs:
        for nu in (0, 1, 2):
            close(ours(t, nu), ref(t, nu))
        close(ours.c, ref.c, rtol=1e-10)


@pytest.mark.parametrize("rest", [(), (2,), (3, 2), (8,)], ids=str)
@pytest.mark.parametrize("own_t", [False, True])
@pytest.mark.parametrize("same_x", [False, True])
@pytest.mark.parametrize("cls", ["CubicSpline", "PchipInterpolator", "Akima1DInterpolator"])
def test_batch_against_a_scipy_loop(rest, own_t, same_x, cls):
    rng = np.random.default_rng(5)
    b, n, m = 6, 7, 11
    x = np.stack([knots(n, rng) for _ in range(b)])
    if same_x:
        x[:] = x[0]
    y = values((b, n) + rest, rng)
    t = rng.uniform(-1, 8, (b, m) if own_t else (m,))
    ours = getattr(hermite, cls)(x, y, axis=1)
    for nu in (0, 1, 2):
        got = ours(t, nu)
        assert got.shape == (b, m) + rest
        close(ours(t, nu, dtype=np.float32), got.astype(np.float32), rtol=1e-6)
        for i in range(b):
            ref = getattr(si, cls)(x[i], y[i], axis=0)
            close(got[i], ref(t[i] if own_t else t, nu))
    for i in range(b):
        ref = getattr(si, cls)(x[i], y[i], axis=0)
        close(ours.c[i], ref.c, rtol=1e-10)


def test_batch_with_bc_values_per_spline_and_y_axis_elsewhere():
    rng = np.random.default_rng(9)
    b, n = 4, 6
    x = np.stack([knots(n, rng) for _ in range(b)])
    y = values((b, 3, n), rng)  # x runs along y's axis 2
    v = values((b, 3), rng)
    ours = hermite.CubicSpline(x, y, axis=2, bc_type=((1, v), "natural"))
    t = rng.uniform(0, 4, 9)
    got = ours(t)
    assert got.shape == (b, 3, 9)
    for i in range(b):
        ref = si.CubicSpline(x[i], y[i], axis=1, bc_type=((1, v[i]), "natural"))
        close(got[i], ref(t))


def test_float32_against_float64():
    rng = np.random.default_rng(2)
    x = knots(50, rng)
    y = values((50, 3), rng)
    t = rng.uniform(x[0], x[-1], 1000)
    s64 = hermite.CubicSpline(x, y)
    s32 = hermite.CubicSpline(x, y, dtype=np.float32)
    for nu in (0, 1, 2):
        a, b = s32(t, nu), s64(t, nu)
        assert a.dtype == np.float32 and b.dtype == np.float64
        scale = np.abs(b).max()
        assert np.abs(a - b).max() <= 50 * hermite.F32_TOLERANCE * scale
    assert s64(t, dtype=np.float32).dtype == np.float32


@pytest.mark.parametrize("axis", [0, 1])
def test_out_is_written_in_place(axis):
    rng = np.random.default_rng(4)
    y = values((6, 5), rng)
    n = y.shape[axis]
    x = knots(n, rng)
    t = rng.uniform(x[0], x[-1], 9)
    s = hermite.CubicSpline(x, y, axis=axis)
    expected = s(t, 1)
    out = np.full(expected.shape, np.nan)
    result = s(t, 1, out=out)
    assert result is out
    close(out, expected)
    with pytest.raises(ValueError):
        s(t, out=np.empty((1, 2)))
    with pytest.raises(TypeError):
        s(t, out=np.empty(expected.shape, np.float32))
    out32 = np.empty(expected.shape, np.float32)
    assert s(t, out=out32, dtype=np.float32) is out32


def test_two_threads_progress_at_once():
    """While one thread evaluates a large batch in Rust, another keeps running Python: the
    GIL is released during the call."""
    rng = np.random.default_rng(8)
    x = knots(64, rng)
    y = values((64, 4), rng)
    s = hermite.CubicSpline(x, y)
    t = rng.uniform(x[0], x[-1], 4_000_000)
    results = {}

    def work(name):
        results[name] = s(t)

    worker = threading.Thread(target=work, args=("a",))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
    worker.join()
    # With the GIL held for the whole call this loop would get at most a switch interval
    # or two (a few thousand ticks) before the call started.
    assert ticks > 100_000, ticks
    both = [threading.Thread(target=work, args=(k,)) for k in ("b", "c")]
    for w in both:
        w.start()
    for w in both:
        w.join()
    np.testing.assert_array_equal(results["a"], results["b"])
    np.testing.assert_array_equal(results["a"], results["c"])


def test_small_spline_shapes_and_dtypes_match_scipy():
    x = np.arange(5.0)
    y = np.array([0.0, 2.0, 3.0, 3.0, 0.0])
    ours, ref = hermite.CubicSpline(x, y), si.CubicSpline(x, y)
    for t in (0.5, np.float64(2.5), [0.5, 1.5], np.zeros((2, 3))):
        a, b = ours(t), ref(t)
        assert np.shape(a) == np.shape(b) and a.dtype == b.dtype
        close(np.asarray(a), np.asarray(b))
    # no parameters at all
    assert ours(np.zeros(0)).shape == ref(np.zeros(0)).shape == (0,)
    b = hermite.CubicSpline(np.stack([x, x + 1]), np.stack([y, y]), axis=1)
    assert b(np.zeros(0)).shape == (2, 0) and b(np.zeros((2, 0)), 1).shape == (2, 0)
    # NaN and infinite parameters give NaN, as SciPy's do
    t = [0.5, np.nan, 1.5]
    close(ours(t), ref(t))
    # integer input is converted like SciPy's
    close(hermite.CubicSpline([0, 1, 2], [0, 1, 0])(0.5), si.CubicSpline([0, 1, 2], [0, 1, 0])(0.5))


@pytest.mark.parametrize("bc", ["natural", "not-a-knot", "clamped", "pair"])
def test_wide_rows_on_shared_knots(bc):
    # More than 4 values per point on one row of knots: solved by columns; parameters per
    # batch entry (and the GPU) then need the library's splines, made from those slopes.
    rng = np.random.default_rng(11)
    x = np.cumsum(rng.uniform(0.5, 1, 9))
    batch = 3
    y = rng.uniform(-1, 1, (batch, 9, 6))
    if bc == "pair":
        bc = ((1, rng.uniform(-1, 1, 6)), (2, rng.uniform(-1, 1, 6)))
    s = hermite.CubicSpline(np.broadcast_to(x, (batch, 9)), y, axis=1, bc_type=bc)
    t = rng.uniform(x[0] - 1, x[-1] + 1, (batch, 7))
    refs = [si.CubicSpline(x, y[b], bc_type=bc) for b in range(batch)]
    for nu in (0, 1, 2):
        want = np.stack([refs[b](t[b], nu) for b in range(batch)])
        np.testing.assert_allclose(s(t, nu), want, rtol=1e-12, atol=1e-12)
        shared = np.stack([refs[b](t[0], nu) for b in range(batch)])
        np.testing.assert_allclose(s(t[0], nu), shared, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s.c, np.stack([r.c for r in refs]), rtol=1e-12, atol=1e-12)
    y[...] = 0  # the spline keeps its own copy of the points
    np.testing.assert_allclose(s(t[0]), np.stack([r(t[0]) for r in refs]), rtol=1e-12,
                               atol=1e-12)
