"""Side-by-side peer harness: mko against OpenSim's IK, biorbd's IK and a Pinocchio + numpy LM.

usage: python benches/peers/run.py [--reps 3] [--dask-only]

On the same machine, in one run, alternating the tools within each repetition:

1. OpenSim's Gait2392 subject01_walk1 with its IK setup (0.5-2.5 s, 121 frames): mko and
   OpenSim's InverseKinematicsTool (its default accuracy 1e-5).
2. The paper's full-body model (models/fullbody47.json) on the real C3D capture
   sidestep_ChgtDirection04 (203 frames, 200 Hz): mko, biorbd's InverseKinematics on a bioMod
   written from the same model file, and a Pinocchio model of it solved by a numpy
   Levenberg-Marquardt on mko's objective (benches/peers/skeleton.py; both models are checked
   against mko's forward kinematics first).

3. Many trials (issue 16): 8 synthetic upper-limb trials of 200 frames (TRC files), solved as
   `mko batch` solves them, by `mko.solve_many` on 1 thread and by `mko.dask.solve_trials` on
   a LocalCluster of 2 worker processes (one thread each; started before the timing): frames
   per second over the whole batch (files read, solved, written) and the scaling ratio.
   Skipped without `distributed` (`pip install mko[dask]`); `--dask-only` runs it alone.

For each tool: frames per second (the whole solve call, first-frame cold start included), mean
per-frame marker RMS (unweighted, over the markers present; computed with mko's forward
kinematics from each tool's coordinates) and mko's speed ratio. Missing peers are skipped with a
message. Needs `pip install .` (mko) and, for the peers, `pip install opensim biorbd pin`.
"""
import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import mko

REPO = pathlib.Path(__file__).resolve().parents[2]
GAIT = REPO / "tests" / "data" / "opensim" / "gait2392"
C3D = REPO / "tests" / "data" / "c3d" / "sidestep_ChgtDirection04.c3d"
FULLBODY = REPO / "models" / "fullbody47.json"
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import skeleton  # noqa: E402


def read_mot(path):
    lines = pathlib.Path(path).read_text().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
    names = [n.strip() for n in lines[end + 1].split("\t")]
    data = np.array([[float(x) for x in l.split()] for l in lines[end + 2:] if l.strip()])
    return names, data


def marker_rms(model, trial, names, data, used):
    """Mean over frames of the RMS over `used` markers, from a motion in degrees/metres."""
    rot = dict(zip(model.coordinate_names, model.is_rotational))
    cols = [names.index(n) for n in model.independent_names]
    idx = {n: i for i, n in enumerate(trial.marker_names)}
    mi = [model.marker_names.index(n) for n in used]
    ti = [idx[n] for n in used]
    out = []
    for row in data:
        t = row[0]
        f = int(np.argmin(np.abs(trial.times - t)))
        q = np.array([np.radians(row[c]) if rot[n] else row[c] for n, c in zip(model.independent_names, cols)])
        x = model.forward_kinematics(q)[mi]
        e = x - trial.positions[f, ti]
        ok = ~np.isnan(e[:, 0])
        out.append(np.sqrt(np.mean(np.sum(e[ok] ** 2, axis=1))))
    return float(np.mean(out))


def run_mko(tmp):
    out = tmp / "mko.mot"
    model = mko.Model.load(GAIT / "subject01_simbody.osim")
    t = mko.read_trc(GAIT / "subject01_walk1.trc")
    t0 = time.perf_counter()
    res = mko.solve(model, t.positions, t.marker_names, "lm", times=t.times, setup=GAIT / "subject01_Setup_IK.xml")
    wall = time.perf_counter() - t0
    res.to_mot(out)
    return len(res.times) / wall, out


def run_opensim(tmp):
    import opensim as osim

    work = tmp / "opensim"
    work.mkdir(exist_ok=True)
    for f in ("subject01_simbody.osim", "subject01_walk1.trc", "subject01_Setup_IK.xml"):
        shutil.copy(GAIT / f, work / f)
    cwd = os.getcwd()
    os.chdir(work)
    try:
        osim.Logger.setLevelString("off")  # its per-frame log would be timed too
        tool = osim.InverseKinematicsTool("subject01_Setup_IK.xml")
        tool.setResultsDir(str(work))
        tool.setOutputMotionFileName(str(work / "opensim.mot"))
        t0 = time.perf_counter()
        tool.run()
        wall = time.perf_counter() - t0
    finally:
        os.chdir(cwd)
    names, data = read_mot(work / "opensim.mot")
    return len(data) / wall, work / "opensim.mot"


