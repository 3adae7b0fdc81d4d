"""The OpenSim elements of the models people use (issue 12), with OpenSim 4.6 as the oracle:
constant functions of no coordinate, transform axes of several coordinates, OpenSim 3
documents, coordinate couplers. Each model is built here with OpenSim's API; mko's forward
kinematics must equal OpenSim's at random coordinates (1e-9 m), and mko's IK must end where
OpenSim's InverseKinematicsTool does."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import opensim as osim
import pytest

import mko

osim.Logger.setLevelString("error")
osim.Logger.removeFileSink()  # no opensim.log in the working directory

V = osim.Vec3
INERTIA = osim.Inertia(0.1, 0.1, 0.1)


def owned(obj):
    """Hands a SWIG object to the OpenSim object that adopts it (no double free)."""
    obj.thisown = False
    return obj


def scale_factor(coupler, value=None):
    """A CoordinateCouplerConstraint's scale_factor (no accessor in the Python API)."""
    if value is not None:
        osim.PropertyHelper.setValueDouble(value, coupler.updPropertyByName("scale_factor"))
    return osim.PropertyHelper.getValueDouble(coupler.getPropertyByName("scale_factor"))


def linear(slope=1.0, intercept=0.0):
    return osim.LinearFunction(slope, intercept)


def spline(xs, ys):
    s = osim.SimmSpline()
    for x, y in zip(xs, ys):
        s.addPoint(x, y)
    return s


def custom_joint(name, parent, child, axes, loc_p=V(0), ori_p=V(0), loc_c=V(0), ori_c=V(0)):
    """A CustomJoint; `axes` maps rotation1..translation3 to (coordinate names, axis, function)."""
    st = osim.SpatialTransform()
    order = ["rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"]
    # unused axes still must not be collinear: complete each triple from x, y, z
    unit = [np.eye(3)[i] for i in range(3)]
    default_axes = []
    for group in (order[:3], order[3:]):
        used = [np.array([axes[n][1].get(i) for i in range(3)]) for n in group if n in axes]
        for n in group:
            if n in axes:
                default_axes.append(None)
                continue
            pick = next(u for u in unit if all(np.linalg.norm(np.cross(u, w)) > 0.1 * np.linalg.norm(w) for w in used))
            used.append(pick)
            default_axes.append(V(*pick))
    for k, n in enumerate(order):
        t = st.updTransformAxis(k)
        coords, axis, function = axes.get(n, ([], default_axes[k], None))
        for c in coords:
            t.append_coordinates(c)
        t.setAxis(axis)
        if function is not None:
            t.set_function(function)
    return osim.CustomJoint(name, parent, loc_p, ori_p, child, loc_c, ori_c, st)


def write(model, path):
    model.finalizeConnections()
    model.printToXML(str(path))
    return path


def fk_agree(osim_model, mko_model, count=10, spread=1.0, seed=1, tolerance=1e-9):
    """mko's markers equal OpenSim's at random values of mko's independent coordinates; OpenSim's
    coupled coordinates get OpenSim's own coupler functions of them."""
    state = osim_model.initSystem()
    cs, ms = osim_model.getCoordinateSet(), osim_model.getMarkerSet()
    couplers = []
    constraints = osim_model.getConstraintSet()
    for i in range(constraints.getSize()):
        c = osim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
        if c is not None:
            names = [c.getIndependentCoordinateNames().get(k) for k in range(c.getIndependentCoordinateNames().getSize())]
            couplers.append((c.getDependentCoordinateName(), names, c.getFunction(), scale_factor(c)))
    lower, upper = mko_model.lower, mko_model.upper
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(count):
        q = np.clip(rng.uniform(-spread, spread, mko_model.n_independent), lower, upper)
        for k, n in enumerate(mko_model.independent_names):
            cs.get(n).setValue(state, float(q[k]), False)
        for dep, names, f, scale in couplers:
            x = osim.Vector([cs.get(n).getValue(state) for n in names])
            cs.get(dep).setValue(state, scale * f.calcValue(x), False)
        osim_model.realizePosition(state)
        x = mko_model.forward_kinematics(q)
        for i in range(ms.getSize()):
            name = ms.get(i).getName()
            if name not in mko_model.marker_names:
                continue
            p = ms.get(i).getLocationInGround(state)
            d = np.abs(np.array([p.get(0), p.get(1), p.get(2)]) - x[mko_model.marker_names.index(name)]).max()
            worst = max(worst, d)
    assert worst <= tolerance, worst
    return worst


