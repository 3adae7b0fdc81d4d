"""The Python binding surface: conversions, shapes, errors, and end-to-end solves."""

import json
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import mko


def test_model_properties(upper, full):
    assert (upper.n_coordinates, upper.n_independent, upper.n_markers, upper.n_loops, upper.n_loop_equations) == (67, 61, 34, 4, 24)
    assert (full.n_coordinates, full.n_independent, full.n_markers, full.n_loops) == (47, 47, 40, 0)
    assert len(upper.coordinate_names) == 67 and len(upper.independent_names) == 61
    assert "RScapuloThoracic_J1" in upper.coordinate_names and "RScapuloThoracic_J1" not in upper.independent_names
    assert upper.lower.dtype == np.float64 and upper.lower.shape == (61,)
    assert np.all(upper.lower <= upper.upper)
    assert np.isinf(upper.lower[0])  # the root translation is unbounded
    assert upper.is_rotational.dtype == np.bool_
    assert "67 coordinates" in repr(upper)


def test_kinematics_shapes_and_jacobian(full):
    q = full.defaults + 0.1
    x = full.forward_kinematics(q)
    assert x.shape == (40, 3) and x.dtype == np.float64
    j = full.marker_jacobian(q)
    assert j.shape == (120, 47)
    h = 1e-6
    for k in (0, 5, 20, 40):
        dq = np.zeros(47)
        dq[k] = h
        fd = (full.forward_kinematics(q + dq) - full.forward_kinematics(q - dq)).ravel() / (2 * h)
        np.testing.assert_allclose(j[:, k], fd, atol=1e-7)
    # lists are accepted as well as arrays
    assert full.forward_kinematics(list(q)).shape == (40, 3)


def test_assemble_closes_loops(upper):
    r0 = upper.loop_residual(upper.defaults)
    assert r0.shape == (24,) and np.abs(r0).max() > 1e-2
    q = upper.assemble(upper.defaults)
    assert np.abs(upper.loop_residual(q)).max() <= 1e-10
    assert np.all((q >= upper.lower) & (q <= upper.upper))


def test_read_trc_units_and_shapes(repo):
    t = mko.read_trc(repo / "models/trials/upperlimb67_throw.trc")
    assert t.positions.shape == (300, 34, 3) and t.positions.dtype == np.float64
    assert t.times.shape == (300,) and t.rate == 100.0
    # millimetres in the file, metres here: a body is about a metre tall
    assert 0.2 < np.nanmax(t.positions[:, :, 1]) - np.nanmin(t.positions[:, :, 1]) < 3.0


def test_error_hierarchy(tmp_path, upper):
    for cls in (mko.ModelError, mko.FileFormatError, mko.ShapeError, mko.SettingsError, mko.TrialError):
        assert issubclass(cls, mko.MkoError)
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "mko-model", "version": 1, "name": "x", "coordinates": [], "bodies": [{"name": "a", "parent": "nowhere", "joint": {}}]}')
    with pytest.raises(mko.ModelError, match="unknown parent `nowhere`"):
        mko.Model.load(bad)
    bad.write_text('{"format": "mko-model", "vers')
    with pytest.raises(mko.FileFormatError, match="bad.json: line 1"):
        mko.Model.load(bad)
    with pytest.raises(FileNotFoundError):
        mko.Model.load(tmp_path / "missing.json")
    trc = tmp_path / "bad.trc"
    trc.write_text("PathFileType\t4\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t1\t1\tinches\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n")
    with pytest.raises(mko.FileFormatError, match="unknown units `inches`"):
        mko.read_trc(trc)


def test_shape_and_dtype_errors(upper):
    with pytest.raises(mko.ShapeError, match=r"expected shape \(61,\)"):
        upper.forward_kinematics(np.zeros(60))
    with pytest.raises(mko.ShapeError, match="float64"):
        upper.forward_kinematics(np.array(["a"] * 61))
    names = upper.marker_names
    with pytest.raises(mko.ShapeError, match=r"\(frames, 34, 3\)"):
        mko.solve(upper, np.zeros((5, 34, 2)), names)
    with pytest.raises(mko.ShapeError, match=r"\(frames, 34, 3\)"):
        mko.solve(upper, np.zeros((5, 34)), names)
    with pytest.raises(mko.ShapeError, match="times"):
        mko.solve(upper, np.zeros((5, 34, 3)), names, times=np.zeros(4))
    # a broadcast view far larger than memory (it holds none of its own): a MemoryError naming
    # it, not an abort of the interpreter
    huge = np.broadcast_to(np.zeros(3), (10**12, 34, 3))
    with pytest.raises(MemoryError, match=r"positions: 1000000000000 frames of 34 markers"):
        mko.solve(upper, huge, names)
    # times of the wrong length, as a view longer than memory: their length is read first
    for zero in (0.0, np.int64(0)):
        with pytest.raises(mko.ShapeError, match="times"):
            mko.solve(upper, np.zeros((5, 34, 3)), names, times=np.broadcast_to(zero, (10**14,)))
    # an integer view too large to convert: numpy's MemoryError, named
    with pytest.raises(MemoryError, match="positions"):
        mko.solve(upper, np.broadcast_to(np.int64(0), (10**12, 34, 3)), names)


