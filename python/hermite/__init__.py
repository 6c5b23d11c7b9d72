"""hermite: evaluate cubic splines by the million, from NumPy.

Two sets of names:

* SciPy's classes, with SciPy's signatures and defaults: :class:`PPoly` (any degree) and
  the four splines, which are PPolys as in SciPy: :class:`CubicSpline`,
  :class:`PchipInterpolator` and :class:`Akima1DInterpolator` subclass
  :class:`CubicHermiteSpline`, which subclasses :class:`PPoly`. They also take ``x`` of
  shape ``(B, n)``: B splines, each on its own knots, solved, evaluated, integrated and
  solved for roots in one call.
* The ``hermite`` command's ragged batches: :class:`Curves` (points with offsets, as the
  command's NPY files), sampled per segment, within a tolerance or at given parameters, on
  the CPU or the GPU; :func:`adapters` and :func:`check`.

Slopes are solved in float64 on the CPU; float64 results are the library's f64 reference,
float32 results its fast path (CPU) or its GPU kernels. The GIL is released while solving
and evaluating. Float64 C-contiguous inputs are read in place; any other dtype or layout is
converted once (a copy). The SciPy classes keep one copy of ``y`` (of the converted array,
or of yours when it needed no conversion), so that changing ``y`` afterwards changes no
result, as with SciPy. Results are NumPy arrays written once; ``out=`` writes into an array
you own.
"""

import json
import numbers
from importlib.metadata import version as _version

import numpy as np

from . import _hermite
from ._ppoly import PPoly

#: This package's version, from its installed metadata (``pyproject.toml``).
__version__ = _version("hermite")

__all__ = [
    "PPoly",
    "CubicSpline",
    "CubicHermiteSpline",
    "PchipInterpolator",
    "Akima1DInterpolator",
    "Curves",
    "Samples",
    "adapters",
    "check",
    "F32_TOLERANCE",
]

#: The relative tolerance float32 results are checked against the f64 reference with.
F32_TOLERANCE = _hermite.F32_TOLERANCE

_BACKENDS = ("cpu", "gpu", "auto")


def _floats(a, name):
    """``a`` as a float64 array, C-contiguous (a copy only when it is not already)."""
    a = np.asarray(a)
    if a.dtype.kind == "c":
        raise TypeError(f"{name}: complex values are not supported")
    if a.dtype.kind not in "fiub":
        raise TypeError(f"{name}: expected real numbers, got dtype {a.dtype}")
    return np.asarray(a, dtype=np.float64, order="C")


def _dtype(dtype):
    dtype = np.dtype(dtype)
    if dtype not in (np.dtype(np.float64), np.dtype(np.float32)):
        raise TypeError(f"dtype={dtype}: expected numpy.float64 or numpy.float32")
    return dtype


def _backend(backend):
    if backend not in _BACKENDS:
        raise ValueError(f"backend={backend!r}: expected 'cpu', 'gpu' or 'auto'")
    return backend


