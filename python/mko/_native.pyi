"""Type stubs of the compiled module mko._native."""

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_F64 = npt.NDArray[np.float64]

class MkoError(Exception): ...
class ModelError(MkoError): ...
class FileFormatError(MkoError): ...
class ShapeError(MkoError): ...
class SettingsError(MkoError): ...
class TrialError(MkoError): ...

@final
class Model:
    @staticmethod
    def load(path: _Path) -> Model: ...
    @property
    def name(self) -> str: ...
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def independent_names(self) -> List[str]: ...
    @property
    def marker_names(self) -> List[str]: ...
    @property
    def is_rotational(self) -> npt.NDArray[np.bool_]: ...
    @property
    def lower(self) -> _F64: ...
    @property
    def upper(self) -> _F64: ...
    @property
    def defaults(self) -> _F64: ...
    @property
    def n_bodies(self) -> int: ...
    @property
    def n_coordinates(self) -> int: ...
    @property
    def n_independent(self) -> int: ...
    @property
    def n_markers(self) -> int: ...
    @property
    def n_loops(self) -> int: ...
    @property
    def n_loop_equations(self) -> int: ...
    def forward_kinematics(self, q: npt.ArrayLike) -> _F64: ...
    def marker_jacobian(self, q: npt.ArrayLike) -> _F64: ...
    def loop_residual(self, q: npt.ArrayLike) -> _F64: ...
    def assemble(self, q_guess: npt.ArrayLike) -> _F64: ...

@final
class Trial:
    @property
    def marker_names(self) -> List[str]: ...
    @property
    def times(self) -> _F64: ...
    @property
    def positions(self) -> _F64: ...
    @property
    def rate(self) -> float: ...

@final
class Result:
    @property
    def q(self) -> _F64: ...
    @property
    def q_independent(self) -> _F64: ...
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def independent_names(self) -> List[str]: ...
    @property
    def times(self) -> _F64: ...
    @property
    def status(self) -> List[str]: ...
    @property
    def iterations(self) -> npt.NDArray[np.int64]: ...
    @property
    def solve_seconds(self) -> _F64: ...
    @property
    def reconstruction_rms_m(self) -> _F64: ...
    @property
    def metrics(self) -> Dict[str, object]: ...
    def to_csv(self, path: _Path) -> None: ...
    def to_mot(self, path: _Path) -> None: ...
    @property
    def model(self) -> Model:
        """The model this trial was solved with."""
    def to_html(self, path: _Path, *, trial: Optional[str] = None) -> None:
        """Write a self-contained HTML report of this result.

        Parameters
        ----------
        path : str or path-like
            The report file (``.html``). It is written to a temporary file beside it, then
            renamed, so an existing file is replaced whole or not at all.
        trial : str, optional
            The trial's name shown in the report (default ``"(positions array)"``).

        Notes
        -----
        The page fetches nothing: its charting library, scripts and data are embedded. It shows
        a summary (model, trial, method, settings, status counts, mean and SD of the paper's
        metrics, time), every coordinate over time against its limits (degrees, millimetres),
        the marker residuals (a frames x markers heat map with missing markers marked, and a
        per-marker RMS), each frame's status, iterations and solve time, and a 3D replay of
        measured markers, model markers and the skeleton.
        """
    def plot(self, coordinates: Optional[Sequence[str]] = None, *, path: Optional[_Path] = None) -> Any:
        """Plot coordinates over time and the reconstruction RMS with matplotlib.

        Parameters
        ----------
        coordinates : sequence of str, optional
            Independent coordinates to draw, by name; default the six that move most.
        path : str or path-like, optional
            Also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        ImportError
            When matplotlib is missing: ``pip install 'mko[plot]'``.
        """

@final
class Synthetic:
    @property
    def trial(self) -> Trial: ...
    @property
    def truth(self) -> _F64: ...
    @property
    def truth_independent(self) -> _F64: ...

def read_trc(path: _Path) -> Trial: ...
def read_c3d(path: _Path, lab_rotation: Optional[List[str]] = None) -> Trial: ...
def write_trc(path: _Path, marker_names: List[str], times: npt.ArrayLike, positions: npt.ArrayLike, rate: float) -> None: ...
def solve(
    model: Model,
    positions: npt.ArrayLike,
    marker_names: List[str],
    method: str = "lm",
    *,
    times: Optional[npt.ArrayLike] = None,
    setup: Optional[_Path] = None,
    marker_weights: Optional[Mapping[str, float]] = None,
    gamma: Optional[float] = None,
    zeta: Optional[float] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    progress: Optional[Callable[[int, int], object]] = None,
    threads: int = 1,
    qp_solver: str = "active-set",
    marker_prefix: Optional[str] = None,
) -> Result: ...
def synthesize(
    model: Model,
    motion: str = "rom",
    *,
    frames: int = 500,
    rate: float = 100.0,
    noise_mm: float = 0.0,
    seed: int = 0,
) -> Synthetic: ...
