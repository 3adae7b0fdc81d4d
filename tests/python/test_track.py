"""mko.Tracker: live capture one frame at a time. Its frames equal mko.solve's rows, any float
dtype and memory layout is accepted, and misuse raises the typed errors."""

import warnings

import numpy as np
import pytest

import mko


def capture(model, motion, frames=30):
    """A synthetic trial with its columns reversed, gaps, a frame without markers and an
    outlier marker (0.3 m off in frame 15)."""
    syn = mko.synthesize(model, motion, frames=frames, noise_mm=1.0, seed=2)
    names = syn.trial.marker_names[::-1]
    p = syn.trial.positions[:, ::-1].copy()
    p[5:9, 4] = np.nan
    p[7, 6, 1] = np.nan  # one component missing: a gap
    p[20] = np.nan
    p[15, 2, 0] += 0.3
    return names, p, syn.trial.times


@pytest.mark.parametrize("method", ["lm", "sqp"])
@pytest.mark.parametrize("which,motion", [("full", "rom"), ("upper", "throw")])
def test_every_frame_equals_the_row_of_solve(method, which, motion, full, upper):
    model = full if which == "full" else upper
    names, p, times = capture(model, motion)
    res = mko.solve(model, p, names, method, times=times)
    # the trial holds what the comparison covers: an outlier, an empty frame
    assert res.dropped[15] != [] and res.status[20] == "no_markers", (res.dropped, res.status)
    tracker = mko.Tracker(model, names, method)
    for f in range(len(times)):
        r = tracker.step(p[f], time=times[f])
        assert r.time == times[f]
        assert r.status == res.status[f]
        assert r.dropped == res.dropped[f]
        assert r.second_start == res.second_start[f]
        assert r.iterations == res.iterations[f]
        np.testing.assert_array_equal(r.q, res.q[f])
        np.testing.assert_array_equal(r.q_independent, res.q_independent[f])
        np.testing.assert_array_equal(r.rms_m, res.reconstruction_rms_m[f])
        assert r.q.dtype == np.float64 and r.q.shape == (model.n_coordinates,)
    assert tracker.frames == len(times)


def test_float32_lists_and_non_contiguous_frames(full):
    syn = mko.synthesize(full, "rom", frames=6, noise_mm=1.0, seed=4)
    names, frames = syn.trial.marker_names, syn.trial.positions
    single = frames.astype(np.float32)
    # the same values as float64, contiguous: what every other form must give
    reference = mko.Tracker(full, names)
    want = [reference.step(f.astype(np.float64)).q for f in single]
    forms = {
        "float32": lambda f: f,
        "Fortran order": lambda f: np.asfortranarray(f.astype(np.float64)),
        "a strided view": lambda f: np.repeat(f.astype(np.float64), 2, axis=0)[::2],
        "a transposed view": lambda f: f.astype(np.float64).T.copy().T,
        "nested lists": lambda f: f.astype(np.float64).tolist(),
    }
    for label, form in forms.items():
        tracker = mko.Tracker(full, names)
        for k, f in enumerate(single):
            x = form(f)
            if isinstance(x, np.ndarray) and label != "float32":
                assert not x.flags.c_contiguous, label
            np.testing.assert_array_equal(tracker.step(x).q, want[k], err_msg=label)
    # the input is not modified, and a result does not change when the tracker steps on
    r = tracker.step(single[0])
    q = r.q.copy()
    tracker.step(single[1])
    np.testing.assert_array_equal(r.q, q)


def test_time_defaults_to_the_frame_index_and_reset_starts_over(full):
    syn = mko.synthesize(full, "rom", frames=3, noise_mm=1.0, seed=1)
    tracker = mko.Tracker(full, syn.trial.marker_names)
    first = [tracker.step(p) for p in syn.trial.positions]
    assert [r.time for r in first] == [0.0, 1.0, 2.0]
    tracker.reset()
    assert tracker.frames == 0
    again = tracker.step(syn.trial.positions[0])
    assert again.time == 0.0
    np.testing.assert_array_equal(again.q, first[0].q)  # cold-started as a new tracker
    assert tracker.method == "lm" and tracker.marker_names == syn.trial.marker_names
    assert "fullbody47" in repr(tracker) and "converged" in repr(again)