class _PiecewiseCubic(PPoly):
    """What the four SciPy classes share: solving B splines and calling them.

    ``rule`` is the library's end condition; ``sides`` SciPy's ``bc_type`` pair, converted.
    The solved splines (``_solved``) are the fast path of ``s(t, nu)`` for ``nu`` 0 to 2;
    everything else (other orders, calculus, and every call once ``c`` or ``x`` is set) is
    :class:`PPoly`'s arithmetic on ``c``, computed from the slopes on first use.
    """

    _default_extrapolate = True
    #: Whether complex ``y`` is interpolated (real and imaginary parts), as SciPy does.
    _complex_ok = True
    # Class defaults, so that an object made by ``construct_fast`` is a plain PPoly.
    _solved = None
    _open_twin = None
    _complex = False
    _backend = "cpu"
    _dtype = np.dtype(np.float64)

    def __init__(self, x, y, axis, rule, extrapolate, sides=None, dydx=None, *,
                 backend="cpu", dtype=np.float64):
        self._backend = _backend(backend)
        self._dtype = _dtype(dtype)
        given_y = y
        if np.asarray(x).dtype.kind == "c":
            raise ValueError("`x` must contain real values.")
        x = _floats(x, "x")
        y = np.asarray(y)
        if x.ndim not in (1, 2):
            raise ValueError(f"x must be 1-D, or 2-D (B, n) for a batch; got shape {x.shape}")
        self._batched_input = x.ndim == 2
        lead = 1 if self._batched_input else 0
        if y.ndim < 1 + lead:
            raise ValueError(f"y of shape {y.shape} has no interpolation axis")
        axis = int(axis)
        if not -y.ndim <= axis < y.ndim:
            raise ValueError(f"axis={axis} is out of bounds for y of {y.ndim} dimensions")
        axis %= y.ndim
        self._complex = y.dtype.kind == "c" or (dydx is not None and np.iscomplexobj(dydx))
        if self._complex:
            if not self._complex_ok:
                raise ValueError("`y` must contain real values.")
            # Real and imaginary parts side by side: two more columns per value.
            y = np.stack([y.real, y.imag], axis=-1)
            if dydx is not None:
                dydx = np.asarray(dydx)
                dydx = np.stack([dydx.real, dydx.imag], axis=-1)
        y = _floats(y, "y")
        if self._batched_input and axis == 0:
            raise ValueError(
                "with x of shape (B, n), y's axis 0 holds the B splines: pass axis=1 "
                "(or the axis of y along which x runs)"
            )
        n = x.shape[-1]
        if n < 2:
            raise ValueError("`x` must contain at least 2 elements.")
        if y.shape[axis] != n:
            raise ValueError(
                f"The length of `y` along `axis`={axis} doesn't match the length of `x`"
            )
        yy = np.moveaxis(y, axis, lead)
        if self._batched_input:
            if x.shape[0] != yy.shape[0]:
                raise ValueError(
                    f"x has {x.shape[0]} splines (rows) and y {yy.shape[0]} along axis 0"
                )
            rest = yy.shape[2:]
            batch = yy.shape[0]
        else:
            rest = yy.shape[1:]
            batch = 1
        k = int(np.prod(rest, dtype=np.int64))
        self.axis = axis
        self._rest = rest
        self._batch = batch
        self._k = k
        y3 = np.ascontiguousarray(yy).reshape(batch, n, k)
        if isinstance(given_y, np.ndarray) and np.may_share_memory(y3, given_y):
            # The points are read again by every evaluation (and for ``c``): a copy of
            # their own, so that later changes to the caller's y change nothing here.
            y3 = y3.copy()
        x2 = x.reshape(-1, n)
        if x2.shape[0] > 1 and np.array_equal(x2, np.broadcast_to(x2[0], x2.shape)):
            # One row of knots for all: evaluations then find each parameter's segment once.
            x2 = x2[:1]
        x2 = x2.copy()
        if rule == "periodic":
            if not np.allclose(y3[:, 0], y3[:, -1], rtol=1e-15, atol=1e-15):
                raise ValueError(
                    f"The first and last `y` point along axis {axis} must be identical "
                    "(within machine precision) when bc_type='periodic'."
                )
        d3 = None
        if dydx is not None:
            d = _floats(dydx, "dydx")
            if d.shape != y.shape:
                raise ValueError("`dydx` must have the same shape as `y`")
            d3 = np.ascontiguousarray(np.moveaxis(d, axis, lead)).reshape(batch, n, k)
        solve_rule = rule
        if rule == "periodic" and n == 2:
            # SciPy's periodic spline through 2 (equal) points: a constant.
            solve_rule, d3 = "tangents", np.zeros_like(y3)
        self._x2 = x2
        self._y3 = y3
        self._rule = rule
        self._x = x
        self._c = None
        if k == 0:
            # Nothing to interpolate (SciPy's zero-size y): an empty PPoly, no solve.
            if not np.all(np.isfinite(x2)) or not np.all(np.diff(x2, axis=1) > 0):
                raise ValueError("`x` must be strictly increasing sequence.")
            shape = ((batch,) if self._batched_input else ()) + (4, n - 1) + self._public_rest()
            self._c = np.zeros(shape)
        else:
            self._solved = _hermite.spline(x2, y3, solve_rule, sides, d3)
        if extrapolate is None:
            extrapolate = "periodic" if rule == "periodic" else self._default_extrapolate
        self.extrapolate = extrapolate

    def _public_rest(self):
        """The values per point as the caller sees them (without the complex pair)."""
        return self._rest[:-1] if self._complex else self._rest

    def _point_axis(self):
        return self.axis - 1 if self._batched_input else self.axis

    def _derived(self, c, extrapolate):
        return PPoly.construct_fast(c, self._breaks(), extrapolate, self._point_axis())

    def _slopes(self):
        out = np.empty((self._batch, self._x2.shape[1], self._k))
        self._solved.slopes(out)
        return out

    def _coeffs(self):
        """The coefficients in SciPy's PPoly layout, highest power first: shape
        ``(4, n - 1, ...)`` (for a batch, ``(B, 4, n - 1, ...)``), computed from the
        slopes on first use."""
        if self._c is None:
            m = self._slopes()
            y = self._y3
            h = np.diff(self._x2, axis=1)[:, :, None]
            delta = np.diff(y, axis=1) / h
            m0, m1 = m[:, :-1], m[:, 1:]
            c = np.empty((self._batch, 4) + delta.shape[1:])
            c[:, 0] = (m0 + m1 - 2 * delta) / h**2
            c[:, 1] = (3 * delta - 2 * m0 - m1) / h
            c[:, 2] = m0
            c[:, 3] = y[:, :-1]
            c = c.reshape((self._batch, 4, delta.shape[1]) + self._rest)
            if self._complex:
                c = c[..., 0] + 1j * c[..., 1]
            self._c = c if self._batched_input else c[0]
        return PPoly._coeffs(self)

    def _invalidate(self):
        """Drops the fast path: from now on every call is PPoly's arithmetic on ``c``."""
        self._solved = None
        self._open_twin = None

    @property
    def c(self):
        """The coefficients in SciPy's PPoly layout, highest power first: shape
        ``(4, n - 1, ...)`` (for a batch, ``(B, 4, n - 1, ...)``). Settable, as in SciPy:
        the object is then the piecewise polynomial of the new coefficients."""
        return self._coeffs()

    @c.setter
    def c(self, cval):
        self._invalidate()
        self._c = np.asarray(cval)

    @property
    def x(self):
        """The knots, shape ``(n,)`` (a batch: ``(B, n)``). Settable, as in SciPy."""
        return self._breaks()

    @x.setter
    def x(self, xval):
        self._coeffs()
        self._invalidate()
        self._x = np.asarray(xval)

    def extend(self, c, x):
        """Adds intervals, as :meth:`PPoly.extend`; the object is then a plain piecewise
        polynomial (PPoly's arithmetic)."""
        self._coeffs()
        self._invalidate()
        PPoly.extend(self, c, x)

    def to_ppoly(self):
        """The same curve as a plain :class:`PPoly` (copies of ``c`` and ``x``)."""
        return PPoly.construct_fast(self.c.copy(), self.x.copy(), self.extrapolate,
                                    self._point_axis())

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_solved", None)
        state.pop("_open_twin", None)
        if self._solved is not None:
            # The solved state: the slopes, from which the splines are made again as
            # Hermite splines (no end condition solved again).
            state["_kept_slopes"] = self._slopes()
        return state

    def __setstate__(self, state):
        slopes = state.pop("_kept_slopes", None)
        self.__dict__.update(state)
        if slopes is not None:
            self._solved = _hermite.spline(self._x2, self._y3, "tangents", None, slopes)
            if self._rule == "periodic":
                self._open_twin = self._solved

    def _twin(self):
        """For a periodic spline evaluated with extrapolate True or False: the same curve as
        an open Hermite spline through the same points and slopes, whose end cubics
        continue beyond the knots as SciPy's do."""
        if self._open_twin is None:
            self._open_twin = _hermite.spline(self._x2, self._y3, "tangents", None, self._slopes())
        return self._open_twin

    def _generic(self, x, nu, extrapolate, out, backend, dtype):
        """A call by PPoly's arithmetic, returned as the fast path would."""
        if backend == "gpu":
            raise ValueError(
                "backend='gpu' evaluates the solved splines only: nu 0, 1 or 2 of an object "
                "whose c and x were not set"
            )
        r = PPoly._evaluate(self, x, nu, extrapolate)
        if not self._complex:
            r = r.astype(dtype, copy=False)
        if out is None:
            return r
        if not isinstance(out, np.ndarray) or out.dtype != r.dtype:
            raise TypeError(f"out must be a numpy array of dtype {r.dtype}")
        if out.shape != r.shape:
            raise ValueError(f"out has shape {out.shape}, expected {r.shape}")
        out[...] = r
        return out

    def __call__(self, x, nu=0, extrapolate=None, *, out=None, backend=None, dtype=None):
        """Evaluates the ``nu``-th derivative at ``x``.

        Shapes as SciPy's: ``x.shape`` put in place of the interpolation axis of ``y``. For
        a batch, ``x`` of shape ``(m,)`` evaluates every spline there and ``(B, m)`` each at
        its own; the result has y's shape with ``m`` in place of ``n``.
        ``extrapolate``: None (this object's), True (the end cubics continue), False (NaN
        outside the knots) or ``'periodic'``.
        Keyword-only: ``out`` an array of the result's shape and dtype to write into;
        ``backend`` and ``dtype`` override the constructor's. ``nu`` 0, 1 or 2 of a spline
        as solved is the library's Hermite evaluation (float32 and the GPU too); any other
        order, or a spline whose ``c`` or ``x`` was set, is :class:`PPoly`'s (float64).
        """
        backend = _backend(self._backend if backend is None else backend)
        dtype = self._dtype if dtype is None else _dtype(dtype)
        if extrapolate is None:
            extrapolate = self.extrapolate
        fast = (self._solved is not None and not isinstance(nu, (bool, np.bool_))
                and isinstance(nu, numbers.Integral) and 0 <= nu <= 2)
        t = np.asarray(x)
        if t.dtype.kind == "c":
            raise ValueError("x must be real: complex evaluation points are not supported")
        t = _floats(t, "x")
        if fast and not np.all(np.isfinite(t)):
            # SciPy's values at infinite parameters (the end polynomials there): PPoly's.
            fast = False
        if not fast:
            return self._generic(t, nu, extrapolate, out, backend, dtype)
        if self._complex and out is not None:
            raise TypeError("out= is for real splines")
        if self._batched_input:
            if t.ndim == 1:
                t2 = t.reshape(1, -1)
            elif t.ndim == 2 and t.shape[0] == self._batch:
                t2 = t
            else:
                raise ValueError(
                    f"for {self._batch} splines, x must have shape (m,) or "
                    f"({self._batch}, m), not {t.shape}"
                )
            m = t2.shape[1]
        else:
            t2 = t.reshape(1, -1)
            m = t2.shape[1]
        solved = self._solved
        if extrapolate == "periodic":
            # SciPy's rule: t wrapped into [x_0, x_{n-1}], each spline by its own knots.
            lo, hi = self._x2[:, :1], self._x2[:, -1:]
            t2 = np.ascontiguousarray(lo + np.mod(t2 - lo, hi - lo))
            mode = "extend"
        elif extrapolate in (True, False) or isinstance(extrapolate, (bool, np.bool_)):
            mode = "extend" if extrapolate else "nan"
            if self._rule == "periodic":
                solved = self._twin()
        else:
            raise ValueError(f"extrapolate={extrapolate!r}: expected None, True, False or 'periodic'")
        # The library writes (B, m, k); the result is that array reshaped and its axes
        # moved as SciPy moves them (a view, no copy).
        if self._batched_input:
            flat_shape = (self._batch, m) + self._rest
        else:
            flat_shape = t.shape + self._rest
        if out is not None:
            if not isinstance(out, np.ndarray) or out.dtype != dtype:
                raise TypeError(f"out must be a numpy array of dtype {dtype}")
            expected = self._result_shape(flat_shape, t.ndim)
            if out.shape != expected:
                raise ValueError(f"out has shape {out.shape}, expected {expected}")
            view = self._unmove(out, t.ndim)
            direct = view.flags.c_contiguous and view.flags.writeable
            buffer = view if direct else _hermite.empty_output(flat_shape, dtype.char)
        else:
            buffer = _hermite.empty_output(flat_shape, dtype.char)
        flat = buffer.reshape(self._batch, m, self._k)
        solved.eval(t2, int(nu), mode, flat, backend)
        if out is not None:
            if not direct:
                view[...] = buffer
            return out
        r = self._move(buffer, t.ndim)
        if self._complex:
            r = np.asarray(r[..., 0] + 1j * r[..., 1])
        return r

    def _moves(self, t_ndim):
        """The axes permutation SciPy applies to a result of shape ``t.shape + rest``."""
        if self._batched_input:
            ndim = 2 + len(self._rest)
            order = list(range(ndim))
            order = [0] + order[2:self.axis + 1] + [1] + order[self.axis + 1:]
            return order
        ndim = t_ndim + len(self._rest)
        order = list(range(ndim))
        return order[t_ndim:t_ndim + self.axis] + order[:t_ndim] + order[t_ndim + self.axis:]

    def _result_shape(self, flat_shape, t_ndim):
        return tuple(flat_shape[i] for i in self._moves(t_ndim))

    def _move(self, a, t_ndim):
        return a.transpose(self._moves(t_ndim))

    def _unmove(self, a, t_ndim):
        return a.transpose(np.argsort(self._moves(t_ndim)))


