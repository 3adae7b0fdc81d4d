"""The paper's full-body model (models/fullbody47.json) for the peers: a bioMod for biorbd, a
Pinocchio model with a numpy Levenberg-Marquardt, both written from the same mko model file.

Only the subset of the mko format that fullbody47 uses is translated: one elementary motion per
body about or along a coordinate axis, a translation-only `frame_in_parent`, an optional `post`
rotation. Anything else raises ValueError naming the body. Lengths in metres, angles in radians.
"""
import json

import numpy as np

AXES = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}
UNBOUNDED = 10.0  # rad or m, stands for an infinite limit where a peer needs a finite range


def load_spec(path):
    return json.loads(open(path, encoding="utf-8").read())


def axis_angle(axis, angle):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _bodies(spec):
    """(name, parent, translation, motion kind, axis letter, coordinate, post rotation) per body."""
    out = []
    for b in spec["bodies"]:
        j = b["joint"]
        fip = j.get("frame_in_parent", {})
        if set(fip) - {"translation"}:
            raise ValueError(f"body {b['name']}: only a translation frame_in_parent is translated")
        if len(j["motions"]) != 1 or "coordinate" not in j["motions"][0]:
            raise ValueError(f"body {b['name']}: expected one coordinate-driven motion")
        mo = j["motions"][0]
        letter = AXES.get(tuple(float(v) for v in mo["axis"]))
        if letter is None:
            raise ValueError(f"body {b['name']}: axis {mo['axis']} is not a coordinate axis")
        post = np.eye(3)
        if "post" in j:
            p = j["post"]
            if set(p) - {"rotation"} or set(p["rotation"]) - {"axis", "angle"}:
                raise ValueError(f"body {b['name']}: only an axis-angle post rotation is translated")
            post = axis_angle(p["rotation"]["axis"], p["rotation"]["angle"])
        t = np.array(fip.get("translation", [0.0, 0.0, 0.0]), float)
        out.append((b["name"], b["parent"], t, mo["kind"], letter, mo["coordinate"], post))
    return out


def _limits(spec):
    lim = {}
    for c in spec["coordinates"]:
        lo, hi = c.get("lower"), c.get("upper")
        lim[c["name"]] = (-UNBOUNDED if lo is None else lo, UNBOUNDED if hi is None else hi)
    return lim


def write_biomod(spec, path):
    """Writes a bioMod with one segment per body (a `_post` segment where the body has a post
    rotation, so markers sit in the body frame). Returns the coordinate names in biorbd's q order."""
    lim = _limits(spec)
    lines = ["version 4", ""]
    q_names = []
    for name, parent, t, kind, letter, coord, post in _bodies(spec):
        seg = name if np.allclose(post, np.eye(3)) else f"{name}_joint"
        rt = np.eye(4)
        rt[:3, 3] = t
        lines += [f"segment {seg}"] + ([] if parent == "ground" else [f"    parent {parent}"]) + ["    RTinMatrix 1", "    RT"]
        lines += ["        " + " ".join(f"{v:.10g}" for v in row) for row in rt]
        lines += [f"    {'rotations' if kind == 'rotation' else 'translations'} {letter}"]
        lines += [f"    rangesQ {lim[coord][0]:.10g} {lim[coord][1]:.10g}", "endsegment", ""]
        q_names.append(coord)
        if seg != name:
            rt = np.eye(4)
            rt[:3, :3] = post
            lines += [f"segment {name}", f"    parent {seg}", "    RTinMatrix 1", "    RT"]
            lines += ["        " + " ".join(f"{v:.10g}" for v in row) for row in rt]
            lines += ["endsegment", ""]
    for mk in spec["markers"]:
        lines += [f"marker {mk['name']}", f"    parent {mk['body']}"]
        lines += ["    position " + " ".join(f"{v:.10g}" for v in mk["position"]), "    technical 1", "endmarker", ""]
    open(path, "w", encoding="utf-8").write("\n".join(lines))
    return q_names


