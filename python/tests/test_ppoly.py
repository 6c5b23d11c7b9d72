"""hermite.PPoly and the spline classes' calculus against SciPy: batches against a SciPy
loop over the same splines (every end condition, axes, extrapolate modes, periodic),
values to 1e-12 of the data's scale, roots as sets to 1e-10; pickling; bad input."""

import copy
import pickle

import numpy as np
import pytest
import scipy.interpolate as si

import hermite

REL = 1e-12


def close(got, want, scale=None):
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, (got.shape, want.shape)
    if scale is None:
        finite = want[np.isfinite(want)]
        scale = max(np.abs(finite).max(initial=0.0), 1e-300)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    assert np.all(np.abs(got[ok] - want[ok]) <= REL * scale), np.abs(got[ok] - want[ok]).max()


def same_roots(got, want, tol=1e-10):
    got, want = np.sort(np.asarray(got, float)), np.sort(np.asarray(want, float))
    assert got.shape == want.shape, (got, want)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    assert np.all(np.abs(got[ok] - want[ok]) <= tol * max(1.0, np.abs(want[ok]).max(initial=0))), \
        (got, want)


CLASSES = [
    ("not-a-knot", lambda x, y, **k: (hermite.CubicSpline(x, y, **k), si.CubicSpline)),
    ("natural", lambda x, y, **k: (hermite.CubicSpline(x, y, bc_type="natural", **k),
                                    lambda *a, **kw: si.CubicSpline(*a, bc_type="natural", **kw))),
    ("clamped", lambda x, y, **k: (hermite.CubicSpline(x, y, bc_type="clamped", **k),
                                    lambda *a, **kw: si.CubicSpline(*a, bc_type="clamped", **kw))),
    ("periodic", lambda x, y, **k: (hermite.CubicSpline(x, y, bc_type="periodic", **k),
                                     lambda *a, **kw: si.CubicSpline(*a, bc_type="periodic",
                                                                     **kw))),
    ("pchip", lambda x, y, **k: (hermite.PchipInterpolator(x, y, **k), si.PchipInterpolator)),
    ("akima", lambda x, y, **k: (hermite.Akima1DInterpolator(x, y, **k),
                                  si.Akima1DInterpolator)),
    ("makima", lambda x, y, **k: (hermite.Akima1DInterpolator(x, y, method="makima", **k),
                                   lambda *a, **kw: si.Akima1DInterpolator(*a, method="makima",
                                                                           **kw))),
]


def batch_data(rule, B=5, n=7, rest=(2,), seed=0):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0, 10, (B, n)), axis=1)
    y = rng.standard_normal((B, n) + rest) * 3
    if rule == "periodic":
        y[:, -1] = y[:, 0]
    return x, y


@pytest.mark.parametrize("rule,make", CLASSES, ids=[c[0] for c in CLASSES])
@pytest.mark.parametrize("extrapolate", [None, True, False, "periodic"])
def test_batched_calculus_against_a_scipy_loop(rule, make, extrapolate):
    x, y = batch_data(rule)
    ours, theirs_cls = make(x, y, axis=1, extrapolate=extrapolate)
    refs = [theirs_cls(x[b], y[b], extrapolate=extrapolate) for b in range(len(x))]
    scale = np.abs(y).max()
    rng = np.random.default_rng(1)
    t = rng.uniform(-2, 12, 20)
    tb = rng.uniform(-2, 12, (len(x), 20))
    for nu in range(0, 5):
        close(ours(t, nu), np.stack([r(t, nu) for r in refs]))
        close(ours(tb, nu), np.stack([r(tb[b], nu) for b, r in enumerate(refs)]))
    # integrate: scalar bounds and one pair per spline.
    close(ours.integrate(1.0, 8.5), np.stack([r.integrate(1.0, 8.5) for r in refs]),
          scale * 10)
    a, b = rng.uniform(-1, 11, len(x)), rng.uniform(-1, 11, len(x))
    close(ours.integrate(a, b), np.stack([r.integrate(a[i], b[i]) for i, r in enumerate(refs)]),
          scale * 20)
    d, ad = ours.derivative(), ours.antiderivative()
    assert isinstance(d, hermite.PPoly) and isinstance(ad, hermite.PPoly)
    for nu in (0, 1):
        close(d(tb, nu), np.stack([r.derivative()(tb[i], nu) for i, r in enumerate(refs)]))
        close(ad(tb, nu), np.stack([r.antiderivative()(tb[i], nu) for i, r in enumerate(refs)]),
              scale * 200)
    for yv in (0.0, 0.7):
        got = ours.solve(yv)
        assert got.shape == (len(x), 2) and got.dtype == object
        for i, r in enumerate(refs):
            want = r.solve(yv)
            for j in range(2):
                same_roots(got[i, j], want[j])
    yb = rng.uniform(-1, 1, len(x))
    values, offsets = ours.solve(yb, ragged=True)
    assert offsets.shape == (len(x) * 2 + 1,)
    for i, r in enumerate(refs):
        want = r.solve(yb[i])
        for j in range(2):
            same_roots(values[offsets[i * 2 + j]:offsets[i * 2 + j + 1]], want[j])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_calculus_on_every_axis(axis):
    rng = np.random.default_rng(3)
    y = rng.standard_normal((6, 3, 2))
    y = np.moveaxis(y, 0, axis)
    x = np.sort(rng.uniform(0, 5, 6))
    ours, ref = hermite.CubicSpline(x, y, axis=axis), si.CubicSpline(x, y, axis=axis)
    t = rng.uniform(-1, 6, (4, 2))
    for nu in range(-0, 5):
        close(ours(t, nu), ref(t, nu))
    close(ours.derivative(2)(t), ref.derivative(2)(t))
    close(ours.antiderivative(2)(t), ref.antiderivative(2)(t))
    close(ours.integrate(0.5, 4.0), ref.integrate(0.5, 4.0))
    close(ours.to_ppoly()(t), ref(t))
    for a, b in zip(ours.roots().ravel(), ref.roots().ravel()):
        same_roots(a, b)