def _side(spec, rest, batch, batched, complex_pair=False):
    """One end of SciPy's ``bc_type`` pair as ``(name, values)`` for the library (with
    ``complex_pair``, each value as its real and imaginary parts, as y is then)."""
    k = int(np.prod(rest, dtype=np.int64)) * (2 if complex_pair else 1)
    if isinstance(spec, str):
        if spec == "clamped":
            return ("first", np.zeros((1, k)))
        if spec in ("natural", "not-a-knot"):
            return (spec, None)
        raise ValueError(f"bc_type {spec!r} is not allowed at one end")
    try:
        order, value = spec
    except (TypeError, ValueError):
        raise ValueError(f"bc_type end {spec!r}: expected a string or (order, value)") from None
    if order not in (1, 2):
        raise ValueError("The specified derivative order must be 1 or 2.")
    if complex_pair:
        value = np.asarray(value, dtype=np.complex128)
        pair = np.stack([value.real, value.imag], axis=-1)
        value = value.real
    else:
        value = pair = _floats(value, "bc_type value")
    if batched and value.shape == (batch,) + tuple(rest):
        rows = pair.reshape(batch, k)
    else:
        if value.shape != tuple(rest):
            raise ValueError(
                f"`deriv_value` shape {value.shape} is not the expected one {tuple(rest)}."
            )
        rows = pair.reshape(1, k)
    return ("first" if order == 1 else "second", np.ascontiguousarray(rows, dtype=np.float64))