def test_misuse_raises_typed_errors(full):
    names = full.marker_names
    tracker = mko.Tracker(full, names)
    frame = mko.synthesize(full, "rom", frames=1, seed=1).trial.positions[0]
    for bad in [frame[:-1], frame.reshape(-1), frame[None], np.zeros((40, 2)), "frame", [[1.0, "x", 2.0]] * 40]:
        with pytest.raises(mko.ShapeError, match="positions"):
            tracker.step(bad)
    inf = frame.copy()
    inf[3, 1] = np.inf
    with pytest.raises(mko.ShapeError, match=f"y of marker `{names[3]}`"):
        tracker.step(inf)
    with pytest.raises(mko.TrialError, match="finite"):
        tracker.step(frame, time=float("nan"))
    assert tracker.frames == 0  # nothing was stepped
    # (a user's walk) millimetres given as metres are refused on the first frame; a time that
    # does not increase is refused as a trial's is
    with pytest.raises(mko.TrialError, match="millimetres read as metres"):
        tracker.step(frame * 1000.0)
    tracker.step(frame, time=0.5)
    for t in (0.5, 0.0):
        with pytest.raises(mko.TrialError, match="does not increase"):
            tracker.step(frame, time=t)
    tracker.reset()
    with pytest.raises(mko.SettingsError, match="method"):
        mko.Tracker(full, names, "newton")
    with pytest.raises(mko.SettingsError, match="qp_solver|QP"):
        mko.Tracker(full, names, "sqp", qp_solver="simplex")
    with pytest.raises(mko.SettingsError, match="gamma"):
        mko.Tracker(full, names, gamma=-1.0)
    with pytest.raises(mko.SettingsError, match="minimum_change"):
        mko.Tracker(full, names, minimum_change=-1.0)
    with pytest.raises(mko.SettingsError, match="minimum_change"):
        mko.solve(full, frame[None], names, minimum_change=-1.0)
    with pytest.raises(mko.SettingsError, match="marker_weights"):
        mko.Tracker(full, names, marker_weights={"NOPE": 1.0})
    with pytest.raises(mko.TrialError, match="listed twice"):
        mko.Tracker(full, names + names[:1])
    with pytest.warns(mko.MkoWarning, match="EXTRA"):
        t = mko.Tracker(full, names + ["EXTRA"])
    with pytest.raises(mko.ShapeError, match=r"\(41, 3\)"):
        t.step(frame)
    with pytest.raises(FileNotFoundError):
        mko.Tracker(full, names, setup="no/such/setup.xml")


def test_setup_from_file_tasks_take_each_frames_time(repo, tmp_path):
    gait = repo / "tests/data/opensim/gait2392"
    text = (gait / "subject01_Setup_IK.xml").read_text()
    task = (
        '<IKCoordinateTask name="knee_angle_l"><apply>true</apply><weight>1000</weight>'
        "<value_type>from_file</value_type></IKCoordinateTask>"
    )
    text = text.replace(
        "<coordinate_file></coordinate_file>", f"<coordinate_file>{gait / 'subject01_walk1_ik.mot'}</coordinate_file>", 1
    ).replace("</objects>", task + "</objects>", 1)
    setup = tmp_path / "setup.xml"
    setup.write_text(text)
    model = mko.Model.load(gait / "subject01_simbody.osim")
    t = mko.read_trc(gait / "subject01_walk1.trc")
    # the same set-up as the solve's, with the same warnings (markers the model lacks, and absent)
    with warnings.catch_warnings(record=True) as solve_told:
        warnings.simplefilter("always")
        res = mko.solve(model, t.positions, t.marker_names, times=t.times, setup=setup)
    with warnings.catch_warnings(record=True) as told:
        warnings.simplefilter("always")
        tracker = mko.Tracker(model, t.marker_names, setup=setup)
    messages = [str(w.message) for w in told]
    assert messages == [str(w.message) for w in solve_told] and len(messages) == 2, messages
    assert all(issubclass(w.category, mko.MkoWarning) for w in told)
    with pytest.raises(mko.SettingsError, match="time"):
        tracker.step(t.positions[0])
    # the setup's time range is the solve's; the tracker is fed those frames
    first = int(np.searchsorted(t.times, res.times[0] - 1e-9))
    for k, time in enumerate(res.times):
        r = tracker.step(t.positions[first + k], time=time)
        np.testing.assert_array_equal(r.q, res.q[k])