def test_ppoly_against_scipy_descending_periodic_and_complex():
    rng = np.random.default_rng(5)
    c = rng.uniform(-1, 1, (5, 4, 3))
    x = np.array([0.0, 0.5, 1.2, 2.0, 3.0])
    for xs, cs in ((x, c), (x[::-1].copy(), c[:, ::-1].copy())):
        for ext in (True, False, "periodic"):
            ours, ref = hermite.PPoly(cs, xs, extrapolate=ext), si.PPoly(cs, xs, extrapolate=ext)
            t = rng.uniform(-4, 7, 30)
            for nu in range(6):
                close(ours(t, nu), ref(t, nu))
            for a, b in [(-3, 8.5), (0.2, 2.9), (2.5, -7.0)]:
                if ext == "periodic" and xs[0] > xs[-1]:
                    continue  # SciPy refuses it ("Integral bounds not in order")
                close(ours.integrate(a, b), ref.integrate(a, b))
            for a, b in zip(ours.roots(), ref.roots()):
                same_roots(a, b)
    cc = c + 1j * rng.uniform(-1, 1, c.shape)
    ours, ref = hermite.PPoly(cc, x), si.PPoly(cc, x)
    t = rng.uniform(-1, 4, 9)
    np.testing.assert_allclose(ours(t), ref(t), rtol=1e-13)
    np.testing.assert_allclose(ours.integrate(0.1, 2.2), ref.integrate(0.1, 2.2), rtol=1e-13)
    with pytest.raises(ValueError, match="real-valued"):
        ours.roots()
    s = hermite.CubicSpline(x, x ** 2 - 1j * x)
    r = si.CubicSpline(x, x ** 2 - 1j * x)
    np.testing.assert_allclose(s(t), r(t), rtol=1e-13)
    np.testing.assert_allclose(s.c, r.c, rtol=1e-13, atol=1e-13)  # x**2 is up to 9


def test_infinite_parameters_and_full_float64_range():
    x = np.arange(5.0)
    s, r = hermite.CubicSpline(x, x ** 3), si.CubicSpline(x, x ** 3)
    t = np.array([-np.inf, np.inf, np.nan, 2.0])
    np.testing.assert_array_equal(s(t), r(t))
    big = 1e200 * np.array([0.0, 1.0, -2.0, 1.0, 3.0])
    close(hermite.CubicSpline(x, big)(x + 0.5), si.CubicSpline(x, big)(x + 0.5))
    # float32 on the CPU is the float64 result rounded (beyond float32's range: inf).
    b = hermite.CubicSpline(np.stack([x, x + 1]), np.stack([big, big]), axis=1)
    t = np.stack([x, x + 1]) + 0.5
    np.testing.assert_array_equal(b(t, dtype=np.float32), b(t).astype(np.float32))