class CubicHermiteSpline(_PiecewiseCubic):
    """Piecewise cubic with given first derivatives, as ``scipy.interpolate.CubicHermiteSpline``.

    ``CubicHermiteSpline(x, y, dydx, axis=0, extrapolate=None, *, backend='cpu',
    dtype=numpy.float64)``: ``dydx`` has y's shape. Batches, calls and the differences from
    SciPy's are those of :class:`CubicSpline`.
    """

    def __init__(self, x, y, dydx, axis=0, extrapolate=None, *, backend="cpu", dtype=np.float64):
        super().__init__(x, y, axis, "tangents", extrapolate, None, dydx, backend=backend,
                         dtype=dtype)


class CubicSpline(CubicHermiteSpline):
    """Cubic spline interpolation, as ``scipy.interpolate.CubicSpline``.

    ``CubicSpline(x, y, axis=0, bc_type='not-a-knot', extrapolate=None, *, backend='cpu',
    dtype=numpy.float64)``; call it as ``s(t, nu=0, extrapolate=None, *, out=None)``.

    ``bc_type``: ``'not-a-knot'``, ``'natural'``, ``'clamped'``, ``'periodic'`` (y's first
    and last values equal), or a pair ``(start, end)``, each one of those strings (not
    periodic) or ``(order, value)`` with order 1 or 2 and value of y's shape without the
    axis (for a batch, also ``(B, ...)``: one per spline).

    A batch: ``x`` of shape ``(B, n)``, y of shape ``(B, n, ...)`` with ``axis=1``, is B
    splines, each on its own knots; ``s(t)`` with t of shape ``(m,)`` evaluates all there,
    ``(B, m)`` each at its own, giving ``(B, m, ...)``.

    It is a :class:`PPoly` (through :class:`CubicHermiteSpline`, as SciPy's): ``nu`` of any
    order, ``derivative``, ``antiderivative``, ``integrate``, ``solve``, ``roots``,
    ``extend``, batched too; complex ``y`` interpolates the real and imaginary parts.

    How it differs from SciPy's: knots closer than 1e-12 of their span are refused with the
    library's message; errors name the spline (``spline 0: ...``, the batch entry).
    ``dtype=numpy.float32`` returns float32 from the fast path (on the CPU the float64
    values rounded; within ``F32_TOLERANCE`` of them) and allows ``backend='gpu'``, whose
    float32 arithmetic refuses values beyond about 5e36 (float32's range over 64); those
    two are for ``nu`` 0 to 2 of a spline whose ``c`` and ``x`` were not set (the rest is
    PPoly's float64 arithmetic, rounded).
    """

    def __init__(self, x, y, axis=0, bc_type="not-a-knot", extrapolate=None, *,
                 backend="cpu", dtype=np.float64):
        rule, sides = "pair", None
        if isinstance(bc_type, str):
            if bc_type in ("natural", "not-a-knot", "periodic"):
                rule = bc_type
            elif bc_type == "clamped":
                sides = ("clamped", "clamped")
            else:
                raise ValueError(f"bc_type {bc_type!r} is not allowed.")
        else:
            try:
                start, end = bc_type
            except (TypeError, ValueError):
                raise ValueError(f"bc_type {bc_type!r}: expected a string or a pair") from None
            sides = (start, end)
        if sides is not None:
            y_arr = np.asarray(y)
            valued = [s[1] for s in sides if isinstance(s, (tuple, list)) and len(s) == 2]
            complex_pair = y_arr.dtype.kind == "c" or any(np.iscomplexobj(v) for v in valued)
            if complex_pair:
                y = y_arr = y_arr.astype(np.complex128)
            ax = int(axis) % max(y_arr.ndim, 1)
            shape = list(y_arr.shape)
            del shape[ax]
            batched = np.ndim(x) == 2
            rest = shape[1:] if batched else shape
            batch = shape[0] if batched and shape else 1
            sides = tuple(_side(s, rest, batch, batched, complex_pair) for s in sides)
        _PiecewiseCubic.__init__(self, x, y, axis, rule, extrapolate, sides, backend=backend,
                                 dtype=dtype)
        self.bc_type = bc_type


