"""Regression tests of the defects a probe of bad inputs found from Python (issue 14)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

import mko


@pytest.fixture(scope="module")
def gait(repo):
    return repo / "tests/data/opensim/gait2392"


def test_nan_coordinates_are_typed_errors_not_panics(gait):
    # defect 2: Spline::eval panicked on NaN (Gait2392's knee is spline-coupled)
    model = mko.Model.load(gait / "subject01_simbody.osim")
    q = model.defaults.copy()
    q[model.independent_names.index("knee_angle_r")] = np.nan
    for f in (model.forward_kinematics, model.marker_jacobian, model.assemble, model.loop_residual):
        with pytest.raises(mko.ShapeError, match=r"knee|finite") as e:
            f(q)
        assert isinstance(e.value, ValueError) and isinstance(e.value, mko.MkoError)
    q[3] = np.inf
    with pytest.raises(mko.ShapeError, match="finite"):
        model.forward_kinematics(q)


def test_progress_must_be_callable(full):
    syn = mko.synthesize(full, "rom", frames=5)
    with pytest.raises(TypeError, match="progress must be a callable"):
        mko.solve(full, syn.trial.positions, syn.trial.marker_names, progress=5)


@pytest.mark.parametrize("threads", [1, 2])
def test_an_exception_in_progress_stops_the_solve_and_propagates(full, threads):
    # defect 3: `let _ = cb.call1(...)` discarded the exception and the solve ran on
    syn = mko.synthesize(full, "rom", frames=60000, noise_mm=1.0, seed=1)
    raised = []

    class Stop(Exception):
        pass

    def progress(done, total):
        raised.append((time.monotonic(), done, total))
        raise Stop("enough")

    start = time.monotonic()
    with pytest.raises(Stop, match="enough"):
        mko.solve(full, syn.trial.positions, syn.trial.marker_names, progress=progress, threads=threads)
    back = time.monotonic()
    assert len(raised) == 1, raised
    t, done, total = raised[0]
    assert total == 60000 and done < total
    # the solve stopped soon after the exception, long before it would have ended
    assert back - t < 2.0 and done / total < 0.5, (back - start, done)


def test_ctrl_c_stops_a_long_solve(repo):
    # defect 3: SIGINT during a long solve only raised after the solve finished
    code = textwrap.dedent(
        """
        import sys, time, mko
        model = mko.Model.load("models/fullbody47.json")
        syn = mko.synthesize(model, "rom", frames=200000, noise_mm=1.0, seed=1)
        def progress(done, total):
            if done:
                print("solving", flush=True)
        try:
            mko.solve(model, syn.trial.positions, syn.trial.marker_names, progress=progress)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code], cwd=repo, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "solving"
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 3, out
    stopped = float(out.split("interrupted")[1].split()[0])
    assert stopped - sent < 1.0, stopped - sent


def test_a_setup_needs_times(gait):
    # defect 6: without times, the frame indices were taken as seconds
    model = mko.Model.load(gait / "subject01_simbody.osim")
    t = mko.read_trc(gait / "subject01_walk1.trc")
    with pytest.raises(mko.SettingsError, match="times"):
        mko.solve(model, t.positions, t.marker_names, setup=gait / "subject01_Setup_IK.xml")
    res = mko.solve(model, t.positions, t.marker_names, setup=gait / "subject01_Setup_IK.xml", times=t.times)
    assert len(res.status) == 121


def test_python_validates_as_the_cli_does(full, tmp_path):
    # defect 9
    syn = mko.synthesize(full, "rom", frames=8, noise_mm=1.0, seed=2)
    p, names, times = syn.trial.positions, list(syn.trial.marker_names), syn.trial.times
    dup = names[:]
    dup[3] = dup[2]
    with pytest.raises(mko.TrialError, match=f"`{dup[2]}` is listed twice"):
        mko.solve(full, p, dup)
    bad_times = times.copy()
    bad_times[4] = np.nan
    with pytest.raises(mko.TrialError, match="time of frame 5"):
        mko.solve(full, p, names, times=bad_times)
    with pytest.raises(mko.TrialError, match="does not increase"):
        mko.solve(full, p, names, times=np.zeros(8))
    # a name the model lacks: ignored with a warning, as the CLI does
    other = names[:]
    other[0] = "NOT_A_MARKER"
    with pytest.warns(mko.MkoWarning, match="NOT_A_MARKER"):
        mko.solve(full, p, other)
    # one NaN component is a gap of that marker in that frame, as in a TRC file
    one = p.copy()
    one[3, 5, 1] = np.nan
    whole = p.copy()
    whole[3, 5, :] = np.nan
    a, b = mko.solve(full, one, names), mko.solve(full, whole, names)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.reconstruction_rms_m[3] == b.reconstruction_rms_m[3]
    # write_trc refuses what read_trc would refuse, and writes nothing
    out = tmp_path / "x.trc"
    with pytest.raises(mko.SettingsError, match="rate"):
        mko.write_trc(out, names, times, p, float("nan"))
    with pytest.raises(mko.TrialError):
        mko.write_trc(out, dup, times, p, 100.0)
    assert not out.exists()
    mko.write_trc(out, names, times, p, 100.0)
    back = mko.read_trc(out)
    np.testing.assert_allclose(back.positions, p, atol=1e-9)