class Fullbody:
    """Section 2: fullbody47 on the sidestep capture, the data in model marker order."""

    def __init__(self):
        self.model = mko.Model.load(FULLBODY)
        self.spec = skeleton.load_spec(FULLBODY)
        t = mko.read_c3d(C3D)
        idx = {n: i for i, n in enumerate(t.marker_names)}
        nf = t.positions.shape[0]
        self.positions = np.full((nf, self.model.n_markers, 3), np.nan)
        for i, n in enumerate(self.model.marker_names):
            if n in idx:
                self.positions[:, i] = t.positions[:, idx[n]]
        self.frames = nf
        # the first frame's solution, in model coordinate order, as a start for peers that have
        # no cold-start search of their own
        first = mko.solve(self.model, self.positions[:1], self.model.marker_names, "lm")
        self.first = dict(zip(first.independent_names, first.q_independent[0]))

    def rms(self, q_names, q):
        cols = [q_names.index(n) for n in self.model.independent_names]
        out = []
        for f in range(self.frames):
            e = self.model.forward_kinematics(q[f, cols]) - self.positions[f]
            ok = ~np.isnan(e[:, 0])
            out.append(np.sqrt(np.mean(np.sum(e[ok] ** 2, axis=1))))
        return float(np.mean(out))

    def check(self, q_names, markers_fn, tool):
        """The peer's model against mko's forward kinematics at random configurations."""
        rng = np.random.default_rng(0)
        worst = 0.0
        for _ in range(5):
            q = rng.uniform(-1, 1, self.model.n_independent)
            qp = np.array([q[self.model.independent_names.index(n)] for n in q_names])
            worst = max(worst, float(np.abs(markers_fn(qp) - self.model.forward_kinematics(q)).max()))
        if worst > 1e-9:
            raise RuntimeError(f"{tool}: model differs from mko's by {worst:.3e} m")
        return worst

    def run_mko(self, zeta=None):
        t0 = time.perf_counter()
        res = mko.solve(self.model, self.positions, self.model.marker_names, "lm", zeta=zeta)
        wall = time.perf_counter() - t0
        return self.frames / wall, list(res.independent_names), res.q_independent

    def run_biorbd(self):
        import contextlib
        import io

        import biorbd

        path = pathlib.Path(tempfile.gettempdir()) / "mko_fullbody47.bioMod"
        names = skeleton.write_biomod(self.spec, path)
        bm = biorbd.Model(str(path))
        if not hasattr(self, "biorbd_checked"):
            self.check(names, lambda q: np.array([m.to_array() for m in bm.markers(q)]), "biorbd")
            self.biorbd_checked = True
        data = np.transpose(self.positions, (2, 1, 0)).copy()  # 3 x markers x frames
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            ik = biorbd.InverseKinematics(bm, data)
            q = ik.solve("lm")
        wall = time.perf_counter() - t0
        return self.frames / wall, names, np.asarray(q).T

    def run_pinocchio(self):
        pl = skeleton.PinocchioLm(self.spec)
        if not hasattr(self, "pin_checked"):
            self.check(pl.q_names, pl.markers, "Pinocchio")
            self.pin_checked = True
        q0 = np.array([self.first[n] for n in pl.q_names])
        t0 = time.perf_counter()
        q, _ = pl.solve(self.positions, q0)
        wall = time.perf_counter() - t0
        return self.frames / wall, pl.q_names, q


def table(title, results, base_name):
    base = np.median([r[0] for r in results[base_name]])
    print(f"\n{title}\n")
    print("| tool | frames/s | marker RMS (mm) | mko speed ratio |")
    print("| --- | --- | --- | --- |")
    for name, rs in results.items():
        fps = float(np.median([r[0] for r in rs]))
        rms = float(np.median([r[1] for r in rs])) * 1000
        print(f"| {name} | {fps:,.0f} | {rms:.2f} | {base / fps:,.1f}x |")


