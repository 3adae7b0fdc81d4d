"""Many trials: mko.solve_many on one machine and mko.dask.solve_trials on a LocalCluster of two
worker processes give what single solves give; a broken trial is reported in its dict, not
raised, and does not stop the others; bad batches are refused before any work."""

import csv
import sys

import numpy as np
import pytest

import mko
import mko.dask

FRAMES = 40


@pytest.fixture(scope="module")
def trials(tmp_path_factory, upper):
    """Three short synthetic trials (TRC) and a truncated one."""
    d = tmp_path_factory.mktemp("trials")
    good = []
    for k in range(3):
        t = mko.synthesize(upper, "throw", frames=FRAMES, noise_mm=1.0, seed=k).trial
        p = d / f"throw{k}.trc"
        mko.write_trc(p, t.marker_names, t.times, t.positions, 100.0)
        good.append(p)
    text = good[0].read_text()
    broken = d / "broken.trc"
    broken.write_text(text[: len(text) // 2 - 7])
    return good, broken


def alone(model, path):
    t = mko.read_trc(path)
    return mko.solve(model, t.positions, t.marker_names, times=t.times)


def summary(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_solve_many_equals_single_solves_and_reports_a_broken_trial(upper, trials, tmp_path):
    good, broken = trials
    done = []
    rows = mko.solve_many(
        upper, [*good, broken], threads=2, output_dir=tmp_path, progress=lambda d, t: done.append((d, t))
    )
    assert [r["status"] for r in rows] == ["ok", "ok", "ok", "error"]
    for p, r in zip(good, rows):
        assert r["trial"] == str(p) and r["frames"] == FRAMES == r["converged"] and r["error"] is None
        np.testing.assert_allclose(r["result"].q, alone(upper, p).q, rtol=0, atol=1e-12)
        assert r["output"] == str(tmp_path / f"{p.stem}.csv") and (tmp_path / f"{p.stem}.metrics.json").exists()
        assert 0 < r["reconstruction_rms_m_mean"] < 2e-3
    bad = rows[3]
    assert "broken.trc" in bad["error"] and bad["result"] is None and bad["output"] is None
    assert not (tmp_path / "broken.csv").exists()
    rows_csv = summary(tmp_path / "batch-summary.csv")
    assert [r["status"] for r in rows_csv] == ["ok", "ok", "ok", "error"]
    assert rows_csv[0]["frames"] == str(FRAMES) and rows_csv[3]["error"] == bad["error"]
    assert done[-1] == (4, 4)


def test_solve_many_in_memory_and_bad_batches(upper, trials, tmp_path):
    good, _ = trials
    rows = mko.solve_many(upper, good[:2], "sqp", results=True)
    assert [r["output"] for r in rows] == [None, None] and rows[1]["result"].q.shape == (FRAMES, 67)
    assert list(tmp_path.iterdir()) == []
    twin = tmp_path / "twin"
    twin.mkdir()
    (twin / "throw0.trc").write_text(good[0].read_text())
    with pytest.raises(mko.SettingsError, match="same file stem"):
        mko.solve_many(upper, [good[0], twin / "throw0.trc"], output_dir=tmp_path / "out")
    with pytest.raises(mko.SettingsError, match="csv, mot or sto"):
        mko.solve_many(upper, good, output_dir=tmp_path / "out", format="xlsx")
    assert not (tmp_path / "out" / "throw0.csv").exists()


def test_mko_dask_names_its_extra_when_distributed_is_missing(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"pip install mko\[dask\]"):
        mko.dask._distributed()


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two worker processes (one thread each), shut down at the end."""
    # scripts/test-all.sh installs dask[distributed]: its absence is a failure, not a skip
    import distributed
    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None, silence_logs=40
    )
    client = distributed.Client(cluster, timeout=60)
    yield client
    client.close(timeout=30)
    cluster.close(timeout=30)


def test_dask_equals_single_solves_and_mko_batch_naming(repo, upper, trials, client, tmp_path):
    good, broken = trials
    model = repo / "models/upperlimb67.json"
    rows = mko.dask.solve_trials(client, model, [*good, broken], tmp_path / "dask", timeout=300)
    assert [r["status"] for r in rows] == ["ok", "ok", "ok", "error"]
    assert rows[0]["trial"] == str(good[0]) and "result" not in rows[0]
    local = mko.solve_many(upper, [*good, broken], output_dir=tmp_path / "local")
    for p, r in zip(good, rows):
        out = tmp_path / "dask" / f"{p.stem}.csv"
        assert r["output"] == str(out)
        # the same file as one machine's batch, and as a single solve's
        assert out.read_text() == (tmp_path / "local" / f"{p.stem}.csv").read_text()
        solved = alone(upper, p)
        solved.to_csv(tmp_path / f"{p.stem}-alone.csv")
        assert out.read_text() == (tmp_path / f"{p.stem}-alone.csv").read_text()
    assert "broken.trc" in rows[3]["error"] and not (tmp_path / "dask" / "broken.csv").exists()
    header = (tmp_path / "local" / "batch-summary.csv").read_text().splitlines()[0]
    assert (tmp_path / "dask" / "batch-summary.csv").read_text().splitlines()[0] == header
    assert [r["status"] for r in summary(tmp_path / "dask" / "batch-summary.csv")] == ["ok", "ok", "ok", "error"]
    with pytest.raises(TypeError, match="path"):
        mko.dask.solve_trials(client, upper, good, tmp_path / "x", timeout=60)
    with pytest.raises(mko.SettingsError, match="csv, mot or sto"):
        mko.dask.solve_trials(client, model, good, tmp_path / "x", format="xlsx", timeout=60)
    # one path for the list, a bad setting, an unknown keyword: refused on the client
    with pytest.raises(TypeError, match="list of trial files"):
        mko.dask.solve_trials(client, model, str(good[0]), tmp_path / "x", timeout=60)
    with pytest.raises(mko.SettingsError, match="gamma"):
        mko.dask.solve_trials(client, model, good, tmp_path / "x", gamma=-1.0, timeout=60)
    with pytest.raises(TypeError):
        mko.dask.solve_trials(client, model, good, tmp_path / "x", no_such_setting=1, timeout=60)
    # trials not finished within the timeout are error rows, the summary is still written
    rows = mko.dask.solve_trials(client, model, good, tmp_path / "late", timeout=1e-3)
    assert all(r["status"] == "ok" or "timeout" in r["error"] for r in rows), rows
    assert any("timeout" in r["error"] for r in rows), "1 ms is too short for any trial"
    assert len(summary(tmp_path / "late" / "batch-summary.csv")) == len(good)


def test_lab_rotation_reaches_every_python_route_as_the_cli_flag(repo, full, cli, tmp_path):
    # (a user's walk) solve_many had no lab_rotation: a Z-up capture's root came out 90 degrees
    # off from `mko batch --lab-rotation x:-90`'s; read_trc had none either
    c3d = repo / "tests/data/c3d/walking_Marche.c3d"
    cli("batch", "models/fullbody47.json", str(c3d), "--lab-rotation", "x:-90", "--output-dir", str(tmp_path / "cli"))
    with open(tmp_path / "cli" / "walking_Marche.csv", newline="") as f:
        by_cli = np.array([[float(v) for v in row[1:]] for row in list(csv.reader(f))[1:]])
    row = mko.solve_many(full, [c3d], lab_rotation="x:-90")[0]
    np.testing.assert_allclose(row["result"].q, by_cli, rtol=0, atol=1e-12)
    t = mko.read_c3d(c3d, lab_rotation="x:-90")
    as_list = mko.solve(full, t.positions, t.marker_names, times=t.times)
    np.testing.assert_allclose(as_list.q, by_cli, rtol=0, atol=1e-12)
    raw = mko.read_c3d(c3d)
    rotated = mko.solve(full, raw.positions, raw.marker_names, times=raw.times, lab_rotation=["x:-90"])
    np.testing.assert_allclose(rotated.q, by_cli, rtol=0, atol=1e-12)
    # read_trc takes it too, and one str may hold several, as the flag does
    trc = tmp_path / "walk.trc"
    mko.write_trc(trc, raw.marker_names, raw.times, raw.positions, raw.rate)
    twice = mko.read_trc(trc, lab_rotation="x:-45, x:-45")
    np.testing.assert_allclose(twice.positions, t.positions, rtol=0, atol=1e-9, equal_nan=True)
    tracker = mko.Tracker(full, raw.marker_names, lab_rotation="x:-90")
    np.testing.assert_allclose(tracker.step(raw.positions[0], time=raw.times[0]).q, by_cli[0], rtol=0, atol=1e-12)
    # a plain str where a list of paths is due, a number for the rotation: TypeErrors naming them
    with pytest.raises(TypeError, match=r"trials: expected a list of paths, got one str \(for a single trial: \[path\]\)"):
        mko.solve_many(full, str(c3d))
    with pytest.raises(TypeError, match="lab_rotation: expected a str"):
        mko.read_trc(trc, lab_rotation=90)
    with pytest.raises(mko.SettingsError, match="lab_rotation"):
        mko.solve_many(full, [c3d], lab_rotation="x")
