"""Plots of a solved trial with matplotlib (``pip install mko[plot]``).

``Result.plot()`` calls :func:`plot_result`. For everything at once in a browser, with a 3D
replay and no dependency, use ``Result.to_html(path)`` instead.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np

from ._optional import require

if TYPE_CHECKING:  # pragma: no cover
    from ._native import Result

__all__ = ["plot_result"]

#: Coordinates drawn when none are named: the independent ones that move most.
DEFAULT_COUNT = 6

_STATUS_COLORS = {
    "max_iterations": "#ef6c00",
    "stalled": "#8e24aa",
    "qp_failed": "#c62828",
    "failed": "#000000",
    "no_markers": "#9e9e9e",
    "suspect": "#d81b60",
}


def _pyplot() -> Any:
    return require("matplotlib.pyplot", "Result.plot", "plot", "matplotlib", "Result.to_html(path)")


def plot_result(
    result: "Result",
    coordinates: Optional[Sequence[str]] = None,
    *,
    path: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> Any:
    """Plot coordinates over time and the per-frame reconstruction RMS.

    Parameters
    ----------
    result : mko.Result
        A solved trial.
    coordinates : sequence of str, optional
        Independent coordinates to draw, by name. Default: the six with the largest range over
        the trial.
    path : str or path-like, optional
        Also save the figure there (any format matplotlib writes, by extension).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per coordinate (degrees for rotations, millimetres for translations, the
        limits dashed), then the reconstruction RMS (mm) with frames that did not converge
        marked by status.

    Raises
    ------
    ImportError
        When matplotlib is not installed (the ``plot`` extra).
    KeyError
        When a name is not an independent coordinate of the result.
    """
    plt = _pyplot()
    names = list(result.independent_names)
    model = result.model
    q = np.asarray(result.q_independent)
    all_names = list(result.coordinate_names)
    units = [model.coordinate_units[all_names.index(n)] for n in names]
    # degrees for rotations, millimetres for translations, a coupled coordinate as it is
    shown = {"rad": (180.0 / np.pi, "deg"), "m": (1e3, "mm"), "coupled": (1.0, "coupled")}
    if coordinates is None:
        span = np.nanmax(q, axis=0) - np.nanmin(q, axis=0) if len(q) else np.zeros(len(names))
        scale = np.array([shown[u][0] for u in units])
        order = np.argsort(-(span * scale), kind="stable")
        picked = [int(k) for k in order[: min(DEFAULT_COUNT, len(names))]]
    else:
        picked = []
        for n in coordinates:
            if n not in names:
                raise KeyError(f"`{n}` is not an independent coordinate of this result")
            picked.append(names.index(n))
    t = np.asarray(result.times)
    lower, upper = np.asarray(model.lower), np.asarray(model.upper)
    fig, axes = plt.subplots(len(picked) + 1, 1, sharex=True, figsize=(9, 1.9 * (len(picked) + 1)), squeeze=False)
    for ax, k in zip(axes[:, 0], picked):
        k_scale, unit = shown[units[k]]
        ax.plot(t, q[:, k] * k_scale, color="#1f5fbf", lw=1.4)
        for lim in (lower[k], upper[k]):
            if np.isfinite(lim):
                ax.axhline(lim * k_scale, color="#c62828", ls="--", lw=0.8)
        beyond = (q[:, k] < lower[k]) | (q[:, k] > upper[k])
        if beyond.any():
            ax.plot(t[beyond], q[beyond, k] * k_scale, "o", color="#c62828", ms=3, label="beyond a limit")
            ax.legend(loc="upper right", fontsize=8, frameon=False)
        ax.set_ylabel(unit)
        ax.set_title(names[k], loc="left", fontsize=10)
    ax = axes[-1, 0]
    rms = np.asarray(result.reconstruction_rms_m) * 1e3
    ax.plot(t, rms, color="#1d2330", lw=1.2)
    status = np.asarray(result.status)
    for name, color in _STATUS_COLORS.items():
        hit = status == name
        if hit.any():
            ax.plot(t[hit], rms[hit], "o", color=color, ms=4, label=name.replace("_", " "))
    if (status != "converged").any():
        ax.legend(loc="upper right", fontsize=8, frameon=False)
    ax.set_ylabel("mm")
    ax.set_title("reconstruction RMS", loc="left", fontsize=10)
    ax.set_xlabel("time (s)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(os.fspath(path))
    return fig