def dask_section(reps, trials=8, frames=200):
    """Section 3: the same batch by solve_many on 1 thread and on a 2-worker LocalCluster."""
    from distributed import Client, LocalCluster

    import mko.dask

    model_path = REPO / "models" / "upperlimb67.json"
    model = mko.Model.load(model_path)
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        paths = []
        for k in range(trials):
            t = mko.synthesize(model, "throw", frames=frames, noise_mm=1.0, seed=k).trial
            paths.append(tmp / f"throw{k}.trc")
            mko.write_trc(paths[-1], t.marker_names, t.times, t.positions, 100.0)
        total = trials * frames
        one, two = [], []
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                mko.dask.solve_trials(client, model_path, paths[:2], tmp / "warm", timeout=600)  # workers load mko
                for rep in range(reps):
                    t0 = time.perf_counter()
                    rows = mko.solve_many(model, paths, output_dir=tmp / "one", threads=1, results=False)
                    one.append(total / (time.perf_counter() - t0))
                    assert all(r["status"] == "ok" for r in rows)
                    t0 = time.perf_counter()
                    rows = mko.dask.solve_trials(client, model_path, paths, tmp / "dask", timeout=600)
                    two.append(total / (time.perf_counter() - t0))
                    assert all(r["status"] == "ok" for r in rows)
                    print(f"dask repetition {rep + 1}/{reps} done", file=sys.stderr)
    a, b = float(np.median(one)), float(np.median(two))
    print(f"\nMany trials: {trials} x {frames} frames of upperlimb67 (LM), files in and out, {reps} alternating repetitions (median)\n")
    print("| run | frames/s | scaling |")
    print("| --- | --- | --- |")
    print(f"| mko.solve_many, 1 thread | {a:,.0f} | 1.00x |")
    print(f"| mko.dask.solve_trials, LocalCluster of 2 worker processes | {b:,.0f} | {b / a:.2f}x |")


def available(module, label):
    try:
        __import__(module)
        return True
    except ImportError:
        print(f"skipped: {label} (pip install {module if module != 'pinocchio' else 'pin'})")
        return False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--dask-only", action="store_true", help="run only section 3 (many trials, Dask)")
    args = ap.parse_args()
    if args.dask_only:
        return dask_section(args.reps)
    import xml.etree.ElementTree as ET

    # ---- 1. Gait2392 walking: mko and OpenSim
    gait = GAIT.exists()
    if gait:
        model = mko.Model.load(GAIT / "subject01_simbody.osim")
        trial = mko.read_trc(GAIT / "subject01_walk1.trc")
        setup = ET.parse(GAIT / "subject01_Setup_IK.xml").getroot()
        used = [
            t.get("name")
            for t in setup.iter("IKMarkerTask")
            if (t.findtext("apply") or "true").strip() == "true" and t.get("name") in model.marker_names
        ]
        gait_tools = {"mko (Python, LM)": run_mko}
        if available("opensim", "OpenSim"):
            gait_tools["OpenSim InverseKinematicsTool (accuracy 1e-5)"] = run_opensim
    else:
        print(f"skipped: Gait2392 walking ({GAIT} not found)")
        gait_tools = {}
    # ---- 2. fullbody47 on a real capture: mko, biorbd, Pinocchio
    body = Fullbody() if C3D.exists() else None
    if body is None:
        print(f"skipped: fullbody47 section ({C3D} not found)")
    body_tools = {}
    if body is not None:
        body_tools["mko (Python, LM)"] = body.run_mko
        # biorbd's lm ignores the joint limits after the first frame; the same without mko's
        # limit penalty
        body_tools["mko (Python, LM, limits off: zeta = 0)"] = lambda: body.run_mko(zeta=0.0)
        if available("biorbd", "biorbd"):
            body_tools["biorbd InverseKinematics (scipy least_squares, lm)"] = body.run_biorbd
        if available("pinocchio", "Pinocchio"):
            body_tools["Pinocchio + numpy LM (mko's objective; frame 1 from mko's)"] = body.run_pinocchio
    gait_results = {k: [] for k in gait_tools}
    body_results = {k: [] for k in body_tools}
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        for rep in range(args.reps):
            for name, fn in gait_tools.items():
                fps, mot = fn(tmp)
                names, data = read_mot(mot)
                gait_results[name].append((fps, marker_rms(model, trial, names, data, used)))
            for name, fn in body_tools.items():
                fps, q_names, q = fn()
                body_results[name].append((fps, body.rms(q_names, q)))
            print(f"repetition {rep + 1}/{args.reps} done", file=sys.stderr)
    if gait_tools:
        table(
            f"Gait2392 subject01_walk1, 121 frames, {args.reps} alternating repetitions (median frames/s)",
            gait_results,
            "mko (Python, LM)",
        )
    if body_tools:
        table(
            f"fullbody47 on sidestep_ChgtDirection04.c3d, {body.frames} frames, {args.reps} alternating repetitions (median frames/s)",
            body_results,
            "mko (Python, LM)",
        )
    # ---- 3. many trials: one thread against a 2-worker LocalCluster
    if available("distributed", "many trials on Dask (the mko[dask] extra)"):
        dask_section(args.reps)


if __name__ == "__main__":
    sys.exit(main())
