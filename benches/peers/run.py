"""Side-by-side peer harness: mko against OpenSim's IK (and biorbd / Pinocchio when installed).

usage: python benches/peers/run.py [--reps 3]

On the same machine and data, in one run, alternating the tools: Gait2392 subject01_walk1 with
the shipped IK setup (0.5-2.5 s, 121 frames). For each tool: frames per second, mean per-frame
marker RMS (unweighted, over the markers with an applied task), and the ratio to mko. Missing
peers are skipped with a message. Needs `pip install .` (mko) and, for the peers,
`pip install opensim` (and `biorbd`, `pin`).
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
GAIT = REPO.parent / "shared" / "data" / "opensim" / "gait2392"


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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    model = mko.Model.load(GAIT / "subject01_simbody.osim")
    trial = mko.read_trc(GAIT / "subject01_walk1.trc")
    import xml.etree.ElementTree as ET

    setup = ET.parse(GAIT / "subject01_Setup_IK.xml").getroot()
    used = [t.get("name") for t in setup.iter("IKMarkerTask") if (t.findtext("apply") or "true").strip() == "true" and t.get("name") in model.marker_names]
    tools = {"mko (Python, LM)": run_mko}
    try:
        import opensim  # noqa: F401

        tools["OpenSim InverseKinematicsTool (accuracy 1e-5)"] = run_opensim
    except ImportError:
        print("skipped: OpenSim (pip install opensim)")
    for peer, pkg in (("biorbd", "biorbd"), ("Pinocchio + numpy LM", "pinocchio")):
        print(f"skipped: {peer} (no bioMod / Pinocchio model of Gait2392 in this harness yet; package {pkg})")
    results = {k: [] for k in tools}
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        for rep in range(args.reps):
            for name, fn in tools.items():
                fps, mot = fn(tmp)
                names, data = read_mot(mot)
                results[name].append((fps, marker_rms(model, trial, names, data, used)))
    base = np.median([r[0] for r in results["mko (Python, LM)"]])
    print(f"\nGait2392 subject01_walk1, 121 frames, {args.reps} alternating repetitions (median frames/s)\n")
    print("| tool | frames/s | marker RMS (mm) | mko speed ratio |")
    print("| --- | --- | --- | --- |")
    for name, rs in results.items():
        fps = float(np.median([r[0] for r in rs]))
        rms = float(np.median([r[1] for r in rs])) * 1000
        print(f"| {name} | {fps:,.0f} | {rms:.2f} | {base / fps:,.1f}x |")


if __name__ == "__main__":
    sys.exit(main())
