"""Type stubs of ``hermite.PPoly`` (``hermite/_ppoly.py``), re-exported by ``__init__.pyi``.

Coefficients and values are float64, or complex128 when the coefficients are complex:
``npt.NDArray[Any]`` where either can come back."""

from typing import Any, Literal, Union, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

from ._hermite import _RaggedPair

# An evaluation's ``extrapolate``: None (the object's own), True, False or ``'periodic'``.
_Extrapolate = Union[bool, np.bool_, Literal["periodic"], None]

class PPoly:
    """Piecewise polynomial in the power basis, as ``scipy.interpolate.PPoly``."""

    axis: int
    extrapolate: Union[bool, np.bool_, str]
    def __init__(
        self,
        c: npt.ArrayLike,
        x: npt.ArrayLike,
        extrapolate: _Extrapolate = None,
        axis: int = 0,
    ) -> None: ...
    @property
    def c(self) -> npt.NDArray[Any]: ...
    @c.setter
    def c(self, cval: npt.ArrayLike) -> None: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @x.setter
    def x(self, xval: npt.ArrayLike) -> None: ...
    @classmethod
    def construct_fast(
        cls,
        c: npt.ArrayLike,
        x: npt.ArrayLike,
        extrapolate: _Extrapolate = None,
        axis: int = 0,
    ) -> Self: ...
    def __call__(
        self, x: npt.ArrayLike, nu: int = 0, extrapolate: _Extrapolate = None
    ) -> npt.NDArray[Any]: ...
    # A plain PPoly for the splines' (their calculus leaves the cubic classes).
    def derivative(self, nu: int = 1) -> PPoly: ...
    def antiderivative(self, nu: int = 1) -> PPoly: ...
    def integrate(
        self, a: npt.ArrayLike, b: npt.ArrayLike, extrapolate: _Extrapolate = None
    ) -> npt.NDArray[Any]: ...
    # SciPy's result (an array, or an object array of arrays) or, ``ragged=True``, the pair.
    @overload
    def solve(
        self,
        y: npt.ArrayLike = 0.0,
        discontinuity: bool = True,
        extrapolate: _Extrapolate = None,
        *,
        ragged: Literal[False] = False,
    ) -> npt.NDArray[Any]: ...
    @overload
    def solve(
        self,
        y: npt.ArrayLike = 0.0,
        discontinuity: bool = True,
        extrapolate: _Extrapolate = None,
        *,
        ragged: Literal[True],
    ) -> _RaggedPair: ...
    @overload
    def roots(
        self,
        discontinuity: bool = True,
        extrapolate: _Extrapolate = None,
        *,
        ragged: Literal[False] = False,
    ) -> npt.NDArray[Any]: ...
    @overload
    def roots(
        self,
        discontinuity: bool = True,
        extrapolate: _Extrapolate = None,
        *,
        ragged: Literal[True],
    ) -> _RaggedPair: ...
    def extend(self, c: npt.ArrayLike, x: npt.ArrayLike) -> None: ...
    # ``tck``: SciPy's ``BSpline`` or a ``(t, c, k)`` tuple (SciPy has no stubs: Any).
    @classmethod
    def from_spline(cls, tck: Any, extrapolate: _Extrapolate = None) -> Self: ...