def test_settings_errors(upper):
    syn = mko.synthesize(upper, "throw", frames=3)
    p, n = syn.trial.positions, syn.trial.marker_names
    with pytest.raises(mko.SettingsError, match="method"):
        mko.solve(upper, p, n, method="simplex")
    with pytest.raises(mko.SettingsError, match="max_iterations"):
        mko.solve(upper, p, n, method="sqp", max_iterations=0)
    with pytest.raises(mko.SettingsError, match="gamma"):
        mko.solve(upper, p, n, gamma=-1.0)
    with pytest.raises(mko.SettingsError, match="marker_weights"):
        mko.solve(upper, p, n, marker_weights={"NOPE": 1.0})
    with pytest.raises(mko.SettingsError, match="qp_solver"):
        mko.solve(upper, p, n, method="sqp", qp_solver="simplex")
    with pytest.raises(mko.SettingsError, match="motion"):
        mko.synthesize(upper, "dance")
    with pytest.raises(mko.TrialError):
        mko.solve(upper, np.full((3, 34, 3), np.nan), n)


def test_noise_free_solve_recovers_markers_and_reports_status(full):
    syn = mko.synthesize(full, "rom", frames=470, seed=2)  # fast sweeps: 10 frames per coordinate
    calls = []
    res = mko.solve(full, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times, progress=lambda d, t: calls.append((d, t)))
    assert res.q.shape == (470, 47) and res.q_independent.shape == (470, 47)
    assert res.status == ["converged"] * 470
    assert res.iterations.dtype == np.int64 and res.iterations.min() >= 1
    assert np.all(res.reconstruction_rms_m < 1e-5)
    assert calls and calls[-1] == (470, 470)
    m = res.metrics
    assert m["frames"] == 470 and m["status_counts"]["converged"] == 470
    assert set(m["reconstruction_rms_m"]) == {"mean", "sd", "max"}


@pytest.mark.parametrize("method", ["lm", "sqp"])
def test_same_coordinates_as_the_cli(repo, tmp_path, upper, method, cli):
    trc = tmp_path / "thw.trc"
    cli("synth", "models/upperlimb67.json", "--motion", "throw", "--frames", "120", "--noise-mm", "1", "--seed", "4", "-o", str(trc))
    cli_csv = tmp_path / "cli.csv"
    cli("solve", "models/upperlimb67.json", str(trc), "--method", method, "-o", str(cli_csv), "-q")
    t = mko.read_trc(trc)
    res = mko.solve(upper, t.positions, t.marker_names, method, times=t.times)
    assert res.metrics["method"] == method
    cli = np.loadtxt(cli_csv, delimiter=",", skiprows=1)
    np.testing.assert_allclose(res.q, cli[:, 1:], atol=1e-9, rtol=0)
    py_csv = tmp_path / "py.csv"
    res.to_csv(py_csv)
    assert py_csv.read_text().splitlines()[0] == cli_csv.read_text().splitlines()[0]
    mot = tmp_path / "py.mot"
    res.to_mot(mot)
    text = mot.read_text()
    assert "inDegrees=yes" in text and "nRows=120" in text


def test_sqp_holds_limits_exactly(upper):
    syn = mko.synthesize(upper, "throw", frames=60, noise_mm=1.0, seed=3)
    res = mko.solve(upper, syn.trial.positions, syn.trial.marker_names, "sqp")
    q = res.q_independent
    assert np.all((q >= upper.lower) & (q <= upper.upper))
    assert res.metrics["limits_violation_revolute_deg"]["max"] == 0.0
    assert res.metrics["constraint_violation_position_m"]["max"] <= 1e-6


