"""``PPoly``: piecewise polynomials of any degree in SciPy's layout, their calculus done by
the library (``hermite::PPoly``, f64, the GIL released); the arrays are shaped here."""

import numbers

import numpy as np

from . import _hermite


def _order(nu, what="nu"):
    if isinstance(nu, (bool, np.bool_)) or not isinstance(nu, numbers.Integral):
        raise ValueError(f"{what}={nu!r}: expected an integer")
    return int(nu)


def _real_parts(c):
    """``c`` as the real arrays the library reads: ``[c]``, or ``[c.real, c.imag]``."""
    if np.iscomplexobj(c):
        return [np.ascontiguousarray(c.real), np.ascontiguousarray(c.imag)]
    return [c]


def _join(parts):
    return parts[0] if len(parts) == 1 else np.asarray(parts[0] + 1j * parts[1])


class PPoly:
    """Piecewise polynomial in the power basis, as ``scipy.interpolate.PPoly``.

    ``PPoly(c, x, extrapolate=None, axis=0)``: ``c`` of shape ``(k, m, ...)``, the
    coefficients of the ``m`` intervals' polynomials of degree ``k - 1``, highest power
    first, in the local variable ``t - x[i]``; ``x`` the ``m + 1`` breakpoints, increasing
    or decreasing. ``extrapolate``: True (the end polynomials continue, the default),
    False (NaN outside) or ``'periodic'``. ``axis``: where the evaluation points' axes go
    in a result, as SciPy's.

    A batch: ``x`` of shape ``(B, m + 1)`` and ``c`` of shape ``(B, k, m, ...)`` are B
    piecewise polynomials, each on its own breakpoints; ``p(t)`` with ``t`` of shape ``(r,)``
    evaluates all there and ``(B, r)`` each at its own, giving ``(B, ...)`` with r placed
    as for one of them; ``integrate(a, b)`` takes scalars or ``(B,)`` arrays, ``solve(y)``
    a scalar or ``(B,)``; ``derivative()`` and ``antiderivative()`` keep the batch.

    Methods as SciPy's: ``__call__(x, nu=0, extrapolate=None)``, ``derivative(nu=1)``,
    ``antiderivative(nu=1)``, ``integrate(a, b, extrapolate=None)``, ``solve(y=0.0,
    discontinuity=True, extrapolate=None)``, ``roots(discontinuity=True,
    extrapolate=None)``, ``extend(c, x)``, ``construct_fast``, ``from_spline`` (which needs
    SciPy to read a B-spline). Complex coefficients are evaluated, differentiated and
    integrated as their real and imaginary parts; their roots are refused, as by SciPy.
    """

    def __init__(self, c, x, extrapolate=None, axis=0):
        c = np.asarray(c)
        x = np.asarray(x)
        if x.dtype.kind == "c":
            raise ValueError("x must be real: complex breakpoints are not supported")
        x = np.ascontiguousarray(x, dtype=np.float64)
        if extrapolate is None:
            extrapolate = True
        elif extrapolate != "periodic":
            extrapolate = bool(extrapolate)
        self.extrapolate = extrapolate
        batched = x.ndim == 2
        lead = 1 if batched else 0
        if c.ndim < 2 + lead:
            raise ValueError("Coefficients array must be at least 2-dimensional.")
        if not (0 <= axis < c.ndim - 1 - lead):
            raise ValueError(f"axis={axis} must be between 0 and {c.ndim - 1 - lead}")
        self.axis = axis
        if axis != 0:
            c = np.moveaxis(c, lead + axis + 1, lead)
            c = np.moveaxis(c, lead + axis + 1, lead)
        if x.ndim not in (1, 2):
            raise ValueError("x must be 1-dimensional")
        if x.shape[-1] < 2:
            raise ValueError("at least 2 breakpoints are needed")
        if c.shape[lead] == 0:
            raise ValueError("polynomial must be at least of order 0")
        if c.shape[lead + 1] != x.shape[-1] - 1:
            raise ValueError("number of coefficients != len(x)-1")
        if batched and c.shape[0] != x.shape[0]:
            raise ValueError(f"x has {x.shape[0]} rows (batch entries), c {c.shape[0]}")
        for b, row in enumerate(x.reshape(-1, x.shape[-1])):
            dx = np.diff(row)
            if not (np.all(dx >= 0) or np.all(dx <= 0)):
                where = f"spline {b}: " if batched else ""
                raise ValueError(f"{where}`x` must be strictly increasing or decreasing.")
        dtype = np.complex128 if np.iscomplexobj(c) else np.float64
        self._c = np.ascontiguousarray(c, dtype=dtype)
        self._x = x

    # -- the state -------------------------------------------------------------------

    def _coeffs(self):
        """The coefficients, axis-0 layout, C-contiguous float64 or complex128."""
        c = self._c
        if not (c.flags.c_contiguous and c.dtype in (np.float64, np.complex128)):
            dtype = np.complex128 if np.iscomplexobj(c) else np.float64
            c = self._c = np.ascontiguousarray(c, dtype=dtype)
        return c

    def _breaks(self):
        x = self._x
        if not (x.flags.c_contiguous and x.dtype == np.float64):
            x = self._x = np.ascontiguousarray(x, dtype=np.float64)
        return x

    @property
    def _batched(self):
        return np.ndim(self._x) == 2

    @property
    def c(self):
        """The coefficients, shape ``(k, m, ...)`` (a batch: ``(B, k, m, ...)``)."""
        return self._coeffs()

    @c.setter
    def c(self, cval):
        self._c = np.asarray(cval)

    @property
    def x(self):
        """The breakpoints, shape ``(m + 1,)`` (a batch: ``(B, m + 1)``)."""
        return self._breaks()

    @x.setter
    def x(self, xval):
        self._x = np.asarray(xval)

    @classmethod
    def construct_fast(cls, c, x, extrapolate=None, axis=0):
        """A piecewise polynomial from ``c`` and ``x`` as they are: no checks, no copies."""
        self = object.__new__(cls)
        self._c = np.asarray(c)
        self._x = np.asarray(x)
        self.axis = axis
        self.extrapolate = True if extrapolate is None else extrapolate
        return self

    def _derived(self, c, extrapolate):
        """A piecewise polynomial on these breakpoints (SciPy's ``construct_fast`` of
        ``type(self)``)."""
        return self.construct_fast(c, self._breaks(), extrapolate, self.axis)

    def _flat(self):
        """``(parts, x2, shape)``: the coefficients as ``(B, k, m, N)`` real arrays, the
        breakpoints ``(B, m + 1)``, and the trailing shape (the values per point)."""
        c = self._coeffs()
        x = self._breaks()
        lead = 1 if self._batched else 0
        if c.shape[lead + 1] != x.shape[-1] - 1:
            raise ValueError(
                f"c has {c.shape[lead + 1]} intervals for {x.shape[-1]} breakpoints"
            )
        rest = c.shape[lead + 2:]
        batch = c.shape[0] if lead else 1
        if lead and x.shape[0] != batch:
            raise ValueError(f"x has {x.shape[0]} rows (batch entries), c {batch}")
        shape4 = (batch, c.shape[lead], c.shape[lead + 1], int(np.prod(rest, dtype=np.int64)))
        parts = [np.ascontiguousarray(p).reshape(shape4) for p in _real_parts(c)]
        return parts, x.reshape(batch, -1), rest

    def _unflat(self, flat, k):
        """A ``(B, k, m, N)`` array back in this object's layout."""
        lead = 1 if self._batched else 0
        c = self._coeffs()
        rest = c.shape[lead + 2:]
        shape = ((flat.shape[0],) if lead else ()) + (k, flat.shape[2]) + rest
        return flat.reshape(shape)

    # -- evaluation ------------------------------------------------------------------

    def _times(self, x, batch):
        """The evaluation points as ``(rows, r)`` float64 and the shape they give."""
        t = np.asarray(x)
        if t.dtype.kind == "c":
            raise ValueError("x must be real: complex evaluation points are not supported")
        t = np.asarray(t, dtype=np.float64)
        if self._batched:
            if t.ndim == 0:
                t = t.reshape(1)
            if t.ndim == 1:
                return np.ascontiguousarray(t.reshape(1, -1)), t.shape
            if t.ndim == 2 and t.shape[0] == batch:
                return np.ascontiguousarray(t), t.shape[1:]
            raise ValueError(
                f"for {batch} splines, x must have shape (m,) or ({batch}, m), not {t.shape}"
            )
        return np.ascontiguousarray(t.reshape(1, -1)), t.shape

    def _arrange(self, out, t_shape, rest):
        """The library's ``(B, r, N)`` result in SciPy's shape: the points' axes at
        ``axis``."""
        if self._batched:
            out = out.reshape((out.shape[0],) + t_shape + rest)
            t_ndim, lead = len(t_shape), 1
        else:
            out = out.reshape(t_shape + rest)
            t_ndim, lead = len(t_shape), 0
        axis = self._point_axis()
        if axis != 0:
            order = list(range(lead, out.ndim))
            moved = (order[t_ndim:t_ndim + axis] + order[:t_ndim]
                     + order[t_ndim + axis:])
            out = out.transpose(list(range(lead)) + moved)
        return out

    def _point_axis(self):
        """Where the points' axes go among one polynomial's values (SciPy's ``axis``)."""
        return self.axis

    def _evaluate(self, x, nu, extrapolate):
        nu = _order(nu)
        if nu < 0:
            raise ValueError("Order of derivative cannot be negative")
        if extrapolate is None:
            extrapolate = self.extrapolate
        parts, x2, rest = self._flat()
        batch = x2.shape[0]
        t2, t_shape = self._times(x, batch)
        if extrapolate == "periodic":
            lo, hi = x2[:, :1], x2[:, -1:]
            t2 = np.ascontiguousarray(lo + np.mod(t2 - lo, hi - lo))
            extrapolate = False
        elif extrapolate not in (True, False):
            raise ValueError(
                f"extrapolate={extrapolate!r}: expected None, True, False or 'periodic'"
            )
        values = []
        for c4 in parts:
            out = np.empty((batch, t2.shape[1], c4.shape[3]))
            _hermite.ppoly_eval(c4, x2, t2, nu, bool(extrapolate), out)
            values.append(out)
        return self._arrange(_join(values), t_shape, rest)

    def __call__(self, x, nu=0, extrapolate=None):
        """The ``nu``-th derivative (``nu >= 0``) at ``x``; SciPy's shapes."""
        return self._evaluate(x, nu, extrapolate)

    # -- calculus --------------------------------------------------------------------

    def _transformed(self, nu):
        parts, x2, _ = self._flat()
        flats = [_hermite.ppoly_derivative(c4, x2, nu) for c4 in parts]
        return self._unflat(_join(flats), flats[0].shape[1])

    def derivative(self, nu=1):
        """The ``nu``-th derivative as a piecewise polynomial (negative ``nu``: the
        antiderivative)."""
        nu = _order(nu)
        if nu < 0:
            return self.antiderivative(-nu)
        return self._derived(self._transformed(nu), self.extrapolate)

    def antiderivative(self, nu=1):
        """The ``nu``-th antiderivative, zero at ``x[0]`` and continuous (negative ``nu``:
        the derivative). ``'periodic'`` extrapolation becomes False, as in SciPy."""
        nu = _order(nu)
        if nu <= 0:
            return self.derivative(-nu)
        extrapolate = False if self.extrapolate == "periodic" else self.extrapolate
        return self._derived(self._transformed(-nu), extrapolate)

    def _bounds(self, v, batch, name):
        v = np.asarray(v)
        if v.dtype.kind == "c":
            raise ValueError(f"{name} must be real")
        v = np.asarray(v, dtype=np.float64)
        if v.ndim == 0:
            return np.full(batch, float(v))
        if self._batched and v.shape == (batch,):
            return np.ascontiguousarray(v)
        expected = f"a scalar or shape ({batch},)" if self._batched else "a scalar"
        raise ValueError(f"{name} of shape {v.shape}: expected {expected}")

    def integrate(self, a, b, extrapolate=None):
        """The definite integral from ``a`` to ``b`` (SciPy's shape: the values per point;
        a batch: ``(B, ...)``, with ``a``, ``b`` scalars or ``(B,)``)."""
        if extrapolate is None:
            extrapolate = self.extrapolate
        parts, x2, rest = self._flat()
        batch = x2.shape[0]
        a = self._bounds(a, batch, "a")
        b = self._bounds(b, batch, "b")
        mode = "periodic" if extrapolate == "periodic" else str(bool(extrapolate)).lower()
        values = []
        for c4 in parts:
            out = np.empty((batch, c4.shape[3]))
            _hermite.ppoly_integrate(c4, x2, a, b, mode, out)
            values.append(out)
        out = _join(values)
        if self._batched:
            return out.reshape((batch,) + rest)
        return out.reshape(rest)

    def solve(self, y=0.0, discontinuity=True, extrapolate=None, *, ragged=False):
        """The real solutions of ``p(t) = y`` per polynomial, as SciPy's: an array (for
        one value per point) or an object array of arrays shaped as the values per point
        (a batch: ``(B, ...)``, with ``y`` a scalar or ``(B,)``). ``ragged=True`` gives
        ``(values, offsets)`` instead: all roots, polynomial after polynomial in C order,
        and the ``B * N + 1`` offsets of each one's first root."""
        if extrapolate is None:
            extrapolate = self.extrapolate
        c = self._coeffs()
        if np.iscomplexobj(c):
            raise ValueError("Root finding is only for real-valued polynomials")
        parts, x2, rest = self._flat()
        batch = x2.shape[0]
        y = np.asarray(y)
        if y.ndim == 0:
            yb = np.full(batch, float(y))
        elif self._batched and y.shape == (batch,):
            yb = np.ascontiguousarray(y, dtype=np.float64)
        else:
            raise ValueError(f"y of shape {y.shape}: expected a scalar"
                             + (f" or shape ({batch},)" if self._batched else ""))
        values, offsets = _hermite.ppoly_solve(parts[0], x2, yb, bool(discontinuity),
                                                bool(extrapolate))
        if ragged:
            return values, offsets
        n = len(offsets) - 1
        if not self._batched and c.ndim == 2:
            return values[offsets[0]:offsets[1]].copy()
        r = np.empty(n, dtype=object)
        for j in range(n):
            r[j] = values[offsets[j]:offsets[j + 1]].copy()
        return r.reshape(((batch,) if self._batched else ()) + rest)

    def roots(self, discontinuity=True, extrapolate=None, *, ragged=False):
        """``solve(0, discontinuity, extrapolate)``."""
        return self.solve(0, discontinuity, extrapolate, ragged=ragged)

    # -- building --------------------------------------------------------------------

    def extend(self, c, x):
        """Adds intervals ``x`` (with coefficients ``c``) before or after these, as SciPy's
        ``extend`` (not for a batch)."""
        if self._batched:
            raise ValueError("extend: a batch's entries have their own breakpoints; "
                             "extend one PPoly at a time")
        c = np.asarray(c)
        x = np.asarray(x)
        own_c, own_x = self._coeffs(), self._breaks()
        if c.ndim < 2:
            raise ValueError("invalid dimensions for c")
        if x.ndim != 1:
            raise ValueError("invalid dimensions for x")
        if x.shape[0] != c.shape[1]:
            raise ValueError(f"Shapes of x {x.shape} and c {c.shape} are incompatible")
        if c.shape[2:] != own_c.shape[2:] or c.ndim != own_c.ndim:
            raise ValueError(
                f"Shapes of c {c.shape} and self._c {own_c.shape} are incompatible"
            )
        if c.size == 0:
            return
        dx = np.diff(x)
        if not (np.all(dx >= 0) or np.all(dx <= 0)):
            raise ValueError("`x` is not sorted.")
        if own_x[-1] >= own_x[0]:
            if not x[-1] >= x[0]:
                raise ValueError("`x` is in the different order than `self.x`.")
            if x[0] >= own_x[-1]:
                action = "append"
            elif x[-1] <= own_x[0]:
                action = "prepend"
            else:
                raise ValueError("`x` is neither on the left or on the right from `self.x`.")
        else:
            if not x[-1] <= x[0]:
                raise ValueError("`x` is in the different order than `self.x`.")
            if x[0] <= own_x[-1]:
                action = "append"
            elif x[-1] >= own_x[0]:
                action = "prepend"
            else:
                raise ValueError("`x` is neither on the left or on the right from `self.x`.")
        dtype = np.complex128 if (np.iscomplexobj(c) or np.iscomplexobj(own_c)) \
            else np.float64
        k2 = max(c.shape[0], own_c.shape[0])
        c2 = np.zeros((k2, own_c.shape[1] + c.shape[1]) + own_c.shape[2:], dtype=dtype)
        if action == "append":
            c2[k2 - own_c.shape[0]:, :own_c.shape[1]] = own_c
            c2[k2 - c.shape[0]:, own_c.shape[1]:] = c
            new_x = np.r_[own_x, x]
        else:
            c2[k2 - own_c.shape[0]:, :c.shape[1]] = c
            c2[k2 - c.shape[0]:, c.shape[1]:] = own_c
            new_x = np.r_[x, own_x]
        self._c = c2
        self._x = np.ascontiguousarray(new_x, dtype=np.float64)

    @classmethod
    def from_spline(cls, tck, extrapolate=None):
        """The piecewise polynomial of a B-spline: SciPy's ``BSpline`` or a ``(t, c, k)``
        tuple (needs SciPy, which evaluates the B-spline's derivatives at its knots)."""
        from scipy.interpolate import BSpline, splev

        if isinstance(tck, BSpline):
            t, c, k = tck.t, tck.c, tck.k
            if extrapolate is None:
                extrapolate = tck.extrapolate
        else:
            t, c, k = tck
        t = np.asarray(t, dtype=np.float64)
        c = np.asarray(c)
        cvals = np.empty((k + 1, len(t) - 1), dtype=c.dtype)
        factorial = 1.0
        for m in range(0, k + 1):
            if m:
                factorial *= m
            cvals[k - m, :] = splev(t[:-1], (t, c, k), der=m) / factorial
        return cls.construct_fast(cvals, t, extrapolate)

    def __repr__(self):
        c = self._coeffs()
        return f"{type(self).__name__}(c of shape {c.shape}, x of shape {np.shape(self._x)})"