def add_markers(m, body, count=3, scale=0.1):
    for k in range(count):
        off = [0.0, 0.0, 0.0]
        off[k % 3] = scale
        m.addMarker(osim.Marker(f"{body.getName()}_m{k}", body, V(off[0] + 0.01 * k, off[1] + 0.02, off[2] - 0.015)))


def test_constant_functions_of_no_coordinate_match_opensim(tmp_path):
    """Gait10dof18musc's and Rajagopal's axes: a MultiplierFunction of a Constant, with no
    coordinate. A LinearFunction of no coordinate is what OpenSim makes of it: its slope."""
    m = osim.Model()
    a = osim.Body("a", 1.0, V(0), INERTIA)
    b = osim.Body("b", 1.0, V(0), INERTIA)
    m.addBody(a)
    m.addBody(b)
    m.addJoint(custom_joint("ja", m.getGround(), a, {
        "rotation1": (["qa"], V(0, 0, 1), linear()),
        "rotation2": ([], V(1, 0, 0), osim.MultiplierFunction(owned(osim.Constant(0.15)), 2.0)),
        "translation1": ([], V(1, 0, 0), osim.MultiplierFunction(owned(osim.Constant(0.02)), 1.5)),
        "translation2": ([], V(0, 1, 0), linear(0.7, 0.3)),
        "translation3": ([], V(0, 0, 1), osim.MultiplierFunction(owned(osim.Constant(0.0)), 3.0)),
    }, loc_p=V(0.1, 0.2, 0.05), ori_p=V(0.2, -0.1, 0.3)))
    m.addJoint(custom_joint("jb", a, b, {
        "rotation1": (["qb"], V(0.3, 0.2, 0.9), osim.MultiplierFunction(owned(linear(1.0, 0.0)), 0.8)),
        "translation1": ([], V(1, 0, 0), osim.Constant(-0.04)),
        "translation2": (["qb"], V(0, 1, 0), spline([-2, -1, 0, 1, 2], [0.01, 0.02, 0.0, -0.03, 0.05])),
    }, loc_p=V(0, -0.3, 0), loc_c=V(0.01, 0.02, 0.03), ori_c=V(0.1, 0.2, 0.3)))
    for body in (a, b):
        add_markers(m, body)
    path = write(m, tmp_path / "constants.osim")
    mm = mko.Model.load(path)
    assert mm.independent_names == ["qa", "qb"]
    fk_agree(m, mm, spread=2.0)


def test_transform_axes_of_several_coordinates_match_opensim(tmp_path):
    """TransformAxes whose function takes two or three coordinates: OpenSim's
    MultivariatePolynomialFunction and ExpressionBasedFunction (under a multiplier)."""
    m = osim.Model()
    a = osim.Body("a", 1.0, V(0), INERTIA)
    m.addBody(a)
    poly = osim.MultivariatePolynomialFunction(osim.Vector([0.01 * (k + 1) * (-1) ** k for k in range(10)]), 2, 3)
    poly3 = osim.MultivariatePolynomialFunction(osim.Vector([0.02, -0.05, 0.03, 0.04, 0.01, -0.02, 0.06, 0.0, 0.01, -0.03]), 3, 2)
    expr = owned(osim.ExpressionBasedFunction("0.1*sin(x)*y-0.05*y^2+0.02*cos(x-2*y)", osim.StdVectorString(["x", "y"])))
    m.addJoint(custom_joint("ja", m.getGround(), a, {
        "rotation1": (["q1"], V(0, 0, 1), linear()),
        "rotation2": (["q2"], V(1, 0, 0), linear()),
        "rotation3": (["q2", "q1"], V(0, 1, 0), osim.MultiplierFunction(expr, 1.5)),
        "translation1": (["q1", "q2"], V(1, 0, 0), poly),
        "translation2": (["q3"], V(0, 1, 0), linear()),
        "translation3": (["q2", "q3", "q1"], V(0, 0, 1), poly3),
    }, loc_p=V(0.05, 0.1, 0), ori_c=V(0.3, 0.0, -0.2)))
    add_markers(m, a, 4)
    path = write(m, tmp_path / "several.osim")
    mm = mko.Model.load(path)
    assert mm.independent_names == ["q1", "q2", "q3"]
    fk_agree(m, mm, spread=1.5)


