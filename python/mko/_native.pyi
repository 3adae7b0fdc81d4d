"""Type stubs of the compiled module mko._native (docstrings kept equal to the module's by
scripts/sync_stub_docs.py; tests/python/test_docs.py checks it)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_F64 = npt.NDArray[np.float64]

@final
class Model:
    """A skeletal model: bodies, joints, coordinates, markers and loop closures; immutable once
    loaded.

    Units are metres and radians. ``q`` arguments hold the independent coordinates (the
    solver's unknowns, named by ``independent_names``); results over all coordinates follow
    ``coordinate_names``.

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> model.n_independent, model.n_loops
    (61, 4)
    """
    @staticmethod
    def load(path: _Path, *, markerset: Optional[_Path] = None, markerset_only: bool = False) -> Model:
        """Loads a model file.

        Parameters
        ----------
        path : str or os.PathLike
            An mko model file (``.json``, see ``docs/model-format.md``) or an OpenSim model
            (``.osim``).
        markerset : str or os.PathLike, optional
            An OpenSim marker set file (``.xml``) applied as ``with_marker_set`` applies it.
        markerset_only : bool
            With ``markerset``: keep only the set's markers.

        Returns
        -------
        Model

        Raises
        ------
        FileNotFoundError
            The file does not exist.
        FileFormatError
            The file is malformed (the message names the line).
        ModelError
            The model is inconsistent (the message names the body, joint or marker).

        Examples
        --------
        >>> mko.Model.load("models/fullbody47.json").n_markers
        40
        """
    def with_marker_set(self, path: _Path, *, only: bool = False) -> Model:
        """This model with the markers of an OpenSim marker set file, as OpenSim's
        ``Model.updateMarkerSet`` (the Scale tool's ``<marker_set_file>``) applies them: a marker
        of the set replaces the model's of the same name (keeping its weight), one the model
        lacks is added (weight 1); markers on ground are left out (a model marker of the name
        is removed).

        Parameters
        ----------
        path : str or os.PathLike
            The marker set (``<OpenSimDocument><MarkerSet>``, OpenSim 2 to 4: each marker on a
            body by ``<socket_parent_frame>/bodyset/NAME`` or ``<body>``, ``<location>`` in m).
        only : bool
            Keep only the set's markers (the model's others are removed).

        Returns
        -------
        Model
            A new model (this one is unchanged).

        Raises
        ------
        FileNotFoundError
            The file does not exist.
        FileFormatError
            The file is malformed, or names a body the model lacks (the message names the line
            and the marker).

        Examples
        --------
        >>> gait = mko.Model.load("tests/data/opensim/gait2392/subject01_simbody.osim")
        >>> gait.with_marker_set("tests/data/opensim/gait2392/gait2392_Scale_MarkerSet.xml").n_markers
        39
        """
    def save(self, path: _Path) -> None:
        """Writes the model as an mko model file (``.json``, see ``docs/model-format.md``), which
        ``Model.load`` and ``mko solve`` read: a calibrated model, or an OpenSim model
        converted.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (replaced whole, never left half written).

        Raises
        ------
        SettingsError
            ``path`` does not end ``.json`` (nothing is written).
        OSError
            The file cannot be written.

        Examples
        --------
        >>> mko.Model.load("models/fullbody47.json").save("/tmp/fullbody47_copy.json")
        """
    @property
    def name(self) -> str:
        """The model's name (str)."""
    @property
    def coordinate_names(self) -> List[str]:
        """Names of all coordinates, in model order (list of str, ``n_coordinates`` long)."""
    @property
    def independent_names(self) -> List[str]:
        """Names of the independent coordinates, the solver's unknowns, in ``q`` order (list of
        str, ``n_independent`` long).
        """
    @property
    def marker_names(self) -> List[str]:
        """Names of the markers, in model order (list of str, ``n_markers`` long)."""
    @property
    def is_rotational(self) -> npt.NDArray[np.bool_]:
        """Whether each coordinate (model order) is rotational, in radians, rather than
        translational, in metres, or coupled (bool array, shape ``(n_coordinates,)``; see
        ``coordinate_units``).
        """
    @property
    def coordinate_units(self) -> List[str]:
        """The unit of each coordinate's values (model order, list of str): ``"rad"``, ``"m"``, or
        ``"coupled"`` for OpenSim's coupled motion type (a coordinate that moves its joint only
        through functions, Rajagopal's ``knee_angle_r_beta``: its value is in the model's own
        unit, there the knee angle in radians, and is written unconverted, as OpenSim does).
        """
    @property
    def lower(self) -> _F64:
        """Lower limits of the independent coordinates (float64 array, shape ``(n_independent,)``,
        rad or m; ``-inf`` where unbounded).
        """
    @property
    def upper(self) -> _F64:
        """Upper limits of the independent coordinates (float64 array, shape ``(n_independent,)``,
        rad or m; ``inf`` where unbounded).
        """
    @property
    def defaults(self) -> _F64:
        """Default values of the independent coordinates, clamped into their limits (float64
        array, shape ``(n_independent,)``, rad or m).
        """
    @property
    def n_bodies(self) -> int:
        """Number of bodies, ground excluded (int)."""
    @property
    def n_coordinates(self) -> int:
        """Number of coordinates, independent and dependent (int)."""
    @property
    def n_independent(self) -> int:
        """Number of independent coordinates, the length of ``q`` (int)."""
    @property
    def n_markers(self) -> int:
        """Number of markers (int)."""
    @property
    def n_loops(self) -> int:
        """Number of loop closures (int)."""
    @property
    def n_loop_equations(self) -> int:
        """Number of loop-closure equations: 6 per loop, 3 for a position-only loop (int)."""
    def forward_kinematics(self, q: npt.ArrayLike) -> _F64:
        """Marker positions in ground at the independent coordinates ``q``.

        Parameters
        ----------
        q : array_like, shape (n_independent,)
            Independent coordinates, rad and m (any float dtype; converted to float64).

        Returns
        -------
        numpy.ndarray, shape (n_markers, 3)
            Marker positions, m, in model marker order.

        Raises
        ------
        ShapeError
            ``q`` has the wrong length, is not numeric, or holds NaN or infinity.

        Examples
        --------
        >>> model = mko.Model.load("models/fullbody47.json")
        >>> model.forward_kinematics(model.defaults).shape
        (40, 3)
        """
    def marker_jacobian(self, q: npt.ArrayLike) -> _F64:
        """Jacobian of the marker positions with respect to the independent coordinates.

        Parameters
        ----------
        q : array_like, shape (n_independent,)
            Independent coordinates, rad and m.

        Returns
        -------
        numpy.ndarray, shape (3 * n_markers, n_independent)
            Row ``3 i + axis`` holds d(marker i, axis)/dq, m per rad or m per m.

        Raises
        ------
        ShapeError
            ``q`` has the wrong length, is not numeric, or holds NaN or infinity.

        Examples
        --------
        >>> model = mko.Model.load("models/fullbody47.json")
        >>> model.marker_jacobian(model.defaults).shape
        (120, 47)
        """
    def loop_residual(self, q: npt.ArrayLike) -> _F64:
        """Loop-closure residuals in the six-equation form of Livet et al. 2022.

        Parameters
        ----------
        q : array_like, shape (n_independent,)
            Independent coordinates, rad and m.

        Returns
        -------
        numpy.ndarray, shape (6 * n_loops,)
            Per loop, the position residual (3 values, m, in the closest common ancestor's
            frame) then the rotation residual ``diag(R_s^T R_n) - 1`` (3 values, unitless).

        Raises
        ------
        ShapeError
            ``q`` has the wrong length, is not numeric, or holds NaN or infinity.

        Examples
        --------
        >>> model = mko.Model.load("models/upperlimb67.json")
        >>> model.loop_residual(model.assemble(model.defaults)).shape
        (24,)
        """
    def assemble(self, q_guess: npt.ArrayLike) -> _F64:
        """A configuration near ``q_guess``, within the limits, that closes every loop.

        Parameters
        ----------
        q_guess : array_like, shape (n_independent,)
            Independent coordinates to start from, rad and m.

        Returns
        -------
        numpy.ndarray, shape (n_independent,)
            The assembled independent coordinates, rad and m.

        Raises
        ------
        ShapeError
            ``q_guess`` has the wrong length, is not numeric, or holds NaN or infinity.
        TrialError
            The loops could not be closed (the message gives the largest residual).

        Examples
        --------
        >>> model = mko.Model.load("models/upperlimb67.json")
        >>> q = model.assemble(model.defaults)
        >>> bool(abs(model.loop_residual(q)).max() < 1e-9)
        True
        """
    def unobservable_coordinates(self) -> List[str]:
        """The independent coordinates no marker (of all the model's) and no loop can determine at
        the default pose: those with a component in an exact null direction of the marker and
        loop Jacobian. Among equally good fits, the solvers keep them nearest the previous frame.
        This method never raises.

        Returns
        -------
        list of str
            Names of independent coordinates, in ``independent_names`` order.

        Examples
        --------
        >>> mko.Model.load("models/fullbody47.json").unobservable_coordinates()
        ['LowerTrunk_J2', 'LowerTrunk', 'UpperTrunk_J2', 'Thorax']
        """

@final
class Trial:
    """Marker trajectories of a trial, as read from a TRC or C3D file.

    Examples
    --------
    >>> trial = mko.read_trc("models/trials/upperlimb67_throw.trc")
    >>> trial.positions.shape
    (300, 34, 3)
    """
    @property
    def marker_names(self) -> List[str]:
        """Marker names, in column order (list of str)."""
    @property
    def times(self) -> _F64:
        """Frame times, s (float64 array, shape ``(frames,)``)."""
    @property
    def positions(self) -> _F64:
        """Marker positions, m (float64 array, shape ``(frames, markers, 3)``); NaN where a
        marker is missing.
        """
    @property
    def rate(self) -> float:
        """Sampling rate, Hz (float)."""

@final
class Result:
    """The result of :func:`solve`: coordinates, per-frame status and metrics.

    Frames without a solution (status ``"failed"``, ``"qp_failed"``, ``"no_markers"`` or
    ``"suspect"``) hold NaN in ``q`` and ``q_independent``.

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
    >>> res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
    >>> res.q.shape, set(res.status)
    ((20, 67), {'converged'})
    """
    @property
    def q(self) -> _F64:
        """All coordinates of every frame, rad and m (float64 array, shape
        ``(frames, n_coordinates)``), named by ``coordinate_names``.
        """
    @property
    def q_independent(self) -> _F64:
        """Independent coordinates of every frame, rad and m (float64 array, shape
        ``(frames, n_independent)``), named by ``independent_names``.
        """
    @property
    def coordinate_names(self) -> List[str]:
        """Names of the columns of ``q`` (list of str)."""
    @property
    def independent_names(self) -> List[str]:
        """Names of the columns of ``q_independent`` (list of str)."""
    @property
    def times(self) -> _F64:
        """Frame times, s (float64 array, shape ``(frames,)``)."""
    @property
    def status(self) -> List[str]:
        """Per-frame status (list of str): ``"converged"``, ``"max_iterations"``, ``"stalled"``,
        ``"qp_failed"``, ``"failed"``, ``"no_markers"`` or ``"suspect"``.
        """
    @property
    def iterations(self) -> npt.NDArray[np.int64]:
        """Per-frame iteration counts (int64 array, shape ``(frames,)``)."""
    @property
    def solve_seconds(self) -> _F64:
        """Per-frame solve time, s (float64 array, shape ``(frames,)``)."""
    @property
    def reconstruction_rms_m(self) -> _F64:
        """Per-frame reconstruction RMS over the markers used, m (float64 array, shape
        ``(frames,)``).
        """
    @property
    def dropped(self) -> List[List[str]]:
        """Per frame, the markers dropped as outliers (list of lists of marker names)."""
    @property
    def unobserved(self) -> List[List[str]]:
        """Per frame, the independent coordinates its markers (a gap's) cannot determine at the
        model's default pose, where the trial's full set of weighted markers can (list of lists
        of names): held at the previous frame's values where no marker sees them, poorly
        determined otherwise.
        """
    @property
    def second_start(self) -> npt.NDArray[np.bool_]:
        """Per frame, whether its first solve ended far above the last good frame's fit and it
        took a second start, the cold-start search (bool array, shape ``(frames,)``).
        """
    @property
    def metrics(self) -> Dict[str, Any]:
        """The metrics summary (dict, the keys of ``mko solve --metrics``, see
        ``docs/metrics.md``; SI units).
        """
    @property
    def model(self) -> Model:
        """The model this trial was solved with (Model)."""
    def to_csv(self, path: _Path) -> None:
        """Writes the coordinates as CSV: ``time[s]``, then every coordinate (rad, m), each column
        named with its unit (``knee_angle_r[rad]``, ``pelvis_tx[m]``).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (replaced whole, never left half written). Frames without a
            solution are rows of ``NaN``.

        Raises
        ------
        SettingsError
            ``path`` does not end ``.csv`` (nothing is written).
        OSError
            The file cannot be written.

        Examples
        --------
        >>> res.to_csv("/tmp/throw.csv")
        """
    def to_mot(self, path: _Path) -> None:
        """Writes an OpenSim motion file (``.mot``/``.sto``; rotations in degrees).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (replaced whole). Frames without a solution are left out (OpenSim
            reads no NaN), with a note in the header and an ``MkoWarning``.

        Raises
        ------
        SettingsError
            ``path`` does not end ``.mot`` or ``.sto`` (nothing is written).
        OSError
            The file cannot be written.

        Examples
        --------
        >>> res.to_mot("/tmp/throw.mot")
        """
    def to_html(self, path: _Path, *, trial: Optional[str] = None) -> None:
        """Writes a self-contained HTML report: summary, coordinates against their limits, marker
        residuals, per-frame status and a 3D replay (``docs/report.md``).

        Parameters
        ----------
        path : str or os.PathLike
            The ``.html`` file to write (replaced whole); it fetches nothing.
        trial : str, optional
            The trial's name in the report.

        Raises
        ------
        SettingsError
            ``path`` does not end ``.html`` or ``.htm`` (nothing is written).
        OSError
            The file cannot be written.

        Examples
        --------
        >>> res.to_html("/tmp/throw.html", trial="throw")
        """
    def _report_columns(self) -> Dict[str, List[Any]]: ...
    def to_dataframe(self, *, degrees: bool = False, report: bool = False) -> Any:
        """The coordinates of every frame as a pandas DataFrame (see
        ``mko.frames.result_dataframe``; needs ``pip install mko[pandas]``): indexed by
        ``time[s]``, columns named with their units as ``to_csv`` names them.

        Parameters
        ----------
        degrees : bool, default False
            Rotational coordinates in degrees (``NAME[deg]``); translations stay in metres.
        report : bool, default False
            Also the per-frame report's columns, as ``mko solve --report`` writes them:
            ``status``, ``iterations``, ``solve_seconds``, ``reconstruction_rms_m``,
            ``markers_used``, the loop and limits violations, ``dropped``, ``second_start`` and
            ``unobserved``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            pandas is not installed (the message names the extra).

        Examples
        --------
        >>> res.to_dataframe(degrees=True).shape  # the docs' 10-frame throw
        (10, 67)
        """
    def plot(self, coordinates: Optional[Sequence[str]] = None, *, path: Optional[_Path] = None) -> Any:
        """Plots coordinates over time and the reconstruction RMS with matplotlib (see
        ``mko.plot.plot_result``; needs ``pip install mko[plot]``).

        Parameters
        ----------
        coordinates : list of str, optional
            The coordinates to draw (default: the independent ones that move most).
        path : str or os.PathLike, optional
            Also save the figure there.

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        ImportError
            matplotlib is not installed (the message names the extra).

        Examples
        --------
        >>> fig = res.plot(["RElbow_J1"])  # doctest: +SKIP
        """

@final
class Synthetic:
    """A synthetic trial and its truth (see :func:`synthesize`)."""
    @property
    def trial(self) -> Trial:
        """The trial: the model's markers at the truth, plus noise."""
    @property
    def truth(self) -> _F64:
        """All coordinates of every frame, rad and m (float64 array, shape
        ``(frames, n_coordinates)``).
        """
    @property
    def truth_independent(self) -> _F64:
        """Independent coordinates of every frame, rad and m (float64 array, shape
        ``(frames, n_independent)``).
        """

@final
class FrameResult:
    """One frame solved by :meth:`Tracker.step`: its coordinates, status and fit.

    A frame without a solution (status ``"failed"``, ``"qp_failed"``, ``"no_markers"`` or
    ``"suspect"``) holds NaN in ``q`` and ``q_independent``, as a row of :class:`Result` does.

    Examples
    --------
    >>> model = mko.Model.load("models/fullbody47.json")
    >>> syn = mko.synthesize(model, "rom", frames=2, noise_mm=1.0, seed=1)
    >>> tracker = mko.Tracker(model, syn.trial.marker_names)
    >>> r = tracker.step(syn.trial.positions[0], time=0.0)
    >>> r.status, r.q.shape
    ('converged', (47,))
    """
    @property
    def q(self) -> _F64:
        """All coordinates, rad and m (float64 array, shape ``(n_coordinates,)``), named by the
        model's ``coordinate_names``: a row of ``Result.q``.
        """
    @property
    def q_independent(self) -> _F64:
        """Independent coordinates, rad and m (float64 array, shape ``(n_independent,)``), named
        by the model's ``independent_names``.
        """
    @property
    def time(self) -> float:
        """The frame's time, s (float): as given to ``step``, or the frame's index since the
        tracker was made or reset.
        """
    @property
    def status(self) -> str:
        """The frame's status (str): ``"converged"``, ``"max_iterations"``, ``"stalled"``,
        ``"qp_failed"``, ``"failed"``, ``"no_markers"`` or ``"suspect"``.
        """
    @property
    def iterations(self) -> int:
        """Iterations of the frame's solves (int)."""
    @property
    def rms_m(self) -> float:
        """Reconstruction RMS over the markers used, m (float)."""
    @property
    def dropped(self) -> List[str]:
        """The markers dropped from this frame as outliers (list of model marker names)."""
    @property
    def unobserved(self) -> List[str]:
        """The independent coordinates this frame's markers (a gap's) cannot determine at the
        model's default pose, where the tracker's full set of weighted markers can (list of
        names): held at the last good frame's values where no marker sees them, poorly
        determined otherwise.
        """
    @property
    def second_start(self) -> bool:
        """Whether the frame's first solve ended far above the last good frame's fit and it took
        a second start, the cold-start search (bool).
        """
    @property
    def solve_seconds(self) -> float:
        """Solve time of the frame, s (float)."""

@final
class Tracker:
    """A per-frame solver for live capture: markers in, joint coordinates out, one frame at a
    time, with the warm state of a trial solve (the first frame cold-started, later frames
    started from the last good one, outlier markers dropped, lost frames recovered).

    A frame stepped here equals the same frame of :func:`solve` on the whole trial with the
    same settings. Set up as :func:`solve` sets up a trial: the settings keywords are
    :func:`solve`'s, an IK setup's marker weights and coordinate tasks apply (its
    ``from_file`` tasks at each frame's ``time``; its time range does not: a live stream has
    no end). Use a tracker from one thread at a time.

    Parameters
    ----------
    model : Model
    marker_names : list of str
        The name of each row of the positions given to ``step``, unique; matched to the
        model's markers as by :func:`solve` (names the model lacks are ignored with an
        ``MkoWarning``).
    method : {"lm", "sqp"}, default "lm"
        ``"lm"``: penalty Levenberg-Marquardt (the paper's IR); ``"sqp"``: hard constraints
        (the paper's OR).
    setup : str or os.PathLike, optional
        An OpenSim IK setup (``.xml``): its marker weights and coordinate tasks.
    marker_weights, gamma, zeta, tolerance, max_iterations, qp_solver, marker_prefix, minimum_change, lab_rotation : optional
        The settings of :func:`solve`, keywords with the same meanings and defaults.

    Raises
    ------
    SettingsError
        A setting is out of its domain.
    TrialError
        A marker name is repeated or empty.
    FileFormatError
        The setup file or its coordinate file is malformed.

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> syn = mko.synthesize(model, "throw", frames=5, noise_mm=1.0, seed=1)
    >>> tracker = mko.Tracker(model, syn.trial.marker_names, "lm")
    >>> for t, frame in zip(syn.trial.times, syn.trial.positions):
    ...     r = tracker.step(frame, time=t)
    >>> r.status, r.q.shape
    ('converged', (67,))
    """
    def __new__(
        cls,
        model: Model,
        marker_names: List[str],
        method: Literal["lm", "sqp"] = "lm",
        *,
        setup: Optional[_Path] = None,
        marker_weights: Optional[Mapping[str, float]] = None,
        gamma: Optional[float] = None,
        zeta: Optional[float] = None,
        tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None,
        qp_solver: Literal["active-set", "clarabel", "clarabel-unpolished"] = "active-set",
        marker_prefix: Optional[str] = None,
        minimum_change: Optional[float] = None,
        lab_rotation: Union[str, Sequence[str], None] = None,
    ) -> Tracker: ...
    def step(self, positions: npt.ArrayLike, time: Optional[float] = None) -> FrameResult:
        """Solves one frame.

        Parameters
        ----------
        positions : array_like, shape (markers, 3)
            The measured marker positions, m, one row per name of ``marker_names`` in that
            order (any float dtype, any memory layout); NaN (in any component) marks a missing
            marker.
        time : float, optional
            The frame's time, s, finite; needed with a setup's ``from_file`` coordinate tasks
            (they take their values at it). Default: the frame's index since the tracker was
            made or reset (so frames without a time after frames with one must still come
            later than theirs: times increase).

        Returns
        -------
        FrameResult

        Raises
        ------
        ShapeError
            ``positions`` is not ``(markers, 3)`` or holds an infinite value.
        TrialError
            ``time`` is not finite, or not after the last frame's (since the tracker was made
            or reset); or a first frame's markers (no good frame before it) lie far too far
            apart or too close together for the model (positions not in metres).
        SettingsError
            ``time`` is missing while a setup's ``from_file`` tasks need it.

        Examples
        --------
        >>> model = mko.Model.load("models/fullbody47.json")
        >>> syn = mko.synthesize(model, "rom", frames=3, noise_mm=1.0, seed=1)
        >>> tracker = mko.Tracker(model, syn.trial.marker_names)
        >>> [tracker.step(p).time for p in syn.trial.positions.astype(np.float32)]
        [0.0, 1.0, 2.0]
        """
    def reset(self) -> None:
        """Forgets the past: the next frame is cold-started and its index is 0, as in a new
        tracker (for a new take).

        Returns
        -------
        None

        This method never raises.

        Examples
        --------
        >>> model = mko.Model.load("models/fullbody47.json")
        >>> tracker = mko.Tracker(model, model.marker_names)
        >>> tracker.reset()
        >>> tracker.frames
        0
        """
    @property
    def marker_names(self) -> List[str]:
        """The names of the rows of ``step``'s positions, in order (list of str)."""
    @property
    def model(self) -> Model:
        """The model (Model)."""
    @property
    def method(self) -> Literal["lm", "sqp"]:
        """The method, ``"lm"`` or ``"sqp"`` (str)."""
    @property
    def frames(self) -> int:
        """Frames stepped since the tracker was made or reset (int)."""

def read_trc(path: _Path, lab_rotation: Union[str, Sequence[str], None] = None) -> Trial:
    """Reads a TRC marker file.

    Parameters
    ----------
    path : str or os.PathLike
        A TRC file (tab-separated; units mm, cm or m from its header).
    lab_rotation : str or list of str, optional
        As :func:`read_c3d`'s: rotations of the lab axes into the model's.

    Returns
    -------
    Trial
        Marker names, times (s) and positions (frames x markers x 3, m, NaN for gaps).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    FileFormatError
        The file is malformed (the message names the line).
    SettingsError
        A ``lab_rotation`` item is not ``AXIS:DEGREES`` with a finite angle.
    TypeError
        ``lab_rotation`` is neither a str nor a list of str.

    Examples
    --------
    >>> mko.read_trc("models/trials/upperlimb67_throw.trc").rate
    100.0
    """
def read_c3d(path: _Path, lab_rotation: Union[str, Sequence[str], None] = None) -> Trial:
    """Reads a C3D capture.

    Parameters
    ----------
    path : str or os.PathLike
        A C3D file (Intel, DEC or MIPS; integer or float points; analog channels skipped).
    lab_rotation : str or list of str, optional
        Rotations of the lab axes into the model's, ``"AXIS:DEGREES"`` applied in order, e.g.
        ``"x:-90"`` for a Z-up capture and a Y-up model (several comma-separated in one str).

    Returns
    -------
    Trial
        Labels, times (s) and positions (frames x points x 3, m; NaN where a point is invalid).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    FileFormatError
        The file is malformed or truncated.
    SettingsError
        A ``lab_rotation`` item is not ``AXIS:DEGREES`` with a finite angle.
    TypeError
        ``lab_rotation`` is neither a str nor a list of str.

    Examples
    --------
    >>> t = mko.read_c3d("tests/data/c3d/walking_Marche.c3d", lab_rotation=["x:-90"])
    >>> t.rate
    200.0
    """
def write_trc(path: _Path, marker_names: List[str], times: npt.ArrayLike, positions: npt.ArrayLike, rate: float) -> None:
    """Writes a trial as a TRC file, in millimetres.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (replaced whole, never left half written).
    marker_names : list of str
        One unique, non-empty name per marker.
    times : array_like, shape (frames,)
        Frame times, s, finite and increasing.
    positions : array_like, shape (frames, markers, 3)
        Marker positions, m; NaN for gaps.
    rate : float
        Sampling rate, Hz, positive.

    Raises
    ------
    ShapeError
        An array has the wrong shape.
    TrialError
        A marker name is empty, repeated or holds a tab; a time is not finite or does not
        increase.
    SettingsError
        ``rate`` is not positive and finite, or ``path`` does not end ``.trc``.

    Examples
    --------
    >>> t = mko.read_trc("models/trials/upperlimb67_throw.trc")
    >>> mko.write_trc("/tmp/copy.trc", t.marker_names, t.times, t.positions, t.rate)
    """
def solve(
    model: Model,
    positions: npt.ArrayLike,
    marker_names: List[str],
    method: Literal["lm", "sqp"] = "lm",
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
    qp_solver: Literal["active-set", "clarabel", "clarabel-unpolished"] = "active-set",
    marker_prefix: Optional[str] = None,
    minimum_change: Optional[float] = None,
    lab_rotation: Union[str, Sequence[str], None] = None,
) -> Result:
    """Solves every frame of a trial: the joint coordinates that best fit the markers while the
    loops close and the limits hold.

    Parameters
    ----------
    model : Model
    positions : array_like, shape (frames, markers, 3)
        Measured marker positions, m (any float dtype, any memory layout); NaN (in any
        component) marks a missing marker in a frame.
    marker_names : list of str
        The name of each column of ``positions``, unique; matched to the model's markers
        (``Subject:NAME`` labels match ``NAME``). Names the model lacks are ignored with an
        ``MkoWarning``.
    method : {"lm", "sqp"}, default "lm"
        ``"lm"``: penalty Levenberg-Marquardt (the paper's IR); ``"sqp"``: hard constraints
        (the paper's OR).
    times : array_like, shape (frames,), optional
        Frame times, s, finite and increasing; needed with ``setup`` (it selects frames by
        time). Default: the frame indices.
    setup : str or os.PathLike, optional
        An OpenSim IK setup (``.xml``): its time range, marker weights and coordinate tasks.
    marker_weights : dict of str to float, optional
        Weights by marker name, overriding the model's (and the setup's).
    gamma, zeta : float, optional
        The LM's loop-closure and bound-penalty weights (default 150 and 20).
    tolerance : float, optional
        Relative cost-change tolerance of both solvers (default 1e-6).
    max_iterations : int, optional
        Most iterations of a warm frame (default 300 for the LM, 100 for the SQP).
    progress : callable, optional
        Called as ``progress(done, total)`` about every 50 ms and at the end; an exception it
        raises stops the solve and is raised from ``solve``.
    threads : int, default 1
        Threads to split the frames over (capped at the frames and 4 per core, with a
        warning); each chunk starts cold, and one whose start lands in another fit than the
        one-thread path's is solved again along it (as ``mko solve --threads``).
    qp_solver : {"active-set", "clarabel", "clarabel-unpolished"}, default "active-set"
        The SQP's QP solver: the active-set method (Clarabel for the QPs it gives up on),
        Clarabel for every QP with each step polished by the active set, or Clarabel's steps as
        they are (an independent reference; they wander along directions no marker sees).
    marker_prefix : str, optional
        The subject whose prefixed labels (``Subject:NAME``) to use when several share a file.
    minimum_change : float, optional
        Weight of the minimum-change prior relative to the markers' (default 1e-12; 0: off):
        among equally good fits, the one nearest the previous frame.
    lab_rotation : str or list of str, optional
        Rotations of the lab axes into the model's, ``"AXIS:DEGREES"`` applied in order
        (``"x:-90"`` for a Z-up capture and a Y-up model; several comma-separated in one str,
        as ``--lab-rotation``).

    Returns
    -------
    Result

    Raises
    ------
    ShapeError
        An array has the wrong shape or dtype.
    MemoryError
        ``positions`` (say, a broadcast view) does not fit in memory as float64.
    SettingsError
        A setting is out of its domain, or ``setup`` is given without ``times``.
    TrialError
        A marker name is repeated or empty, a time is not finite or does not increase, no
        model marker has data, or fewer than 3 of the model's markers (with a positive weight
        and a position in some frame) leave coordinates unseen that the model's markers see,
        or the markers lie more than 5 times as far apart as the model's, or less than a fifth
        (positions not in metres: millimetres given as metres, say).
    FileFormatError
        The setup file is malformed.
    TypeError
        ``progress`` is not callable.
    KeyboardInterrupt
        Ctrl-C during the solve (it stops within about 50 ms).

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
    >>> res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, "sqp", times=syn.trial.times)
    >>> res.metrics["frames"]
    20
    """
def solve_many(
    model: Model,
    trials: Sequence[_Path],
    method: Literal["lm", "sqp"] = "lm",
    *,
    output_dir: Optional[_Path] = None,
    format: Literal["csv", "mot", "sto"] = "csv",
    threads: int = 1,
    results: bool = True,
    summary: bool = True,
    progress: Optional[Callable[[int, int], object]] = None,
    setup: Optional[_Path] = None,
    marker_weights: Optional[Mapping[str, float]] = None,
    gamma: Optional[float] = None,
    zeta: Optional[float] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    qp_solver: Literal["active-set", "clarabel", "clarabel-unpolished"] = "active-set",
    marker_prefix: Optional[str] = None,
    minimum_change: Optional[float] = None,
    lab_rotation: Union[str, Sequence[str], None] = None,
) -> List[Dict[str, Any]]:
    """Solves many trial files, in parallel on one machine: each trial on one thread exactly as
    :func:`solve` (or ``mko solve``) solves it alone, ``threads`` trials at once; with
    ``output_dir``, writes what ``mko batch`` writes.

    A trial that fails (unreadable, too few of the model's markers, no frame solved) does
    not stop the others: its dict says so (``status`` ``"error"`` and the ``error`` message); nothing is
    raised for it.

    Parameters
    ----------
    model : Model
    trials : list of str or os.PathLike
        Marker trials (``.trc`` or ``.c3d``); with ``output_dir``, of distinct file stems.
    method : {"lm", "sqp"}, default "lm"
        As :func:`solve`.
    output_dir : str or os.PathLike, optional
        Write each trial's coordinates ``output_dir/<stem>.<format>``, its metrics
        ``output_dir/<stem>.metrics.json`` and the summary ``output_dir/batch-summary.csv`` (the
        folder is created when missing). Default: write nothing.
    format : {"csv", "mot", "sto"}, default "csv"
        The coordinates file: CSV (rad, m) or OpenSim motion (degrees, m; ``.mot`` or ``.sto``).
    threads : int, default 1
        Trials solved at once.
    results : bool, default True
        Keep each trial's :class:`Result` (under ``"result"``); False keeps only the summaries.
    summary : bool, default True
        With ``output_dir``, write ``batch-summary.csv`` (``mko.dask`` writes it once for all
        its tasks instead).
    progress : callable, optional
        Called as ``progress(done, total)`` in trials, about every 50 ms and at the end; an
        exception it raises stops the batch (trials under way finish) and is raised here.
    setup, marker_weights, gamma, zeta, tolerance, max_iterations, qp_solver, marker_prefix, minimum_change, lab_rotation
        As :func:`solve`, for every trial (``lab_rotation`` as ``mko batch --lab-rotation``).

    Returns
    -------
    list of dict
        One per trial, in order: ``trial``, ``status`` (``"ok"`` or ``"error"``), ``error``
        (str or None), ``frames``, the frames per status (``converged``, ``max_iterations``,
        ``stalled``, ``qp_failed``, ``failed``, ``no_markers``, ``suspect``),
        ``reconstruction_rms_m_mean`` (m), ``second_starts``, ``frames_with_dropped_markers``,
        ``frames_with_unobserved_coordinates``, ``seconds`` (the trial's wall time), ``output`` and
        ``metrics`` (the paths written, or None), ``warnings`` (list of str) and, with
        ``results``, ``result`` (the :class:`Result`, None when the trial failed before any).

    Raises
    ------
    SettingsError
        A setting is out of its domain (a ``lab_rotation`` item not ``AXIS:DEGREES``), two
        trials share a stem (to within case), a trial would write the summary's name, or an
        output would overwrite an input; nothing is solved then.
    TypeError
        ``progress`` is not callable, ``trials`` is one path rather than a list, or
        ``lab_rotation`` is neither a str nor a list of str.
    KeyboardInterrupt
        Ctrl-C during the batch.

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
    >>> t = syn.trial
    >>> mko.write_trc("/tmp/many1.trc", t.marker_names, t.times, t.positions, 100.0)
    >>> rows = mko.solve_many(model, ["/tmp/many1.trc"], output_dir="/tmp/many")
    >>> rows[0]["status"], rows[0]["frames"], rows[0]["output"]
    ('ok', 20, '...many1.csv')
    >>> rows[0]["result"].q.shape
    (20, 67)
    """

def _plan_batch(trials: Sequence[_Path], output_dir: _Path, format: str, inputs: Sequence[_Path]) -> str: ...
def _write_batch_summary(rows: Sequence[Mapping[str, Any]], path: _Path) -> None: ...
def synthesize(
    model: Model,
    motion: Literal["rom", "throw", "static"] = "rom",
    *,
    frames: int = 500,
    rate: float = 100.0,
    noise_mm: float = 0.0,
    seed: int = 0,
) -> Synthetic:
    """Synthesises a trial of ``model`` with known truth.

    Parameters
    ----------
    model : Model
    motion : {"rom", "throw", "static"}, default "rom"
        ``"rom"`` moves each coordinate in turn over its range; ``"throw"`` is a whole-body
        overhead throw; ``"static"`` holds the neutral pose (a static trial; for a closed-loop
        model, the closed pose nearest it). Closed loops are assembled at every frame.
    frames : int, default 500
    rate : float, default 100.0
        Sampling rate, Hz.
    noise_mm : float, default 0.0
        Standard deviation of the Gaussian noise added to each marker coordinate, mm.
    seed : int, default 0
        Seed of the noise.

    Returns
    -------
    Synthetic

    Raises
    ------
    SettingsError
        A setting is out of its domain (no frame, a non-positive rate, negative noise, more
        frames than memory allows).

    Examples
    --------
    >>> model = mko.Model.load("models/upperlimb67.json")
    >>> syn = mko.synthesize(model, "throw", frames=20, noise_mm=1.0, seed=1)
    >>> syn.truth_independent.shape
    (20, 61)
    """

def calibrate(
    model: Model,
    positions: Optional[npt.ArrayLike] = None,
    marker_names: Optional[List[str]] = None,
    *,
    times: Optional[npt.ArrayLike] = None,
    static_positions: Optional[npt.ArrayLike] = None,
    static_marker_names: Optional[List[str]] = None,
    setup: Optional[_Path] = None,
    marker_prefix: Optional[str] = None,
    marker_weights: Optional[Mapping[str, float]] = None,
    frames: int = 60,
    symmetric: bool = False,
    marker_sd_mm: Optional[float] = None,
    segment_sd: float = 0.1,
    noise_mm: float = 1.0,
    threads: Optional[int] = None,
    html: Optional[_Path] = None,
) -> Tuple[Model, Dict[str, Any]]:
    """Calibrates ``model`` to a subject: each segment's scale factor, each marker's place on its
    segment and (for the upper-limb model) the scapula's ellipsoid, from a capture and, better,
    a static trial in which the subject stands in the model's default pose.

    The capture is solved with the generic model; the static trial's mean frame places the
    markers on the segments; then the poses of frames chosen to cover the motion and the
    subject's parameters are solved together, each parameter held near its generic value by a
    prior where the data cannot tell. See ``README.md`` ("Calibrate, then solve").

    Parameters
    ----------
    model : Model
        The generic model.
    positions : array_like, shape (frames, markers, 3), optional
        The capture's marker positions, m (NaN for gaps): a range of motion, or any trial that
        moves the joints. Without it, the static trial (``static_positions``, or the Scale
        setup's) is calibrated on alone.
    marker_names : list of str, optional
        The name of each column of ``positions`` (matched as :func:`solve` matches them).
    times : array_like, shape (frames,), optional
        Frame times, s, of the capture (without one, of the static trial); needed with an IK
        ``setup``.
    static_positions : array_like, shape (static_frames, static_markers, 3), optional
        A static trial, m: the subject standing in the model's default pose (every joint at
        its default; the root anywhere).
    static_marker_names : list of str, optional
        The names of the static trial's columns (default: ``marker_names``).
    setup : str or os.PathLike, optional
        An OpenSim IK setup (``.xml``): its marker weights and time range (for the capture). Or
        an OpenSim Scale setup: its static trial (the ``<MarkerPlacer>``'s ``<marker_file>``,
        within its ``<time_range>``; unless ``static_positions`` is given), its segment factors
        (held), its static pose solved with its placer's tasks on the scaled model and held
        while the markers move far, as OpenSim's marker placer moves them; its marker set is
        not applied to ``model`` (a warning says so: load the model with
        ``Model.load(path, markerset=...)``).
    marker_prefix : str, optional
        The subject whose prefixed labels (``Subject:NAME``) to use.
    marker_weights : dict of str to float, optional
        Weights by marker name, overriding the model's.
    frames : int, default 60
        Frames of the capture fitted together with the parameters (chosen to cover the motion).
    symmetric : bool, default False
        One scale factor for each left/right pair of segments.
    marker_sd_mm : float, optional
        Prior standard deviation of a marker's offset from its scaled generic place, per axis,
        mm (default 10; 100 with a Scale setup, whose markers move far as OpenSim's placer
        moves them).
    segment_sd : float, default 0.1
        Prior standard deviation of a segment's scale factor around the subject's overall one.
    noise_mm : float, default 1.0
        The marker noise the priors are weighed against, mm.
    threads : int, optional
        Threads (default: every core); the result does not depend on it.
    html : str or os.PathLike, optional
        Write a self-contained HTML report of the calibration here (``.html``): scale factors,
        marker displacements, the ellipsoids, the capture's marker RMS per frame before and
        after.

    Returns
    -------
    tuple of (Model, dict)
        The subject's model (``Model.save`` writes it), and the report: ``rms_before_m`` and
        ``rms_after_m`` (mean marker RMS over the capture with the generic and the subject's
        model, m), ``segments`` (name, ``scale``, ``determined``, ``given``: held at a Scale
        setup's factor), ``markers`` (name, body,
        ``position_m``, ``displacement_mm`` from the generic place, ``offset_m``,
        ``determined``, ``measured``, ``fixed`` (held, not estimated), ``at_bound``: an axis of
        its offset on its bound, warned
        of), ``surfaces``, ``frames_used``, ``undetermined`` (parameters the data
        could not determine, left near their priors), ``warnings``, timings.

    Raises
    ------
    ShapeError
        An array has the wrong shape.
    SettingsError
        A setting is out of its domain.
    TrialError
        The static trial (without one, the capture) measures at most half of the model's
        markers (the message names the missing ones), or no frame can be solved.

    Examples
    --------
    >>> generic = mko.Model.load("models/fullbody47.json")
    >>> subject = mko.synthetic_subject(generic, seed=1)
    >>> rom = mko.synthesize(subject, "rom", frames=470, noise_mm=1.0, seed=2).trial
    >>> still = mko.synthesize(subject, "static", frames=20, noise_mm=1.0, seed=3).trial
    >>> cal, report = mko.calibrate(generic, rom.positions, rom.marker_names,
    ...     static_positions=still.positions, frames=30)
    >>> report["rms_after_m"] < 0.002 < report["rms_before_m"]
    True
    """

def synthetic_subject(
    model: Model,
    *,
    seed: int = 0,
    spread: float = 0.12,
    marker_shift_mm: float = 14.0,
) -> Model:
    """A synthetic subject of ``model``: every segment scaled by a factor drawn within
    ``1 +- spread``, every marker moved by about ``marker_shift_mm`` in a random direction, and
    the scapula's ellipsoid (if any) moved and resized. Calibration's ground truth in tests.

    Parameters
    ----------
    model : Model
        The generic model.
    seed : int, default 0
    spread : float, default 0.12
        Segment scale factors are uniform within ``1 +- spread`` (below 0.5).
    marker_shift_mm : float, default 14.0
        Mean distance each marker moves from its scaled generic place, mm.

    Returns
    -------
    Model

    Raises
    ------
    SettingsError
        A setting is out of its domain.

    Examples
    --------
    >>> generic = mko.Model.load("models/fullbody47.json")
    >>> mko.synthetic_subject(generic, seed=3).n_markers
    40
    """
