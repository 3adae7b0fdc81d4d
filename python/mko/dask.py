"""Many trials on a Dask cluster: each trial a task, solved on a worker exactly as
``mko batch`` (and :func:`mko.solve_many`) solves it, its files written where ``mko batch``
writes them.

Needs Dask's distributed scheduler: ``pip install mko[dask]``. Every worker needs mko
installed and must see the model, the trials and the output folder under the same paths as
the client (a shared filesystem); relative paths are made absolute on the client.

Example, on this machine::

    from distributed import Client, LocalCluster
    import mko.dask

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        rows = mko.dask.solve_trials(client, "models/upperlimb67.json", trials, "out")

and on an existing cluster, ``Client("tcp://scheduler:8786")`` instead.
"""

from __future__ import annotations

import functools
import os
import uuid
import warnings
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

__all__ = ["solve_trials"]

_Path = Union[str, "os.PathLike[str]"]

# the models a worker process has loaded, by absolute path: (modification time, Model)
_MODELS: Dict[str, Tuple[int, Any]] = {}


def _distributed() -> Any:
    """The ``distributed`` module, or an ImportError naming the extra to install."""
    try:
        import distributed
    except ImportError as e:
        raise ImportError(
            "mko.dask needs Dask's distributed scheduler, which is not installed: pip install mko[dask]"
        ) from e
    return distributed


def _model(path: str) -> Any:
    """The model at ``path``, loaded once per worker process (again when the file changes)."""
    import mko

    mtime = os.stat(path).st_mtime_ns
    hit = _MODELS.get(path)
    if hit is None or hit[0] != mtime:
        hit = (mtime, mko.Model.load(path))
        _MODELS[path] = hit
    return hit[1]


def _solve_one(
    trial: str, *, model: str, output_dir: str, format: Literal["csv", "mot", "sto"], settings: Dict[str, Any]
) -> Dict[str, Any]:
    """One task: ``trial`` solved on a worker as a batch of one (the summary CSV is the
    client's); returns its summary dict. Warnings travel in the dict, not the worker's log."""
    import mko

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mko.MkoWarning)
        rows = mko.solve_many(
            _model(model),
            [trial],
            output_dir=output_dir,
            format=format,
            threads=1,
            results=False,
            summary=False,
            **settings,
        )
    return rows[0]


def _failure_row(trial: str, error: str) -> Dict[str, Any]:
    """The dict of a trial whose task did not return (keys as :func:`mko.solve_many`'s)."""
    row: Dict[str, Any] = {"trial": trial, "status": "error", "error": error, "output": "", "metrics": ""}
    for key in ("frames", "converged", "max_iterations", "stalled", "qp_failed", "failed", "no_markers", "suspect",
                "second_starts", "frames_with_dropped_markers", "frames_with_unobserved_coordinates"):
        row[key] = 0
    row.update(reconstruction_rms_m_mean=float("nan"), seconds=float("nan"), warnings=[])
    return row


