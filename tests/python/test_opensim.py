"""OpenSim interoperability from Python, on the vendored real data (tests/data)."""

import numpy as np
import pytest

import mko


@pytest.fixture(scope="module")
def gait(repo):
    return repo / "tests" / "data" / "opensim" / "gait2392"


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
    import opensim as osim
    model = mko.Model.load(gait / "subject01_simbody.osim")
    syn = mko.synthesize(model, "throw", frames=20, seed=1)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
    out = tmp_path / "x.mot"
    res.to_mot(out)
    table = osim.TimeSeriesTable(str(out))
    assert table.getNumRows() == 20
    assert list(table.getColumnLabels()) == model.coordinate_names


def test_c3d_capture(repo):
    t = mko.read_c3d(repo / "tests" / "data" / "c3d" / "sidestep_ChgtDirection04.c3d", lab_rotation=["x:-90"])
    assert t.positions.shape[:1] == (203,) and t.rate == 200.0
    # after x:-90 the vertical is Y: a standing person spans about 1.5 m in Y
    y = t.positions[:, :, 1]
    assert 1.0 < np.nanmax(y) - np.nanmin(y) < 2.5
    with pytest.raises(mko.SettingsError, match="lab_rotation"):
        mko.read_c3d(repo / "tests" / "data" / "c3d" / "walking_Marche.c3d", lab_rotation=["w:10"])


def _osim_model(tmp_path, build):
    import opensim as osim
    m = osim.Model()
    m.setName("t")
    build(osim, m)
    m.finalizeConnections()
    path = tmp_path / "t.osim"
    m.printToXML(str(path))
    return osim, m, path


def test_every_joint_type_matches_opensim(tmp_path):
    def build(osim, m):
        prev = m.getGround()
        kinds = [osim.PinJoint, osim.SliderJoint, osim.UniversalJoint, osim.GimbalJoint, osim.BallJoint, osim.FreeJoint, osim.WeldJoint]
        for i, J in enumerate(kinds):
            b = osim.Body(f"b{i}", 1.0, osim.Vec3(0), osim.Inertia(0.1, 0.1, 0.1))
            m.addBody(b)
            m.addJoint(J(f"j{i}", prev, osim.Vec3(0.1, 0.2 + i * 0.01, -0.05), osim.Vec3(0.3, -0.2, 0.1 * i), b, osim.Vec3(0.02, -0.03, 0.04), osim.Vec3(-0.1, 0.25, 0.05)))
            for k in range(3):
                m.addMarker(osim.Marker(f"m{i}_{k}", b, osim.Vec3(0.1 * (k == 0), 0.1 * (k == 1) + 0.05, 0.1 * (k == 2))))
            prev = b

    osim, m, path = _osim_model(tmp_path, build)
    state = m.initSystem()
    mm = mko.Model.load(path)
    assert mm.n_independent == 16
    rng = np.random.default_rng(1)
    cs, ms = m.getCoordinateSet(), m.getMarkerSet()
    for _ in range(10):
        q = rng.uniform(-0.8, 0.8, mm.n_independent)
        for k, n in enumerate(mm.independent_names):
            cs.get(n).setValue(state, q[k], False)
        m.realizePosition(state)
        x = mm.forward_kinematics(q)
        for i in range(ms.getSize()):
            p = ms.get(i).getLocationInGround(state)
            np.testing.assert_allclose([p.get(0), p.get(1), p.get(2)], x[mm.marker_names.index(ms.get(i).getName())], atol=1e-12)


def test_point_and_weld_constraints_close_like_opensim(tmp_path):
    def build(osim, m):
        g = m.getGround()
        inert = osim.Inertia(0.1, 0.1, 0.1)
        a, b, c = (osim.Body(n, 1.0, osim.Vec3(0), inert) for n in ("a", "b", "c"))
        for body in (a, b, c):
            m.addBody(body)
        # a four-bar: ground-a-b and ground-c, closed by a point constraint between b and c
        m.addJoint(osim.PinJoint("ja", g, osim.Vec3(0), osim.Vec3(0), a, osim.Vec3(0), osim.Vec3(0)))
        m.addJoint(osim.PinJoint("jb", a, osim.Vec3(0.5, 0, 0), osim.Vec3(0), b, osim.Vec3(0), osim.Vec3(0)))
        m.addJoint(osim.PinJoint("jc", g, osim.Vec3(0.6, 0, 0), osim.Vec3(0), c, osim.Vec3(0), osim.Vec3(0)))
        m.addConstraint(osim.PointConstraint(b, osim.Vec3(0.4, 0, 0), c, osim.Vec3(0.45, 0, 0)))
        # a free body welded to a gimbal body
        d, e = osim.Body("d", 1.0, osim.Vec3(0), inert), osim.Body("e", 1.0, osim.Vec3(0), inert)
        m.addBody(d)
        m.addBody(e)
        m.addJoint(osim.FreeJoint("jd", g, osim.Vec3(0), osim.Vec3(0), d, osim.Vec3(0), osim.Vec3(0)))
        m.addJoint(osim.GimbalJoint("je", g, osim.Vec3(0, 1, 0), osim.Vec3(0), e, osim.Vec3(0), osim.Vec3(0)))
        m.addConstraint(osim.WeldConstraint("weld", d, osim.Transform(osim.Vec3(0.1, 0.2, 0.3)), e, osim.Transform(osim.Vec3(-0.2, 0.1, 0.0))))
        for body in ("a", "b", "c", "d", "e"):
            m.addMarker(osim.Marker(f"m_{body}", m.getBodySet().get(body), osim.Vec3(0.1, 0.05, 0.02)))

    osim, m, path = _osim_model(tmp_path, build)
    mm = mko.Model.load(path)
    assert mm.n_loops == 2 and mm.n_loop_equations == 3 + 6
    # OpenSim assembles a configuration that meets its constraints; mko sees it closed
    # start near the closed branch: OpenSim's weld equations are also met by 180-degree flips
    # (the six-equation form's unit diagonal rejects them), so a far start can end flipped
    cs = m.getCoordinateSet()
    start = {"ja": [0.35], "jb": [0.3], "jc": [1.1], "jd": [0.2, 0.1, -0.1, -0.28, 0.92, -0.31], "je": [0.25, 0.05, -0.12]}
    for n in mm.independent_names:
        joint, k = n.split("_coord_")
        cs.get(n).setDefaultValue(start[joint][int(k)])
    state = m.initSystem()
    m.assemble(state)
    q = np.array([cs.get(n).getValue(state) for n in mm.independent_names])
    assert np.abs(mm.loop_residual(q)).max() < 1e-7
    # mko assembles from elsewhere; OpenSim's constraint points then coincide
    qa = mm.assemble(q + 0.2)
    assert np.abs(mm.loop_residual(qa)).max() < 1e-10
    for k, n in enumerate(mm.independent_names):
        cs.get(n).setValue(state, qa[k], False)
    m.realizePosition(state)
    bs = m.getBodySet()
    p1 = bs.get("b").findStationLocationInGround(state, osim.Vec3(0.4, 0, 0))
    p2 = bs.get("c").findStationLocationInGround(state, osim.Vec3(0.45, 0, 0))
    assert max(abs(p1.get(i) - p2.get(i)) for i in range(3)) < 1e-9
