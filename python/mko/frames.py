"""A solved trial as a pandas DataFrame (``pip install mko[pandas]``).

``Result.to_dataframe()`` calls :func:`result_dataframe`. Its columns are named as the CSV
``Result.to_csv`` writes names them (``knee_angle_r[rad]``, ``pelvis_tx[m]``), indexed by
``time[s]``, so ``pandas.read_csv(path, index_col=0)`` of that file reads the same table.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._optional import require

if TYPE_CHECKING:  # pragma: no cover
    from ._native import Result

__all__ = ["result_dataframe"]


def result_dataframe(result: "Result", *, degrees: bool = False, report: bool = False) -> Any:
    """The coordinates of every frame as a DataFrame.

    Parameters
    ----------
    result : mko.Result
        A solved trial.
    degrees : bool, default False
        Rotational coordinates in degrees (columns ``NAME[deg]``) instead of radians;
        translations stay in metres and coupled coordinates in the model's own unit.
    report : bool, default False
        Also the per-frame report's columns, after the coordinates, as ``mko solve --report``
        writes them (docs/metrics.md): ``status``, ``iterations``, ``solve_seconds``,
        ``reconstruction_rms_m``, ``markers_used``, ``constraint_violation_position_m``,
        ``constraint_violation_rotation``, ``limits_violation_revolute_deg``,
        ``limits_violation_prismatic_m``, ``dropped`` (the outlier markers, separated by
        ``;``; empty for none), ``second_start`` and ``unobserved`` (the coordinates the
        frame's markers cannot determine, likewise).

    Returns
    -------
    pandas.DataFrame
        One row a frame, indexed by the frame time (``time[s]``); frames without a solution
        (status ``failed``, ``qp_failed``, ``no_markers``, ``suspect``) hold NaN coordinates.

    Raises
    ------
    ImportError
        pandas is not installed (the message names the extra).
    """
    pd = require("pandas", "Result.to_dataframe", "pandas", "pandas", "Result.to_csv(path)")
    q = np.array(result.q, dtype=float, copy=True)
    units = list(result.model.coordinate_units)
    if degrees:
        rot = np.array([u == "rad" for u in units])
        q[:, rot] = np.degrees(q[:, rot])
        units = ["deg" if u == "rad" else u for u in units]
    columns = [f"{n}[{u}]" for n, u in zip(result.coordinate_names, units)]
    index = pd.Index(np.asarray(result.times, dtype=float), name="time[s]")
    table = pd.DataFrame(q, index=index, columns=columns)
    if report:
        for name, values in result._report_columns().items():
            table[name] = values
    return table