def test_sqp_qp_solvers_agree_and_settings_reach_the_sqp(upper):
    syn = mko.synthesize(upper, "throw", frames=40, noise_mm=1.0, seed=5)
    p, n = syn.trial.positions, syn.trial.marker_names
    fast = mko.solve(upper, p, n, "sqp")
    reference = mko.solve(upper, p, n, "sqp", qp_solver="clarabel-unpolished")
    assert fast.status == reference.status == ["converged"] * 40
    np.testing.assert_allclose(fast.reconstruction_rms_m, reference.reconstruction_rms_m, rtol=1e-5, atol=0)
    # Clarabel's steps polished by the active set: the active set's solution
    polished = mko.solve(upper, p, n, "sqp", qp_solver="clarabel")
    np.testing.assert_allclose(polished.q, fast.q, rtol=0, atol=1e-9)
    # one SQP iteration is not enough from the cold start: the cap must be reported
    capped = mko.solve(upper, p, n, "sqp", max_iterations=1)
    assert "max_iterations" in capped.status


def test_readme_python_example_runs(repo, tmp_path):
    readme = (repo / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert blocks, "README has no python example"
    for code in blocks:
        subprocess.run([sys.executable, "-c", code], cwd=repo, check=True, timeout=300)


def test_stubs_match_the_module():
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "mko._native", "--ignore-missing-stub"], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_to_dataframe_reads_as_the_csv_reads(repo, tmp_path, monkeypatch, cli):
    import pandas as pd

    gait = mko.Model.load(repo / "tests/data/opensim/gait2392/subject01_simbody.osim")
    trial = mko.read_trc(repo / "tests/data/opensim/gait2392/subject01_walk1.trc")
    res = mko.solve(gait, trial.positions[:30], trial.marker_names, times=trial.times[:30])
    table = res.to_dataframe()
    res.to_csv(tmp_path / "walk.csv")
    csv = pd.read_csv(tmp_path / "walk.csv", index_col=0)
    assert list(table.columns) == list(csv.columns) and table.index.name == csv.index.name == "time[s]"
    assert np.allclose(table.to_numpy(), csv.to_numpy(), rtol=1e-12, atol=1e-15)
    assert np.array_equal(table.to_numpy(), res.q)
    # degrees: rotations only (pelvis_tx stays in metres)
    deg = res.to_dataframe(degrees=True)
    k, t = gait.coordinate_names.index("knee_angle_r"), gait.coordinate_names.index("pelvis_tx")
    assert deg.columns[k] == "knee_angle_r[deg]" and deg.columns[t] == "pelvis_tx[m]"
    assert np.allclose(deg.iloc[:, k], np.degrees(res.q[:, k])) and np.array_equal(deg.iloc[:, t], res.q[:, t])
    # the report's columns after the coordinates
    rep = res.to_dataframe(report=True)
    # (a lab's walk) the columns and values of `mko solve --report`'s CSV, after the time
    short = tmp_path / "walk30.trc"
    mko.write_trc(short, trial.marker_names, trial.times[:30], trial.positions[:30], trial.rate)
    cli("solve", str(repo / "tests/data/opensim/gait2392/subject01_simbody.osim"), str(short),
        "--report", str(tmp_path / "r.csv"), "-q")
    csv_report = pd.read_csv(tmp_path / "r.csv", keep_default_na=False)
    assert list(rep.columns[gait.n_coordinates:]) == list(csv_report.columns[1:])
    # (the time's unit named, as the coordinates' CSV and the frame's index name it)
    assert csv_report.columns[0] == rep.index.name == "time[s]"
    for c in csv_report.columns[1:]:
        if c in ("status", "dropped", "unobserved", "second_start"):
            assert [str(x).lower() for x in rep[c]] == [str(x).lower() for x in csv_report[c]], c
        elif c != "solve_seconds":
            assert np.allclose(rep[c].astype(float), csv_report[c].astype(float), rtol=1e-12, atol=0), c
    assert list(rep["status"]) == res.status and np.array_equal(rep["reconstruction_rms_m"], res.reconstruction_rms_m)
    # without pandas, the message names the extra
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"mko\[pandas\]"):
        res.to_dataframe()


def test_a_gap_names_the_coordinates_it_leaves_undetermined(full):
    syn = mko.synthesize(full, "rom", frames=30, noise_mm=0.5, seed=3)
    pos, names = syn.trial.positions.copy(), syn.trial.marker_names
    for k in ("RWRA", "RWRB", "RCAR"):
        pos[10:20, names.index(k)] = np.nan
    res = mko.solve(full, pos, names, times=syn.trial.times)
    hand = ["RForearm", "RWrist_J1", "RHand"]
    assert res.unobserved == [hand if 10 <= f < 20 else [] for f in range(30)]
    assert res.metrics["frames_with_unobserved_coordinates"] == 10
    tracker = mko.Tracker(full, names)
    for f in range(30):
        assert tracker.step(pos[f], time=syn.trial.times[f]).unobserved == res.unobserved[f]