def solve_trials(
    client: Any,
    model: _Path,
    trials: Sequence[_Path],
    output_dir: _Path,
    format: Literal["csv", "mot", "sto"] = "csv",
    *,
    timeout: Optional[float] = None,
    **settings: Any,
) -> List[Dict[str, Any]]:
    """Solves trial files on a Dask cluster, one task a trial, and writes what ``mko batch``
    writes: ``output_dir/<stem>.<format>``, ``output_dir/<stem>.metrics.json`` per trial (by
    the workers) and ``output_dir/batch-summary.csv`` (by the client, at the end).

    Each trial is solved on one thread exactly as :func:`mko.solve` solves it alone. A trial
    that fails (unreadable, no matching markers, no frame solved, a task that raised on its
    worker or did not finish within ``timeout``) does not stop the others: its dict says so
    (``status`` ``"error"``, ``error``), the summary lists it, and nothing is raised for it.

    Parameters
    ----------
    client : distributed.Client
        A client of the cluster (``Client(LocalCluster(...))``, or
        ``Client("tcp://scheduler:8786")`` for an existing one).
    model : str or os.PathLike
        The model file (``.json`` or ``.osim``), by path: each worker loads it once (a
        :class:`mko.Model` does not pickle; ``Model.save`` writes one to a file).
    trials : list of str or os.PathLike
        Marker trials (``.trc`` or ``.c3d``) of distinct file stems.
    output_dir : str or os.PathLike
        The folder of the outputs (created when missing).
    format : {"csv", "mot", "sto"}, default "csv"
        The coordinates file: CSV (rad, m) or OpenSim motion (degrees, m).
    timeout : float, optional
        Seconds to wait for all the tasks (default: no limit); the trials not finished by then
        are cancelled and reported as errors (a task already running may still write its
        files after this returns).
    **settings
        Any keyword of :func:`mko.solve_many` that sets the solve (``method``, ``setup``,
        ``gamma``, ``tolerance``, ...).

    Returns
    -------
    list of dict
        One per trial, in order, with the keys of :func:`mko.solve_many`'s dicts but
        ``result`` (the results are in the files); ``trial`` as given.

    Raises
    ------
    ImportError
        ``distributed`` is not installed (``pip install mko[dask]``).
    TypeError
        ``model`` is a :class:`mko.Model` rather than a path, ``trials`` is one path rather
        than a list, or a keyword is not a setting.
    SettingsError
        Two trials share a stem, an output would overwrite an input, ``format`` is not known,
        or a setting is out of its domain; nothing is submitted then.

    Examples
    --------
    >>> from distributed import Client, LocalCluster  # doctest: +SKIP
    >>> with LocalCluster(n_workers=2, threads_per_worker=1) as c, Client(c) as client:  # doctest: +SKIP
    ...     rows = mko.dask.solve_trials(client, "models/upperlimb67.json", ["a.trc", "b.trc"], "out")
    """
    distributed = _distributed()
    import mko
    from mko import _native

    if isinstance(model, mko.Model):
        raise TypeError("model: give the model file's path (a Model does not pickle; Model.save writes one)")
    if isinstance(trials, (str, bytes, os.PathLike)):
        raise TypeError("trials: give a list of trial files, not one path")
    for key in ("output_dir", "threads", "results", "summary", "progress"):
        if key in settings:
            raise TypeError(f"solve_trials: `{key}` is not a setting here")
    model_path = os.path.abspath(os.fspath(model))
    given = [os.fspath(t) for t in trials]
    paths = [os.path.abspath(t) for t in given]
    out = os.path.abspath(os.fspath(output_dir))
    if settings.get("setup") is not None:
        settings["setup"] = os.path.abspath(os.fspath(settings["setup"]))
    inputs = [model_path] + ([settings["setup"]] if settings.get("setup") else [])
    summary = _native._plan_batch(paths, out, format, inputs)
    # a model that does not load, or a bad setting, fails here, once, before any task: the
    # tracker takes the same settings keywords and validates them as a solve does
    loaded = mko.Model.load(model_path)
    mko.Tracker(loaded, loaded.marker_names, **settings)
    task = functools.partial(_solve_one, model=model_path, output_dir=out, format=format, settings=settings)
    batch = uuid.uuid4().hex[:8]
    keys = [f"mko-{batch}-{k}" for k in range(len(paths))]
    futures = client.map(task, paths, key=keys, pure=False)
    try:
        distributed.wait(futures, timeout=timeout)
    except distributed.TimeoutError:
        pass  # the unfinished trials become error rows below
    except BaseException:
        client.cancel(futures)
        raise
    rows: List[Dict[str, Any]] = []
    for future, name in zip(futures, given):
        if future.status == "finished":
            rows.append(future.result())
            continue
        if future.status == "error":
            e = future.exception()
            why = f"the task raised on its worker: {type(e).__name__}: {e}"
        else:
            client.cancel([future])
            why = (
                f"not finished within the timeout of {timeout} s (cancelled; a task already "
                "running may still write its files)"
            )
        rows.append(_failure_row(name, why))
    for row, name in zip(rows, given):
        row["trial"] = name
        for w in row.get("warnings", []):
            warnings.warn(f"{name}: {w}", mko.MkoWarning, stacklevel=2)
    _native._write_batch_summary(rows, summary)
    return rows
