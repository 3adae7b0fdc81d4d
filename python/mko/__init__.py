"""mko: multibody kinematics optimisation (joint coordinates from motion-capture markers).

Quick start::

    import mko
    model = mko.Model.load("models/upperlimb67.json")
    syn = mko.synthesize(model, "throw", frames=200, noise_mm=1.0, seed=1)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
    print(res.metrics["reconstruction_rms_m"]["mean"])   # metres
    res.to_mot("throw.mot")                              # OpenSim, degrees

Live capture, one frame at a time (:class:`Tracker`)::

    tracker = mko.Tracker(model, syn.trial.marker_names, "lm")
    for t, frame in zip(syn.trial.times, syn.trial.positions):
        r = tracker.step(frame, time=t)                  # r.q: all coordinates, rad and m

Many trial files at once (:func:`solve_many`; on a Dask cluster, :mod:`mko.dask`)::

    rows = mko.solve_many(model, ["s01/t1.trc", "s01/t2.trc"], output_dir="out", threads=2)
    [(r["trial"], r["status"], r["reconstruction_rms_m_mean"]) for r in rows]

Units: metres, radians, seconds (MOT files: degrees). Arrays are float64 numpy arrays;
positions are frames x markers x 3 with NaN for gaps. Errors derive from :class:`MkoError`
(and, but for the base class, from ``ValueError``); notices come as :class:`MkoWarning`.
"""

from ._errors import (
    FileFormatError,
    MkoError,
    MkoWarning,
    ModelError,
    SettingsError,
    ShapeError,
    TrialError,
)
from ._native import (
    FrameResult,
    Model,
    Result,
    Synthetic,
    Tracker,
    Trial,
    calibrate,
    read_c3d,
    read_trc,
    solve,
    solve_many,
    synthesize,
    synthetic_subject,
    write_trc,
)

__all__ = [
    "FileFormatError",
    "FrameResult",
    "MkoError",
    "MkoWarning",
    "Model",
    "ModelError",
    "Result",
    "SettingsError",
    "ShapeError",
    "Synthetic",
    "Tracker",
    "Trial",
    "TrialError",
    "calibrate",
    "read_c3d",
    "read_trc",
    "solve",
    "solve_many",
    "synthesize",
    "synthetic_subject",
    "write_trc",
]