class PchipInterpolator(CubicHermiteSpline):
    """Shape-preserving piecewise cubic (PCHIP), as ``scipy.interpolate.PchipInterpolator``.

    ``PchipInterpolator(x, y, axis=0, extrapolate=None, *, backend='cpu', dtype=numpy.float64)``.
    Batches, calls and the differences from SciPy's are those of :class:`CubicSpline`.
    """

    _complex_ok = False

    def __init__(self, x, y, axis=0, extrapolate=None, *, backend="cpu", dtype=np.float64):
        _PiecewiseCubic.__init__(self, x, y, axis, "pchip", extrapolate, backend=backend,
                                 dtype=dtype)


class Akima1DInterpolator(CubicHermiteSpline):
    """Akima's (or the modified Akima, ``method='makima'``) piecewise cubic, as
    ``scipy.interpolate.Akima1DInterpolator``.

    ``Akima1DInterpolator(x, y, axis=0, *, method='akima', extrapolate=None, backend='cpu',
    dtype=numpy.float64)``; as SciPy's, ``extrapolate=None`` means False (NaN outside the
    knots). Batches, calls and the differences from SciPy's are those of :class:`CubicSpline`.
    """

    _default_extrapolate = False
    _complex_ok = False

    def __init__(self, x, y, axis=0, *, method="akima", extrapolate=None, backend="cpu",
                 dtype=np.float64):
        if method not in ("akima", "makima"):
            raise NotImplementedError(f"`method`={method} is unsupported.")
        _PiecewiseCubic.__init__(self, x, y, axis, method, extrapolate, backend=backend,
                                 dtype=dtype)
        self.method = method

    def extend(self, c, x):
        """Not offered, as by SciPy."""
        raise NotImplementedError("Extending a 1-D Akima interpolator is not yet implemented")