class PinocchioLm:
    """fullbody47 as a Pinocchio model (one RX/RY/RZ/PX/PY/PZ joint per body), solved frame by
    frame by a numpy Levenberg-Marquardt on the same objective as mko's IR: weighted marker
    rows plus the bound penalty rows `zeta d^2`, Nielsen damping on Marquardt's scaling, stop
    when the relative cost decrease is below `tolerance`."""

    def __init__(self, spec, zeta=20.0, tolerance=1e-6, max_iterations=300):
        import pinocchio as pin

        self.pin = pin
        self.zeta, self.tolerance, self.max_iterations = zeta, tolerance, max_iterations
        model = pin.Model()
        joint_of = {"ground": 0}
        post_of = {"ground": np.eye(3)}
        self.q_names = []
        for name, parent, t, kind, letter, coord, post in _bodies(spec):
            jm = {
                ("rotation", "x"): pin.JointModelRX, ("rotation", "y"): pin.JointModelRY,
                ("rotation", "z"): pin.JointModelRZ, ("translation", "x"): pin.JointModelPX,
                ("translation", "y"): pin.JointModelPY, ("translation", "z"): pin.JointModelPZ,
            }[(kind, letter)]()
            # the joint frame in the parent joint's frame: the parent body's post, then the offset
            placement = pin.SE3(post_of[parent], post_of[parent] @ t)
            joint_of[name] = model.addJoint(joint_of[parent], jm, placement, name)
            post_of[name] = post
            self.q_names.append(coord)
        self.model, self.data = model, model.createData()
        self.marker_joint = np.array([joint_of[m["body"]] for m in spec["markers"]])
        self.marker_local = np.array([post_of[m["body"]] @ np.array(m["position"], float) for m in spec["markers"]])
        self.weights = np.array([m.get("weight", 1.0) for m in spec["markers"]], float)
        self.marker_names = [m["name"] for m in spec["markers"]]
        # which velocity columns move each marker (the joints on its support path)
        nv = model.nv
        self.mask = np.zeros((len(self.marker_joint), nv))
        for i, j in enumerate(self.marker_joint):
            for s in model.supports[int(j)]:
                if s > 0:
                    self.mask[i, model.joints[s].idx_v] = 1.0
        lim = _limits(spec)
        self.lower = np.array([lim[c][0] for c in self.q_names])
        self.upper = np.array([lim[c][1] for c in self.q_names])
        self.defaults = np.clip(np.array([{c["name"]: c.get("default", 0.0) for c in spec["coordinates"]}[n] for n in self.q_names]), self.lower, self.upper)

    def markers(self, q):
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMi[int(j)].act(p) for j, p in zip(self.marker_joint, self.marker_local)])

    def _terms(self, q, target, w):
        """Cost, gradient J^T r and J^T J (markers and bounds) at q."""
        pin = self.pin
        pin.computeJointJacobians(self.model, self.data, q)  # also the forward kinematics
        x = np.array([self.data.oMi[int(j)].act(p) for j, p in zip(self.marker_joint, self.marker_local)])
        jw = self.data.J  # spatial Jacobian in the world frame: v(x) = v_0 + omega x x
        lin, ang = jw[:3].T, jw[3:].T  # nv x 3
        jac = (lin[None, :, :] + np.cross(ang[None, :, :], x[:, None, :])) * self.mask[:, :, None]
        e = x - target
        ok = ~np.isnan(e[:, 0]) & (w > 0)
        sw = np.sqrt(w[ok])
        jm = (jac[ok] * sw[:, None, None]).transpose(0, 2, 1).reshape(-1, q.size)
        r = (e[ok] * sw[:, None]).reshape(-1)
        a = jm.T @ jm
        g = jm.T @ r
        cost = r @ r
        d = np.where(q < self.lower, q - self.lower, np.where(q > self.upper, q - self.upper, 0.0))
        rb = self.zeta * d * d
        jb = 2 * self.zeta * d
        a[np.diag_indices_from(a)] += jb * jb + 2 * self.zeta * rb
        g += jb * rb
        return cost + rb @ rb, g, a

    def _cost(self, q, target, w):
        x = self.markers(q)
        e = x - target
        ok = ~np.isnan(e[:, 0]) & (w > 0)
        d = np.where(q < self.lower, q - self.lower, np.where(q > self.upper, q - self.upper, 0.0))
        rb = self.zeta * d * d
        return float(np.sum(w[ok][:, None] * e[ok] ** 2) + rb @ rb)

    def solve_frame(self, q, target, max_iterations):
        w = self.weights
        f, g, a = self._terms(q, target, w)
        mu, nu = 1e-3, 2.0
        for it in range(1, max_iterations + 1):
            dmax = max(np.max(np.diag(a)), 1e-300)
            scale = np.maximum(np.diag(a), 1e-4 * dmax)
            while True:
                try:
                    delta = np.linalg.solve(a + np.diag(mu * scale), -g)
                except np.linalg.LinAlgError:
                    delta = None
                if delta is not None:
                    qn = q + delta
                    fn = self._cost(qn, target, w)
                    pred = delta @ (mu * scale * delta - g)
                    rho = (f - fn) / pred if pred > 0 else -1.0
                    if np.isfinite(fn) and rho > 0:
                        break
                mu *= nu
                nu *= 2
                if mu > 1e20:
                    return q, it, False
            rel = (f - fn) / max(f, 1e-300)
            q, f = qn, fn
            mu *= max(1 / 3, 1 - (2 * rho - 1) ** 3)
            nu = 2.0
            if rel < self.tolerance:
                return q, it, True
            f, g, a = self._terms(q, target, w)
        return q, max_iterations, False

    def solve(self, positions, q0=None):
        """positions: frames x model markers x 3 (m, NaN where missing). Frame 0 starts from `q0`
        (default: the model defaults; 1000 iterations at most), then each frame from the
        previous solution. This LM has no cold-start search of its own."""
        q = (self.defaults if q0 is None else np.asarray(q0, float)).copy()
        out = np.zeros((positions.shape[0], q.size))
        converged = 0
        for f in range(positions.shape[0]):
            q, _, ok = self.solve_frame(q, positions[f], 1000 if f == 0 else self.max_iterations)
            out[f] = q
            converged += ok
        return out, converged