# ---- OpenSim 3 documents, written by this test from OpenSim 4 files

def _text(e, tag, default=""):
    c = e.find(tag)
    return (c.text or "").strip() if c is not None else default


def _frame(joint, name):
    """Body name and (translation, orientation) of a joint's offset frame `name`."""
    for f in joint.iter("PhysicalOffsetFrame"):
        if f.get("name") == name:
            body = _text(f, "socket_parent").rsplit("/", 1)[-1]
            return body, _text(f, "translation", "0 0 0"), _text(f, "orientation", "0 0 0")
    return name.rsplit("/", 1)[-1], "0 0 0", "0 0 0"


def to_opensim3(src, dst):
    """Rewrites an OpenSim 4 model file (joints with offset frames on both sides) in OpenSim 3's
    layout: ground in the BodySet, each joint inside its child body with parent_body,
    location_in_parent, orientation_in_parent, location, orientation and a CoordinateSet;
    markers and constraints naming bodies; functions wrapped in <function> elements."""
    tree = ET.parse(src)
    root = tree.getroot()
    root.set("Version", "30000")
    model = root.find("Model")
    bodyset = model.find("BodySet/objects")
    bodies = {b.get("name"): b for b in bodyset}
    ground = ET.Element("Body", name="ground")
    ET.SubElement(ground, "Joint")
    bodyset.insert(0, ground)
    model.remove(model.find("Ground"))
    for j in list(model.find("JointSet/objects")):
        pbody, ploc, pori = _frame(j, _text(j, "socket_parent_frame"))
        cbody, cloc, cori = _frame(j, _text(j, "socket_child_frame"))
        old = ET.Element(j.tag, name=j.get("name"))
        for tag, value in [("parent_body", pbody), ("location_in_parent", ploc), ("orientation_in_parent", pori), ("location", cloc), ("orientation", cori)]:
            ET.SubElement(old, tag).text = value
        cset = ET.SubElement(ET.SubElement(old, "CoordinateSet"), "objects")
        for c in j.findall("coordinates/Coordinate"):
            cset.append(c)
        st = j.find("SpatialTransform")
        if st is not None:
            for ta in st.findall("TransformAxis"):
                f = next((c for c in ta if c.get("name") == "function"), None)
                if f is not None:
                    ta.remove(f)
                    del f.attrib["name"]
                    ET.SubElement(ta, "function").append(f)
            old.append(st)
        ET.SubElement(bodies[cbody], "Joint").append(old)
    model.remove(model.find("JointSet"))
    for mk in model.findall("MarkerSet/objects/Marker"):
        s = mk.find("socket_parent_frame")
        mk.remove(s)
        ET.SubElement(mk, "body").text = s.text.rsplit("/", 1)[-1]
    for c in model.findall("ConstraintSet/objects/*"):
        e = c.find("isEnforced")
        if e is not None:
            e.tag, e.text = "isDisabled", "false" if e.text.strip() == "true" else "true"
        if c.tag == "CoordinateCouplerConstraint":
            f = c.find("coupled_coordinates_function")
            if f is None:
                f = next(x for x in c if x.get("name") == "coupled_coordinates_function")
                c.remove(f)
                del f.attrib["name"]
                ET.SubElement(c, "coupled_coordinates_function").append(f)
        if c.tag == "WeldConstraint":
            for k in (1, 2):
                body, loc, ori = _frame(c, _text(c, f"socket_frame{k}"))
                c.remove(c.find(f"socket_frame{k}"))
                ET.SubElement(c, f"body_{k}").text = body
                ET.SubElement(c, f"location_body_{k}").text = loc
                ET.SubElement(c, f"orientation_body_{k}").text = ori
            fr = c.find("frames")
            if fr is not None:
                c.remove(fr)
        if c.tag == "PointConstraint":
            for k in (1, 2):
                s = c.find(f"socket_body_{k}")
                c.remove(s)
                ET.SubElement(c, f"body_{k}").text = s.text.rsplit("/", 1)[-1]
    tree.write(dst)
    return dst