def test_messages_name_what_is_wrong(repo):
    # defect 10: `x:nan` was accepted and gave all-NaN positions silently
    with pytest.raises(mko.SettingsError, match="finite"):
        mko.read_c3d(repo / "tests/data/c3d/walking_Marche.c3d", lab_rotation=["x:nan"])


def test_a_wild_marker_value_is_dropped_and_reported(full):
    syn = mko.synthesize(full, "throw", frames=30, noise_mm=1.0, seed=3)
    p = syn.trial.positions.copy()
    p[12, 7, 0] += 10.0  # 10 m off
    res = mko.solve(full, p, syn.trial.marker_names)
    assert res.dropped[12] == [full.marker_names[7]]
    assert all(d == [] for f, d in enumerate(res.dropped) if f != 12)
    # the frame's first solve, with the wild value, ended far above the last good fit: a second
    # start, reported per frame and counted in the metrics
    assert res.second_start.dtype == np.bool_ and res.second_start.shape == (30,)
    assert list(np.flatnonzero(res.second_start)) == [12] and res.metrics["second_starts"] == 1
    assert set(res.status) == {"converged"}
    assert res.reconstruction_rms_m.max() < 3e-3


def test_frames_without_a_solution_are_nan(full, tmp_path):
    syn = mko.synthesize(full, "rom", frames=6, seed=4)
    p = syn.trial.positions.copy()
    p[2] = 1e300
    res = mko.solve(full, p, syn.trial.marker_names, times=syn.trial.times)
    assert res.status[2] == "failed"
    assert np.isnan(res.q[2]).all() and not np.isnan(res.q[[0, 1, 3, 4, 5]]).any()
    out = tmp_path / "r.mot"
    with pytest.warns(mko.MkoWarning, match="1 frame"):
        res.to_mot(out)
    assert "nRows=5" in out.read_text()


def test_positions_of_a_readme_walk_are_checked_as_the_tracker_checks_them(full):
    # (found by a user's walk through the README) an infinite position was a gap for
    # mko.solve while Tracker.step refused it; a trial sharing one marker with the model
    # "fitted" it exactly; threads=0 was taken as one thread
    syn = mko.synthesize(full, "rom", frames=5)
    names = syn.trial.marker_names
    p = syn.trial.positions.copy()
    p[3, 7, 2] = np.inf
    with pytest.raises(mko.ShapeError, match=rf"inf for z of marker `{names[7]}` in frame 4"):
        mko.solve(full, p, names)
    tracker = mko.Tracker(full, names)
    with pytest.raises(mko.ShapeError, match="inf"):
        tracker.step(p[3])
    # (a user's walk) millimetres given as metres solved "converged" at 368 m RMS
    with pytest.raises(mko.TrialError, match=r"trial: its markers lie \d+ times .*millimetres read as metres"):
        mko.solve(full, syn.trial.positions * 1000.0, names)
    others = [n if i < 2 else "X_" + n for i, n in enumerate(names)]
    with pytest.raises(mko.TrialError, match="only 2 of the model fullbody47's 40 markers"):
        mko.solve(full, syn.trial.positions, others)
    # the markers counted are those with a positive weight
    zero = {n: 0.0 for n in names[2:]}
    with pytest.raises(mko.TrialError, match="only 2 of the model fullbody47's 40 markers"):
        mko.solve(full, syn.trial.positions, names, marker_weights=zero)
    with pytest.raises(mko.SettingsError, match="threads"):
        mko.solve(full, syn.trial.positions, names, threads=0)
    # (noticed at a review) a marker named but with no position in any frame (a C3D's unused
    # slot) counted as shared: two filled columns and 38 empty ones solved as a perfect fit
    empty = syn.trial.positions.copy()
    empty[:, 2:, :] = np.nan
    with pytest.raises(mko.TrialError, match=r"^trial: only 2 of .*listed but with no position in any frame solved"):
        mko.solve(full, empty, names)
    # the refusal says which array it is about (found by a user's walk)
    with pytest.raises(mko.TrialError, match=r"^static trial: only 2 of"):
        mko.calibrate(full, syn.trial.positions, names, static_positions=empty)
    # a marker filled in one frame only still counts
    empty[2, 2, :] = syn.trial.positions[2, 2, :]
    empty[2, 3, :] = syn.trial.positions[2, 3, :]
    assert len(mko.solve(full, empty, names).status) == 5


