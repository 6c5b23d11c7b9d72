"""Type stubs of ``hermite``'s public API (``__all__``), checked against the running package by
``mypy.stubtest`` and used by ``mypy --strict`` in ``python/tests/test_typing.py``: a name added
to ``__init__.py``'s ``__all__``, or a changed signature, fails stubtest until it is written
here too."""

from typing import Any, Literal, NoReturn, Union

import numpy as np
import numpy.typing as npt

from ._hermite import _RaggedPair
from ._ppoly import PPoly as PPoly
from ._ppoly import _Extrapolate

__version__: str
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

F32_TOLERANCE: float

_Backend = Literal["cpu", "gpu", "auto"]
# float64 or float32, as NumPy names them (``np.float32``, ``"float32"``, a dtype).
_DType = npt.DTypeLike
# One end of ``bc_type``: a name, or ``(order, value)`` with order 1 or 2.
_BcSide = Union[str, tuple[int, npt.ArrayLike]]
_BcType = Union[str, tuple[_BcSide, _BcSide]]
# One end of a ``Curves`` end pair: a name, ``{'first': values}``, ``{'second': values}``
# or SciPy's ``(order, values)``.
_EndSide = Union[str, dict[str, npt.ArrayLike], tuple[int, npt.ArrayLike]]
_End = Union[str, tuple[_EndSide, _EndSide]]
_Precision = Literal["f32", "f64"]

class _PiecewiseCubic(PPoly):
    """What the four SciPy classes share: solving B splines and calling them."""

    def __init__(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        axis: int,
        rule: str,
        extrapolate: _Extrapolate,
        sides: Union[tuple[Any, Any], None] = None,
        dydx: Union[npt.ArrayLike, None] = None,
        *,
        backend: _Backend = "cpu",
        dtype: _DType = ...,
    ) -> None: ...
    # ``c`` and ``x`` as PPoly's (settable; complex y gives complex ``c``).
    @property
    def c(self) -> npt.NDArray[Any]: ...
    @c.setter
    def c(self, cval: npt.ArrayLike) -> None: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @x.setter
    def x(self, xval: npt.ArrayLike) -> None: ...
    def extend(self, c: npt.ArrayLike, x: npt.ArrayLike) -> None: ...
    def to_ppoly(self) -> PPoly: ...
    def __getstate__(self) -> dict[str, Any]: ...
    def __setstate__(self, state: dict[str, Any]) -> None: ...
    # float32 for ``dtype=numpy.float32``, complex128 for complex y: any of them.
    def __call__(
        self,
        x: npt.ArrayLike,
        nu: int = 0,
        extrapolate: _Extrapolate = None,
        *,
        out: Union[npt.NDArray[np.floating[Any]], None] = None,
        backend: Union[_Backend, None] = None,
        dtype: Union[_DType, None] = None,
    ) -> npt.NDArray[Any]: ...

class CubicHermiteSpline(_PiecewiseCubic):
    def __init__(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        dydx: npt.ArrayLike,
        axis: int = 0,
        extrapolate: _Extrapolate = None,
        *,
        backend: _Backend = "cpu",
        dtype: _DType = ...,
    ) -> None: ...

class CubicSpline(CubicHermiteSpline):
    bc_type: _BcType
    def __init__(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        axis: int = 0,
        bc_type: _BcType = "not-a-knot",
        extrapolate: _Extrapolate = None,
        *,
        backend: _Backend = "cpu",
        dtype: _DType = ...,
    ) -> None: ...

class PchipInterpolator(CubicHermiteSpline):
    def __init__(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        axis: int = 0,
        extrapolate: _Extrapolate = None,
        *,
        backend: _Backend = "cpu",
        dtype: _DType = ...,
    ) -> None: ...

class Akima1DInterpolator(CubicHermiteSpline):
    method: Literal["akima", "makima"]
    def __init__(
        self,
        x: npt.ArrayLike,
        y: npt.ArrayLike,
        axis: int = 0,
        *,
        method: Literal["akima", "makima"] = "akima",
        extrapolate: _Extrapolate = None,
        backend: _Backend = "cpu",
        dtype: _DType = ...,
    ) -> None: ...
    # Not offered, as by SciPy: raises NotImplementedError.
    def extend(self, c: npt.ArrayLike, x: npt.ArrayLike) -> NoReturn: ...

class Samples:
    """A :class:`Curves` evaluation, laid out as the command's NPY output."""

    points: npt.NDArray[np.floating[Any]]
    offsets: npt.NDArray[np.uint64]
    t: Union[npt.NDArray[np.float64], None]
    derivatives: Union[npt.NDArray[np.floating[Any]], None]
    second_derivatives: Union[npt.NDArray[np.floating[Any]], None]
    backend: str
    def __init__(self, arrays: dict[str, Any]) -> None: ...
    def __len__(self) -> int: ...
    def spline(self, s: int) -> npt.NDArray[np.floating[Any]]: ...

class Curves:
    """A ragged batch of splines, as the ``hermite`` command reads it, solved."""

    dim: int
    def __init__(
        self,
        points: npt.ArrayLike,
        offsets: npt.ArrayLike,
        end: Union[_End, list[_End]] = "natural",
        knots: Union[str, npt.ArrayLike] = "uniform",
        tangents: Union[npt.ArrayLike, None] = None,
    ) -> None: ...
    def __len__(self) -> int: ...
    def sample(
        self,
        samples: int = 16,
        derivatives: int = 0,
        backend: _Backend = "auto",
        precision: _Precision = "f32",
    ) -> Samples: ...
    def tessellate(
        self,
        tolerance: float,
        derivatives: int = 0,
        backend: _Backend = "auto",
        precision: _Precision = "f32",
    ) -> Samples: ...
    def at(
        self,
        params: npt.ArrayLike,
        param_offsets: npt.ArrayLike,
        extrapolate: Literal["extend", "clamp", "nan"] = "extend",
        derivatives: int = 0,
        backend: _Backend = "auto",
        precision: _Precision = "f32",
    ) -> Samples: ...
    def lengths(self) -> npt.NDArray[np.float64]: ...
    def integrate(self, a: npt.ArrayLike, b: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def roots(self, value: npt.ArrayLike, dim: int = 0) -> _RaggedPair: ...

def adapters() -> list[dict[str, Any]]: ...
def check(
    splines: int = 10_000,
    seed: int = 1,
    tolerance: Union[float, None] = None,
    samples: int = 16,
) -> dict[str, Any]: ...