def test_opensim3_documents_read_like_opensim(tmp_path):
    """Every joint type, offset frames with more than 6 significant digits (OpenSim's upgrade
    keeps 6), a spline knee, a scaled coupler, weld and point constraints: written as OpenSim 4,
    rewritten as OpenSim 3 here, read by OpenSim (which upgrades it) and by mko."""
    m = osim.Model()
    g = m.getGround()
    prev = g
    kinds = [osim.PinJoint, osim.SliderJoint, osim.UniversalJoint, osim.GimbalJoint, osim.BallJoint, osim.WeldJoint]
    for i, J in enumerate(kinds):
        b = osim.Body(f"b{i}", 1.0, V(0), INERTIA)
        m.addBody(b)
        m.addJoint(J(f"j{i}", prev, V(0.1234567, 0.2 + i * 0.0123457, -0.0512345), V(0.3123457, -0.2, 0.1 * i + 0.0312345),
                     b, V(0.0212345, -0.0312345, 0.04), V(-0.1123457, 0.25, 0.05)))
        add_markers(m, b)
        prev = b
    knee = osim.Body("shank", 1.0, V(0), INERTIA)
    pat = osim.Body("patella", 1.0, V(0), INERTIA)
    free = osim.Body("free", 1.0, V(0), INERTIA)
    for b in (knee, pat, free):
        m.addBody(b)
    m.addJoint(custom_joint("knee", prev, knee, {
        "rotation3": (["knee_angle"], V(0, 0, 1), linear()),
        "translation1": (["knee_angle"], V(1, 0, 0), spline([-2, -1.2, -0.5, 0, 0.3], [-0.004, 0.002, 0.005, -0.001, -0.003])),
        "translation2": (["knee_angle"], V(0, 1, 0), osim.MultiplierFunction(owned(spline([-2, -1, 0, 0.3], [-0.42, -0.40, -0.395, -0.396])), 1.1)),
    }, loc_p=V(0, -0.1234567, 0), ori_c=V(0.0123457, 0, 0)))
    m.addJoint(custom_joint("patellofemoral", knee, pat, {
        "rotation1": (["pat_angle"], V(0, 0, 1), linear()),
        "translation1": (["pat_tx"], V(1, 0, 0), linear()),
        "translation3": ([], V(0, 0, 1), osim.MultiplierFunction(owned(osim.Constant(0.0024)), 1.0)),
    }, loc_p=V(0.05, 0.01, 0)))
    m.addJoint(osim.FreeJoint("jf", g, V(0.5, 0.5, 0), V(0), free, V(0), V(0)))
    for b in (knee, pat, free):
        add_markers(m, b)
    cc = osim.CoordinateCouplerConstraint()
    cc.setName("pat_angle_coupler")
    cc.setIndependentCoordinateNames(osim.ArrayStr("knee_angle", 1))
    cc.setDependentCoordinateName("pat_angle")
    cc.setFunction(owned(spline([-2, -1, -0.3, 0, 0.3], [0.3, 0.28, 0.1, -0.03, -0.2])))
    scale_factor(cc, 1.3)
    m.addConstraint(cc)
    cc2 = osim.CoordinateCouplerConstraint()
    cc2.setName("pat_tx_coupler")
    cc2.setIndependentCoordinateNames(osim.ArrayStr("knee_angle", 1))
    cc2.setDependentCoordinateName("pat_tx")
    cc2.setFunction(owned(linear(0.01, 0.05)))
    m.addConstraint(cc2)
    m.addConstraint(osim.WeldConstraint("weld", free, osim.Transform(V(0.1, 0.2, 0.3)), prev, osim.Transform(V(-0.2, 0.1, 0.0))))
    m.addConstraint(osim.PointConstraint(knee, V(0.4, 0, 0), free, V(0.45, 0, 0)))
    v4 = write(m, tmp_path / "v4.osim")
    v3 = to_opensim3(v4, tmp_path / "v3.osim")
    old = osim.Model(str(v3))  # OpenSim upgrades the old layout on load
    mm = mko.Model.load(v3)
    assert mm.n_independent == 1 + 1 + 2 + 3 + 3 + 1 + 6 and mm.n_loops == 2
    assert mm.n_coordinates == mm.n_independent + 2
    # OpenSim's own upgrade moves the offsets (6 digits): mko follows it, not the old text
    fk_agree(old, mm, spread=0.8)
    # and the OpenSim 4 file of the same model agrees with its OpenSim 3 rewrite to the rounding
    worst = fk_agree(osim.Model(str(v4)), mm, spread=0.8, tolerance=1e-5)
    assert worst > 1e-8