def test_write_trc_refuses_what_read_trc_would(full, tmp_path):
    # (the review of the infinite-position fix) write_trc wrote `inf`, which read_trc refuses
    syn = mko.synthesize(full, "rom", frames=3)
    p = syn.trial.positions.copy()
    p[1, 2, 0] = -np.inf
    out = tmp_path / "bad.trc"
    with pytest.raises(mko.ShapeError, match="frame 2"):
        mko.write_trc(out, syn.trial.marker_names, syn.trial.times, p, syn.trial.rate)
    # (its second review) a position too large for mm, times closer than the microsecond written
    p[1, 2, 0] = 1e306
    with pytest.raises(mko.TrialError, match="too large to write in mm"):
        mko.write_trc(out, syn.trial.marker_names, syn.trial.times, p, syn.trial.rate)
    with pytest.raises(mko.TrialError, match="closer than the microsecond"):
        mko.write_trc(out, syn.trial.marker_names, [0.0, 1e-7, 2e-7], syn.trial.positions, syn.trial.rate)
    assert not out.exists()
    mko.write_trc(out, syn.trial.marker_names, [0.0, 1e-6, 2e-6], syn.trial.positions, syn.trial.rate)
    assert np.array_equal(mko.read_trc(out).times, [0.0, 1e-6, 2e-6])


def test_writers_refuse_a_path_of_another_format_and_leave_it_alone(upper, repo, tmp_path):
    # (noticed at a review) res.to_csv("trial.trc") wrote CSV over the trial, Model.save over an
    # .osim wrote JSON into it: each writer takes only its own extension, a SettingsError
    # before anything is written
    t = mko.read_trc(repo / "models/trials/upperlimb67_throw.trc")
    res = mko.solve(upper, t.positions[:3], t.marker_names)
    kept = tmp_path / "kept"
    kept.mkdir()
    writes = [
        (res.to_csv, "trial.trc"),
        (res.to_mot, "coordinates.csv"),
        (res.to_html, "report.json"),
        (upper.save, "model.osim"),
        (lambda p: mko.write_trc(p, t.marker_names, t.times[:3], t.positions[:3], t.rate), "trial.csv"),
    ]
    for write, name in writes:
        path = kept / name
        path.write_text("the user's file\n")
        with pytest.raises(mko.SettingsError, match=name):
            write(path)
        assert path.read_text() == "the user's file\n", name
    # their own extensions, any case
    res.to_csv(tmp_path / "q.CSV")
    res.to_mot(tmp_path / "q.sto")
    upper.save(tmp_path / "m.json")
    assert (tmp_path / "q.CSV").exists() and (tmp_path / "q.sto").exists() and (tmp_path / "m.json").exists()


def test_unreadable_files_raise_the_oserror_open_would(full, tmp_path):
    """(a lab's walk) a directory given as a model or trial raised a bare OSError; a file that
    cannot be read raises what Python's open() raises; and a trial of no frames says so (it
    said no marker had data)."""
    folder = tmp_path / "adir.json"
    folder.mkdir()
    with pytest.raises(IsADirectoryError, match="adir.json"):
        mko.Model.load(folder)
    trc = tmp_path / "tr.trc"
    trc.mkdir()
    with pytest.raises(IsADirectoryError, match="tr.trc"):
        mko.read_trc(trc)
    with pytest.raises(FileNotFoundError):
        mko.read_trc(tmp_path / "none.trc")
    names = list(full.marker_names)
    with pytest.raises(mko.TrialError, match="no frames"):
        mko.solve(full, np.zeros((0, len(names), 3)), names)


def test_positions_that_are_not_an_array_are_named_by_type(full):
    # a string for the positions read "got <class 'str'> array of shape no shape"
    with pytest.raises(mko.ShapeError, match=r"positions: expected a float64 array of shape \(frames, 40, 3\), got a str: 'abc'$"):
        mko.solve(full, "abc", full.marker_names)
    with pytest.raises(mko.ShapeError, match=r"got a list: \[\[1, 2\], \[3\]\]"):
        mko.solve(full, [[1, 2], [3]], full.marker_names)
    # an array keeps its dtype and shape in the message
    with pytest.raises(mko.ShapeError, match=r"got float64 array of shape \(2, 3\)"):
        mko.solve(full, np.zeros((2, 3)), full.marker_names)
