"""OpenSim interoperability from Python, on the shared real data (../shared/data)."""

import numpy as np
import pytest

import mko


@pytest.fixture(scope="module")
def gait(repo):
    return repo.parent / "shared" / "data" / "opensim" / "gait2392"


def _read_mot(path):
    lines = path.read_text().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
    names = [n.strip() for n in lines[end + 1].split("\t")]
    data = np.array([[float(x) for x in l.split()] for l in lines[end + 2:] if l.strip()])
    return names, data


def test_walking_with_the_setup_matches_opensim(gait, tmp_path):
    model = mko.Model.load(gait / "subject01_simbody.osim")
    assert (model.n_coordinates, model.n_markers) == (23, 39)
    t = mko.read_trc(gait / "subject01_walk1.trc")
    res = mko.solve(model, t.positions, t.marker_names, "lm", times=t.times, setup=gait / "subject01_Setup_IK.xml")
    assert len(res.times) == 121 and res.times[0] == pytest.approx(0.5) and res.times[-1] == pytest.approx(2.5)
    assert set(res.status) == {"converged"}
    assert res.metrics["reconstruction_rms_m"]["mean"] < 0.0222
    out = tmp_path / "walk.mot"
    res.to_mot(out)
    names, mine = _read_mot(out)
    rnames, ref = _read_mot(gait / "subject01_walk1_ik.mot")
    rows = [int(np.argmin(np.abs(ref[:, 0] - tt))) for tt in mine[:, 0]]
    for j, n in enumerate(names[1:], 1):
        d = np.abs(mine[:, j] - ref[rows, rnames.index(n)]).max()
        limit = 0.5e-3 if n in ("pelvis_tx", "pelvis_ty", "pelvis_tz") else 0.2
        assert d <= limit, (n, d)


def test_mot_loads_in_opensim(gait, tmp_path):
    osim = pytest.importorskip("opensim")
    model = mko.Model.load(gait / "subject01_simbody.osim")
    syn = mko.synthesize(model, "throw", frames=20, seed=1)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
    out = tmp_path / "x.mot"
    res.to_mot(out)
    table = osim.TimeSeriesTable(str(out))
    assert table.getNumRows() == 20
    assert list(table.getColumnLabels()) == model.coordinate_names


def test_c3d_capture(repo):
    t = mko.read_c3d(repo.parent / "shared" / "data" / "c3d" / "sidestep_ChgtDirection04.c3d", lab_rotation=["x:-90"])
    assert t.positions.shape[:1] == (203,) and t.rate == 200.0
    # after x:-90 the vertical is Y: a standing person spans about 1.5 m in Y
    y = t.positions[:, :, 1]
    assert 1.0 < np.nanmax(y) - np.nanmin(y) < 2.5
    with pytest.raises(mko.SettingsError, match="lab-rotation"):
        mko.read_c3d(repo.parent / "shared" / "data" / "c3d" / "walking_Marche.c3d", lab_rotation=["w:10"])