class Samples:
    """The result of a :class:`Curves` evaluation, laid out as the command's NPY output.

    Attributes: ``points`` (samples, dim), float32 (or float64 for ``precision='f64'``);
    ``offsets`` (splines,) uint64, the first sample of each spline (``OUT.offsets.npy``);
    ``t`` (samples,) float64, each sample's knot parameter, where the command writes
    ``OUT.t.npy`` (``tessellate`` and ``at``; None for ``sample``); ``derivatives`` and
    ``second_derivatives`` (as points, or None when not asked for); ``backend``, what
    evaluated them.
    """

    def __init__(self, arrays):
        self.points = arrays["points"]
        self.offsets = arrays["offsets"]
        self.t = arrays["t"]
        self.derivatives = arrays.get("derivatives")
        self.second_derivatives = arrays.get("second_derivatives")
        self.backend = arrays["backend"]

    def __len__(self):
        return self.points.shape[0]

    def spline(self, s):
        """The positions of spline ``s``."""
        start = int(self.offsets[s])
        stop = int(self.offsets[s + 1]) if s + 1 < len(self.offsets) else len(self)
        return self.points[start:stop]

    def __repr__(self):
        return (f"Samples({len(self)} samples of {len(self.offsets)} splines, dim "
                f"{self.points.shape[1]}, {self.points.dtype}, on {self.backend})")


