"""Type stubs of the Rust half of ``hermite`` (``python/src/``): what ``hermite/__init__.py``
calls. Arguments are checked and shaped there; these take C-contiguous arrays."""

from typing import Any, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Spline",
    "Ragged",
    "Block",
    "spline",
    "curves",
    "ppoly_eval",
    "ppoly_derivative",
    "ppoly_integrate",
    "ppoly_solve",
    "curves_lengths",
    "curves_integrate",
    "curves_roots",
    "empty_output",
    "info_json",
    "check_json",
    "F32_TOLERANCE",
]

F32_TOLERANCE: float

# One end of a ``pair`` rule: ``(name, values)``, values (1 or B, k) float64 for
# ``first`` and ``second``, None for ``natural`` and ``not-a-knot``.
_Side = tuple[str, Union[npt.NDArray[np.float64], None]]

@final
class Spline:
    """B splines of SciPy's kind, solved."""

    def slopes(self, out: npt.NDArray[np.float64]) -> None: ...
    def eval(
        self,
        t: npt.NDArray[np.float64],
        nu: int,
        extrapolate: str,
        out: npt.NDArray[np.floating[Any]],
        backend: str,
    ) -> None: ...

@final
class Ragged:
    """A ragged batch as the command reads it, solved."""

    def __len__(self) -> int: ...
    @property
    def dim(self) -> int: ...
    def evaluate(self, request: dict[str, Any]) -> dict[str, Any]: ...
    def compare(
        self, samples: int, backend: str, tolerance: Union[float, None] = None
    ) -> dict[str, Any]: ...

def spline(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    rule: str,
    sides: Union[tuple[_Side, _Side], None] = None,
    tangents: Union[npt.NDArray[np.float64], None] = None,
) -> Spline: ...
def curves(
    points: npt.NDArray[np.float64],
    offsets: npt.NDArray[np.uint64],
    ends: list[str],
    knots: str,
    knot_values: Union[npt.NDArray[np.float64], None] = None,
    tangents: Union[npt.NDArray[np.float64], None] = None,
) -> Ragged: ...

# PPoly's calculus: ``c`` (B, k, m, N) and ``x`` (B, m + 1), float64, highest power first.
def ppoly_eval(
    c: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
    nu: int,
    extrapolate: bool,
    out: npt.NDArray[np.float64],
) -> None: ...
def ppoly_derivative(
    c: npt.NDArray[np.float64], x: npt.NDArray[np.float64], nu: int
) -> npt.NDArray[np.float64]: ...
def ppoly_integrate(
    c: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    a: npt.NDArray[np.float64],
    b: npt.NDArray[np.float64],
    extrapolate: str,
    out: npt.NDArray[np.float64],
) -> None: ...

# Ragged roots: all values, and the offsets of each polynomial's (or spline's) first.
_RaggedPair = tuple[npt.NDArray[np.float64], npt.NDArray[np.uint64]]

def ppoly_solve(
    c: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    discontinuity: bool,
    extrapolate: bool,
) -> _RaggedPair: ...

# A ``Ragged``'s calculus, per spline.
def curves_lengths(r: Ragged) -> npt.NDArray[np.float64]: ...
def curves_integrate(
    r: Ragged, a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]: ...
def curves_roots(r: Ragged, value: npt.NDArray[np.float64], dim: int) -> _RaggedPair: ...
@final
class Block:
    """The memory under a large output array (its base): taken back for reuse when freed."""

def empty_output(shape: list[int], dtype: str) -> npt.NDArray[Any]: ...
def info_json() -> str: ...
def check_json(
    splines: int, seed: int, samples: int, tolerance: Union[float, None] = None
) -> str: ...