@pytest.mark.parametrize("name", ["gait2392/subject01_simbody_v3.osim", "arm26/arm26_v3.osim"])
def test_distributed_opensim3_models_read_like_opensim(repo, name):
    path = repo / "tests" / "data" / "opensim" / name
    fk_agree(osim.Model(str(path)), mko.Model.load(path), count=20, spread=1.0)


# ---- a coupler like Leg39's, solved by both tools

def _coupled_leg():
    """A planar leg: pelvis (two translations, a tilt), hip, a knee whose tibia translations and
    patella follow the knee angle through SimmSplines (CoordinateCouplerConstraints, one scaled)."""
    m = osim.Model()
    g = m.getGround()
    pelvis, femur, tibia, patella = (osim.Body(n, 1.0, V(0), INERTIA) for n in ("pelvis", "femur", "tibia", "patella"))
    for b in (pelvis, femur, tibia, patella):
        m.addBody(b)
    m.addJoint(custom_joint("ground_pelvis", g, pelvis, {
        "rotation1": (["pelvis_tilt"], V(0, 0, 1), linear()),
        "translation1": (["pelvis_tx"], V(1, 0, 0), linear()),
        "translation2": (["pelvis_ty"], V(0, 1, 0), linear()),
    }))
    m.addJoint(osim.PinJoint("hip", pelvis, V(-0.07, -0.07, 0.08), V(0), femur, V(0), V(0)))
    m.addJoint(custom_joint("knee", femur, tibia, {
        "rotation3": (["knee_angle"], V(0, 0, 1), linear()),
        "translation1": (["tib_tx"], V(1, 0, 0), linear()),
        "translation2": (["tib_ty"], V(0, 1, 0), linear()),
    }))
    m.addJoint(custom_joint("patellofemoral", femur, patella, {
        "rotation3": (["pat_angle"], V(0, 0, 1), linear()),
        "translation1": (["pat_tx"], V(1, 0, 0), linear()),
        "translation2": (["pat_ty"], V(0, 1, 0), linear()),
    }))
    knots = [-2.0944, -1.39626, -0.698132, -0.349066, 0.0, 0.174533]
    for dep, ys, scale in [
        ("tib_tx", [-0.0038, 0.0048, 0.0025, -0.0012, -0.0061, -0.0064], 1.0),
        ("tib_ty", [-0.496, -0.472, -0.468, -0.4667, -0.464, -0.4648], 1.0),
        ("pat_angle", [0.308, 0.306, 0.27, 0.1, -0.037, -0.28], 1.2),
        ("pat_tx", [0.0194, 0.0428, 0.0483, 0.0527, 0.0557, 0.0557], 1.0),
        ("pat_ty", [-0.0246, -0.0225, -0.0237, -0.0246, -0.0255, -0.0255], 1.0),
    ]:
        c = osim.CoordinateCouplerConstraint()
        c.setName(f"{dep}_coupler")
        c.setIndependentCoordinateNames(osim.ArrayStr("knee_angle", 1))
        c.setDependentCoordinateName(dep)
        c.setFunction(owned(spline(knots, ys)))
        scale_factor(c, scale)
        m.addConstraint(c)
    for b, pts in [(pelvis, [(0.02, 0.05, 0.12), (0.02, 0.05, -0.12), (-0.16, 0.06, 0.0)]),
                   (femur, [(0.02, -0.15, 0.06), (0.06, -0.25, 0.01), (-0.04, -0.3, 0.05)]),
                   (tibia, [(0.03, -0.1, 0.05), (0.05, -0.2, 0.0), (-0.03, -0.3, 0.04)]),
                   (patella, [(0.02, 0.0, 0.0)])]:
        for k, p in enumerate(pts):
            m.addMarker(osim.Marker(f"{b.getName()}{k}", b, V(*p)))
    cs = m.getCoordinateSet()
    cs.get("pelvis_ty").setDefaultValue(0.95)
    cs.get("knee_angle").setRangeMin(-2.0944)
    cs.get("knee_angle").setRangeMax(0.174533)
    cs.get("knee_angle").set_clamped(True)
    return m