def _end_text(end):
    """An end condition as the command's ``--end`` text: a name, or a JSON ``[START, END]``
    pair (a tuple) of ``'natural'``, ``'not-a-knot'``, ``{'first': [...]}``,
    ``{'second': [...]}`` or SciPy's ``(1, values)`` / ``(2, values)``."""
    if isinstance(end, str):
        return end
    if isinstance(end, tuple) and len(end) == 2:
        def side(s):
            if isinstance(s, str) or isinstance(s, dict):
                return {k: np.asarray(v, dtype=float).tolist() for k, v in s.items()} \
                    if isinstance(s, dict) else s
            order, value = s
            name = {1: "first", 2: "second"}.get(order)
            if name is None:
                raise ValueError(f"end side {s!r}: the order must be 1 or 2")
            return {name: np.asarray(value, dtype=float).ravel().tolist()}

        return json.dumps([side(end[0]), side(end[1])])
    raise TypeError(f"end {end!r}: expected a name or a (START, END) tuple")


class Curves:
    """A ragged batch of splines, as the ``hermite`` command reads it, validated and solved
    when built (a bad input raises ``ValueError`` here, naming the spline).

    ``Curves(points, offsets, end='natural', knots='uniform', tangents=None)``:

    * ``points``: (P, D) float32 or float64, D from 1 to 4 (a 1-D array is D = 1);
    * ``offsets``: the first point of each spline (int or uint, starting at 0, increasing);
    * ``end``: any of the command's ends (``natural``, ``clamped``, ``not-a-knot``,
      ``periodic``, ``catmull-rom``, ``pchip``, ``akima``, ``makima``, or a tuple pair
      ``(START, END)``), one for all, or a list of them, one per spline;
    * ``knots``: ``'uniform'``, ``'chordal'``, ``'centripetal'``, or a (P,) array of
      per-point knots (a periodic spline's closing knot follows its last one by the mean
      of its gaps, as the command does with ``IN.knots.npy``);
    * ``tangents``: (P, D) explicit slopes, one per point; ``end`` must then stay
  ``'natural'`` (tangents leave no end condition to choose: any other ``end`` is a
  ``ValueError``).

    ``sample``, ``tessellate`` and ``at`` return :class:`Samples`.
    """

    def __init__(self, points, offsets, end="natural", knots="uniform", tangents=None):
        p = _floats(points, "points")
        if p.ndim == 1:
            p = p.reshape(-1, 1)
        if p.ndim != 2:
            raise ValueError(f"points must have shape (P, D), not {p.shape}")
        total = p.shape[0]
        o = np.asarray(offsets)
        if o.ndim != 1 or (o.size and o.dtype.kind not in "iu"):
            raise TypeError("offsets must be a 1-D integer array (each spline's first point)")
        o = o.astype(np.int64, copy=False)
        if o.size == 0 and total:
            raise ValueError(f"no offsets (so no spline), but there are {total} points")
        if o.size:
            if o[0] != 0:
                raise ValueError(f"offset 0 ({o[0]}) is not 0")
            bad = np.flatnonzero(np.diff(o) <= 0)
            if bad.size:
                i = int(bad[0]) + 1
                raise ValueError(
                    f"offset {i} ({o[i]}) is not greater than offset {i - 1} ({o[i - 1]})"
                )
            if o[-1] >= total:
                raise ValueError(
                    f"offset {o.size - 1} ({o[-1]}) is past the end ({total} points)"
                )
        full = np.append(o, total).astype(np.uint64) if o.size else np.zeros(1, np.uint64)
        if isinstance(end, list):
            ends = [_end_text(e) for e in end]
        else:
            ends = [_end_text(end)]
        knot_values = None
        if isinstance(knots, str):
            name = knots
        else:
            name, knot_values = "uniform", _floats(knots, "knots").ravel()
        t = None
        if tangents is not None:
            if not (isinstance(end, str) and end == "natural"):
                raise ValueError(
                    f"end={end!r} with tangents: the tangents give every slope, so no end "
                    "condition applies; leave end at its default ('natural')"
                )
            t = _floats(tangents, "tangents").reshape(total, -1)
        self._curves = _hermite.curves(p, full, ends, name, knot_values, t)
        self.dim = self._curves.dim

    def __len__(self):
        return len(self._curves)

    def _evaluate(self, how, value, params, param_offsets, extrapolate, derivatives, backend,
                  precision):
        return Samples(self._curves.evaluate({
            "how": how, "value": value, "params": params, "param_offsets": param_offsets,
            "extrapolate": extrapolate, "derivatives": int(derivatives),
            "backend": _backend(backend), "precision": precision,
        }))

    def sample(self, samples=16, derivatives=0, backend="auto", precision="f32"):
        """``samples`` per segment (the command's ``--samples S``), then each spline's final
        knot: a spline of m segments gives m*S + 1 samples."""
        return self._evaluate("samples", float(samples), None, None, "extend", derivatives,
                              backend, precision)

    def tessellate(self, tolerance, derivatives=0, backend="auto", precision="f32"):
        """As many samples per segment as keep each polyline within ``tolerance`` (the
        points' units) of its curve (the command's ``--tolerance T``)."""
        return self._evaluate("tolerance", float(tolerance), None, None, "extend", derivatives,
                              backend, precision)

    def at(self, params, param_offsets, extrapolate="extend", derivatives=0, backend="auto",
           precision="f32"):
        """At given knot parameters (the command's ``--at PARAMS``): ``params`` (N,) float,
        spline after spline, ``param_offsets`` each spline's first one. Outside the knots
        ``extrapolate`` (``'extend'``, ``'clamp'`` or ``'nan'``) decides; periodic splines
        wrap."""
        v = _floats(params, "params").ravel()
        o = np.asarray(param_offsets)
        if o.ndim != 1 or (o.size and o.dtype.kind not in "iu"):
            raise TypeError("param_offsets must be a 1-D integer array")
        if o.size != len(self):
            raise ValueError(f"{o.size} parameter offsets for {len(self)} splines")
        if o.size and (o.min() < 0 or o.max() > v.size):
            raise ValueError("parameter offsets must lie within the parameters")
        full = np.append(o, v.size).astype(np.uint64)
        return self._evaluate("at", 0.0, v, full, extrapolate, derivatives, backend, precision)

    def _per_spline(self, v, name):
        v = np.asarray(v, dtype=np.float64)
        if v.ndim == 0:
            return np.full(len(self), float(v))
        if v.shape != (len(self),):
            raise ValueError(f"{name} of shape {v.shape}: expected a scalar or shape "
                             f"({len(self)},), one per spline")
        return np.ascontiguousarray(v)

    def lengths(self):
        """Each spline's arc length, (splines,) float64 (the library's
        ``Curves::lengths``)."""
        return _hermite.curves_lengths(self._curves)

    def integrate(self, a, b):
        """Each spline's integral of its coordinates over the knot parameter from ``a`` to
        ``b`` (scalars or one per spline; the end cubics continue beyond the knots):
        (splines, dim) float64."""
        return _hermite.curves_integrate(self._curves, self._per_spline(a, "a"),
                                         self._per_spline(b, "b"))

    def roots(self, value, dim=0):
        """Where each spline's coordinate ``dim`` equals ``value`` (a scalar or one per
        spline), within its knots: the knot parameters as a ragged pair ``(values,
        offsets)``, spline ``s``'s at ``values[offsets[s]:offsets[s + 1]]`` (a segment lying
        on ``value`` gives its start, then NaN)."""
        if isinstance(dim, bool) or not isinstance(dim, numbers.Integral) \
                or not 0 <= dim < self.dim:
            raise ValueError(f"dim={dim!r}: the curves have {self.dim} coordinates")
        return _hermite.curves_roots(self._curves, self._per_spline(value, "value"), int(dim))