def test_pickle_and_deepcopy_keep_the_solved_state():
    x = np.linspace(0, 2 * np.pi, 9)
    for s in (hermite.CubicSpline(x, np.cos(x), bc_type="periodic"),
              hermite.Akima1DInterpolator(x, np.sin(x)),
              hermite.CubicSpline(np.stack([x, x * 2]), np.stack([np.cos(x), np.sin(x)]),
                                  axis=1)):
        t = np.linspace(-1, 14, 40)
        for twin in (pickle.loads(pickle.dumps(s)), copy.deepcopy(s)):
            assert type(twin) is type(s) and twin._solved is not None
            np.testing.assert_array_equal(twin(t), s(t))
            np.testing.assert_array_equal(twin.c, s.c)
    p = hermite.PPoly(np.ones((2, 3)), [0, 1, 2, 3])
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(p))(0.5), p(0.5))


def test_setting_c_or_x_leaves_the_fast_path():
    x = np.arange(5.0)
    s = hermite.CubicSpline(x, x ** 2)
    s.c = s.c * 2
    np.testing.assert_allclose(s(1.5), 2 * 1.5 ** 2)
    s = hermite.CubicSpline(x, x ** 2)
    s.x = x + 1
    np.testing.assert_allclose(s(2.5), 1.5 ** 2)


def test_zero_size_and_two_point_periodic():
    x = np.arange(10.0)
    s = hermite.CubicSpline(x, np.zeros((10, 0, 3)))
    assert s(np.arange(3.0)).shape == (3, 0, 3)
    assert s.integrate(0, 2).shape == (0, 3)
    p = hermite.CubicSpline([0.0, 1.0], [[1.0, 2.0], [1.0, 2.0]], bc_type="periodic")
    np.testing.assert_array_equal(p([0.3, 5.0]), [[1.0, 2.0], [1.0, 2.0]])


def raises(kind, fragments, f):
    with pytest.raises(kind) as info:
        f()
    text = str(info.value)
    assert "\n" not in text, text
    for frag in fragments:
        assert frag in text, (frag, text)


def test_bad_input():
    c = np.ones((3, 2))
    raises(ValueError, ["increasing or decreasing"], lambda: hermite.PPoly(c, [0, 2, 1]))
    raises(ValueError, ["increasing or decreasing"], lambda: hermite.PPoly(c, [0, np.nan, 1]))
    raises(ValueError, ["len(x)-1"], lambda: hermite.PPoly(c, [0, 1]))
    raises(ValueError, ["2-dimensional"], lambda: hermite.PPoly([1, 2], [0, 1]))
    raises(ValueError, ["at least 2"], lambda: hermite.PPoly(np.ones((1, 0)), [0]))
    p = hermite.PPoly(c, [0, 1, 2])
    raises(ValueError, ["negative"], lambda: p(0.5, nu=-1))
    raises(ValueError, ["a of shape (2,)"], lambda: p.integrate([0, 1], 2))
    raises(ValueError, ["y of shape"], lambda: p.solve([0, 1]))
    raises(ValueError, ["extrapolate"], lambda: p(0.5, extrapolate="sometimes"))
    xb = np.array([[0.0, 1, 2], [0, 2, 1]])
    raises(ValueError, ["spline 1:", "increasing or decreasing"],
           lambda: hermite.PPoly(np.ones((2, 3, 2)), xb))
    s = hermite.CubicSpline(np.stack([np.arange(4.0)] * 3), np.zeros((3, 4)), axis=1)
    raises(ValueError, ["shape (3,)"], lambda: s.integrate(np.zeros(2), 1.0))
    raises(ValueError, ["y of shape (2,)"], lambda: s.solve(np.zeros(2)))
    raises(ValueError, ["spline 2:"], lambda: hermite.PPoly(
        np.ones((3, 2, 2)), np.array([[0, 1, 2], [0, 1, 2], [2, 3, 1.0]])))
    raises(NotImplementedError, ["Akima"],
           lambda: hermite.Akima1DInterpolator(np.arange(4.0), np.arange(4.0)).extend(c, [3, 4]))


def test_curves_calculus():
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [6.0, 3.0], [8.0, 0.0],
                    [0.0, 1.0], [1.0, -1.0], [2.0, 1.0]])
    curves = hermite.Curves(pts, [0, 5])
    lengths = curves.lengths()
    assert lengths.shape == (2,) and np.all(lengths > 0)
    u = np.arange(5.0)
    ref = si.CubicSpline(u, pts[:5], bc_type="natural")
    close(curves.integrate(0.5, 3.0)[0], ref.integrate(0.5, 3.0))
    values, offsets = curves.roots(2.0, dim=0)
    same_roots(values[offsets[0]:offsets[1]], ref.solve(2.0, extrapolate=False)[0])
    raises(ValueError, ["dim=2"], lambda: curves.roots(1.0, dim=2))
    raises(ValueError, ["shape"], lambda: curves.integrate(np.zeros(3), 1.0))