def _setup_xml(path, model, trial, out, weights, coordinate_tasks, accuracy, time_range):
    tasks = "".join(f"<IKMarkerTask name=\"{n}\"><apply>true</apply><weight>{w}</weight></IKMarkerTask>" for n, w in weights.items())
    tasks += "".join(
        f"<IKCoordinateTask name=\"{n}\"><apply>true</apply><weight>{w}</weight><value_type>manual_value</value_type><value>{v}</value></IKCoordinateTask>"
        for n, w, v in coordinate_tasks
    )
    path.write_text(
        f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><InverseKinematicsTool name="ik">
<model_file>{model}</model_file><constraint_weight>Inf</constraint_weight><accuracy>{accuracy}</accuracy>
<IKTaskSet><objects>{tasks}</objects></IKTaskSet>
<marker_file>{trial}</marker_file><coordinate_file>Unassigned</coordinate_file><time_range>{time_range[0]} {time_range[1]}</time_range>
<output_motion_file>{out}</output_motion_file><report_errors>false</report_errors>
</InverseKinematicsTool></OpenSimDocument>""")
    return path


def test_coupler_ik_matches_opensims_tool(tmp_path):
    """A short synthetic trial of the coupled leg: OpenSim places the markers along a swing (its
    couplers setting the dependent coordinates), 1 mm of fixed pseudo-noise is added; the setup
    weights the markers unevenly and adds a coordinate task on a free coordinate (OpenSim
    divides the marker term by the frame's marker weight, so the task's pull depends on it).
    OpenSim's InverseKinematicsTool, run to accuracy 1e-9, and mko end at the same coordinates."""
    m = _coupled_leg()
    path = write(m, tmp_path / "leg.osim")
    state = m.initSystem()
    cs, ms = m.getCoordinateSet(), m.getMarkerSet()
    names = [ms.get(i).getName() for i in range(ms.getSize())]
    frames, rate = 21, 60.0
    times = np.arange(frames) / rate
    rng = np.random.default_rng(3)
    positions = np.zeros((frames, len(names), 3))
    couplers = [osim.CoordinateCouplerConstraint.safeDownCast(m.getConstraintSet().get(i)) for i in range(m.getConstraintSet().getSize())]
    for f, t in enumerate(times):
        s = t / times[-1]
        values = {"pelvis_tilt": 0.05 * math.sin(3 * s), "pelvis_tx": 0.3 * s, "pelvis_ty": 0.95 + 0.01 * math.cos(4 * s),
                  "hip_coord_0": -0.4 + 0.9 * s, "knee_angle": -1.3 + 1.35 * s}
        for n, v in values.items():
            cs.get(n).setValue(state, v, False)
        for c in couplers:
            c_in = cs.get(c.getIndependentCoordinateNames().get(0)).getValue(state)
            cs.get(c.getDependentCoordinateName()).setValue(state, scale_factor(c) * c.getFunction().calcValue(osim.Vector([c_in])), False)
        m.realizePosition(state)
        for i in range(len(names)):
            p = ms.get(i).getLocationInGround(state)
            positions[f, i] = [p.get(0), p.get(1), p.get(2)]
    positions += rng.normal(0.0, 1e-3, positions.shape)
    trial = tmp_path / "swing.trc"
    mko.write_trc(trial, names, times, positions, rate)
    weights = {n: (10.0 if n.startswith("tibia") else 0.5 if n.startswith("pelvis") else 1.0) for n in names}
    tasks = [("pelvis_tilt", 0.3, 0.0)]
    setup = _setup_xml(tmp_path / "setup.xml", path, trial, tmp_path / "opensim.mot", weights, tasks, 1e-9, (0.0, times[-1]))
    tool = osim.InverseKinematicsTool(str(setup))
    tool.setModel(m)
    assert tool.run()
    ref = osim.TimeSeriesTable(str(tmp_path / "opensim.mot"))
    labels = list(ref.getColumnLabels())
    mm = mko.Model.load(path)
    t = mko.read_trc(trial)
    for method in ("lm", "sqp"):
        res = mko.solve(mm, t.positions, t.marker_names, method, times=t.times, setup=setup, tolerance=1e-10)
        assert set(res.status) == {"converged"} and len(res.times) == frames
        worst = 0.0
        for j, n in enumerate(res.coordinate_names):
            theirs = np.array([ref.getRowAtIndex(r)[labels.index(n)] for r in range(frames)])
            rotational = cs.get(n).getMotionType() == osim.Coordinate.Rotational
            ours = np.degrees(res.q[:, j]) if rotational else res.q[:, j]
            worst = max(worst, np.abs(ours - theirs).max() / (1.0 if rotational else 1e-3))
        # degrees for rotations, mm for translations: both converged to the same optimum
        assert worst < 2e-3, (method, worst)


def test_a_coupled_coordinate_keeps_the_models_unit(tmp_path):
    """Rajagopal's knee_angle_r_beta moves the patella's rotation and translations through
    splines: OpenSim's motion type Coupled, its value in the model's own unit (the knee angle,
    rad), which mko labelled metres and showed as millimetres. Checked against OpenSim's motion
    types; the motion file keeps the value unconverted, as OpenSim reads it."""
    m = osim.Model()
    b = osim.Body("patella", 1.0, V(0), INERTIA)
    m.addBody(b)
    knots = [0.0, 1.0, 2.0]
    m.addJoint(custom_joint("pf", m.getGround(), b, {
        "rotation1": (["beta"], V(0, 0, 1), owned(spline(knots, [0.0, -0.5, -1.2]))),
        "translation1": (["beta"], V(1, 0, 0), owned(spline(knots, [0.0, 0.01, 0.03]))),
        "translation2": (["ty"], V(0, 1, 0), linear()),
    }))
    for i, p in enumerate([(0.05, 0.0, 0.0), (0.0, 0.05, 0.01), (0.01, 0.0, 0.05)]):
        m.addMarker(osim.Marker(f"P{i}", b, V(*p)))
    path = write(m, tmp_path / "pf.osim")
    state = m.initSystem()
    cs, ms = m.getCoordinateSet(), m.getMarkerSet()
    types = {cs.get(i).getName(): cs.get(i).getMotionType() for i in range(cs.getSize())}
    assert types == {"beta": osim.Coordinate.Coupled, "ty": osim.Coordinate.Translational}
    model = mko.Model.load(path)
    assert dict(zip(model.coordinate_names, model.coordinate_units)) == {"beta": "coupled", "ty": "m"}
    # two frames OpenSim places the markers at; mko recovers beta as OpenSim holds it
    truth = [(0.8, 0.1), (1.1, 0.12)]
    positions = np.zeros((len(truth), 3, 3))
    for f, (beta, ty) in enumerate(truth):
        cs.get("beta").setValue(state, beta, False)
        cs.get("ty").setValue(state, ty, False)
        m.realizePosition(state)
        for i in range(3):
            p = ms.get(i).getLocationInGround(state)
            positions[f, i] = [p.get(0), p.get(1), p.get(2)]
    res = mko.solve(model, positions, [f"P{i}" for i in range(3)], times=[0.0, 0.01])
    res.to_csv(tmp_path / "q.csv")
    header = (tmp_path / "q.csv").read_text().splitlines()[0].split(",")
    order = list(model.coordinate_names)
    assert header == ["time[s]"] + [f"{n}[{'coupled' if n == 'beta' else 'm'}]" for n in order]
    res.to_mot(tmp_path / "q.mot")
    table = osim.TimeSeriesTable(str(tmp_path / "q.mot"))
    beta = np.asarray(table.getDependentColumn("beta").to_numpy())
    np.testing.assert_allclose(beta, [t[0] for t in truth], atol=1e-6)


def test_a_marker_set_file_applies_as_opensims_update_marker_set(repo, tmp_path):
    """A marker set file (OpenSim's Scale tool's ``<marker_set_file>``, here Gait2392's own,
    OpenSim 2 layout) applied to the scaled Gait2392: the markers end where OpenSim 4.6's
    ``Model.updateMarkerSet`` puts them, at random coordinates; one of OpenSim 4's layout adds
    a marker and replaces another; ``only`` keeps just the set's."""
    gait = repo / "tests/data/opensim/gait2392/subject01_simbody.osim"
    generic_set = repo / "tests/data/opensim/gait2392/gait2392_Scale_MarkerSet.xml"
    base = mko.Model.load(gait)
    model = base.with_marker_set(generic_set)
    assert model.marker_names == base.marker_names  # all 39 replaced, in the model's order
    assert mko.Model.load(gait, markerset=generic_set).marker_names == model.marker_names
    o = osim.Model(str(gait))
    o.updateMarkerSet(osim.MarkerSet(str(generic_set)))
    # (the set moves the markers: Sternum from the scaled model's place to the generic one's)
    sternum = model.marker_names.index("Sternum")
    q0 = np.zeros(model.n_independent)
    assert np.abs(model.forward_kinematics(q0)[sternum] - base.forward_kinematics(q0)[sternum]).max() > 0.01
    assert fk_agree(o, model) <= 1e-9
    v4 = tmp_path / "set.xml"
    v4.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<OpenSimDocument Version="40000"><MarkerSet name="s"><objects>\n'
        '<Marker name="NEW"><socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>'
        '<location>0.01 -0.2 0.03</location><fixed>false</fixed></Marker>\n'
        '<Marker name="R.ASIS"><socket_parent_frame>/bodyset/femur_r</socket_parent_frame>'
        '<location>0.02 0.01 -0.05</location></Marker>\n</objects></MarkerSet></OpenSimDocument>\n'
    )
    both = model.with_marker_set(v4)
    assert both.n_markers == 40 and both.marker_names[-1] == "NEW"
    o.updateMarkerSet(osim.MarkerSet(str(v4)))
    assert o.getMarkerSet().getSize() == 40
    assert fk_agree(o, both, seed=2) <= 1e-9
    assert model.with_marker_set(v4, only=True).marker_names == ["R.ASIS", "NEW"]
    # a body the model lacks: the file, line and marker named; the model is unchanged
    bad = tmp_path / "bad.xml"
    bad.write_text('<MarkerSet><objects>\n<Marker name="W"><body>wing</body><location>0 0 0</location></Marker>\n</objects></MarkerSet>\n')
    with pytest.raises(mko.FileFormatError, match=r"bad\.xml.*line 2.*marker `W`.*no body `wing`"):
        model.with_marker_set(bad)
    with pytest.raises(FileNotFoundError):
        model.with_marker_set(tmp_path / "missing.xml")
    with pytest.raises(mko.SettingsError, match="markerset_only"):
        mko.Model.load(gait, markerset_only=True)
    assert model.n_markers == 39