def adapters():
    """Every GPU adapter wgpu finds, best first (``WGPU_BACKEND`` and ``WGPU_ADAPTER_NAME``
    narrow the search, as for the command): the list ``hermite info --json`` gives under
    ``"adapters"``, each a dict with the same keys: index, name, vendor, device, device_type,
    driver, driver_info, backend, subgroup_min_size, subgroup_max_size, timestamps,
    features, limits, chosen (the adapter ``backend='gpu'`` takes), auto (the one
    ``backend='auto'`` takes) and why."""
    return json.loads(_hermite.info_json())["adapters"]


def check(splines=10_000, seed=1, tolerance=None, samples=16):
    """Checks the chosen GPU adapter against the f64 reference, as ``hermite check --json``
    does, and returns the dict it prints: the same random batches from ``seed`` (``splines``
    splines over dimensions 1 to 4, every end condition and knot spacing), sampled
    ``samples`` per segment and at random parameters with first and second derivatives,
    compared under ``F32_TOLERANCE``; with ``tolerance``, also sampled within it and the
    polylines measured against the curves in f64 (``polyline``). Keys: hermite_version,
    host, adapter, device, splines, seed, samples_per_segment, tolerance, samples,
    max_abs_error, max_relative_error, worst_spline, outside, polyline, passed, seconds,
    sampling (per way of sampling) and breakdown (per end condition x knot spacing x dim).
    Raises ``RuntimeError`` when there is no adapter."""
    if tolerance is not None:
        tolerance = float(tolerance)
    return json.loads(_hermite.check_json(int(splines), int(seed), int(samples), tolerance))
