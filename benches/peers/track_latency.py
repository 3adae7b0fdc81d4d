"""Live capture from Python: the latency of mko.Tracker.step against mko.solve called one frame
at a time, and the per-frame throughput against the whole-trial solve (issue 17).

usage: python benches/peers/track_latency.py [--reps 5] [--methods lm,sqp]

On the synthetic trials of the Rust benchmarks (benches/benches/tracker.rs: fullbody47 range
of motion, 940 frames; upperlimb67 throw, 600 frames; 1 mm noise, seed 1), one thread,
alternating within each repetition:

- before: ``mko.solve`` on one frame at a time (each call cold-starts), over the first 200
  frames: frames per second;
- after: a ``mko.Tracker`` stepped through the whole trial (a new tracker each repetition, so
  its cold first frame is counted as the whole-trial solve counts its own): frames per second
  over the loop, and each warm step's latency (the call as Python sees it: array in,
  FrameResult out) as wall-clock time (``perf_counter_ns``) and as this thread's CPU time
  (``thread_time_ns``; a step that loses the CPU to another process costs a scheduler tick,
  about 4 ms, of wall-clock time on a busy machine);
- the whole trial in one ``mko.solve`` call: frames per second.

Prints p50, p99 and max of the warm steps (pooled over the repetitions) and the medians of the
throughputs, with the tracker's throughput as a share of the whole-trial solve's.
"""
import argparse
import sys
import time

import numpy as np

import mko

TRIALS = [("fullbody47", "rom", 940), ("upperlimb67", "throw", 600)]
BEFORE_FRAMES = 200


def per_frame_solve(model, trial, method):
    """mko.solve called on one frame at a time: frames per second."""
    n = min(BEFORE_FRAMES, len(trial.times))
    names = trial.marker_names
    t0 = time.perf_counter()
    for f in range(n):
        mko.solve(model, trial.positions[f : f + 1], names, method, times=trial.times[f : f + 1])
    return n / (time.perf_counter() - t0)


def tracked(model, trial, method):
    """A new tracker through the trial: frames per second, and the warm steps' wall and CPU
    times (us)."""
    tracker = mko.Tracker(model, trial.marker_names, method)
    positions, times = trial.positions, trial.times.tolist()
    frames = len(times)
    wall = np.empty(frames)
    cpu = np.empty(frames)
    clock, thread = time.perf_counter_ns, time.thread_time_ns
    t0 = time.perf_counter()
    for f in range(frames):
        w0, c0 = clock(), thread()
        tracker.step(positions[f], time=times[f])
        wall[f], cpu[f] = clock() - w0, thread() - c0
    fps = frames / (time.perf_counter() - t0)
    return fps, wall[1:] / 1e3, cpu[1:] / 1e3


def whole_trial(model, trial, method):
    t0 = time.perf_counter()
    mko.solve(model, trial.positions, trial.marker_names, method, times=trial.times)
    return len(trial.times) / (time.perf_counter() - t0)


def distribution(v):
    return f"p50 {np.percentile(v, 50):.1f}, p99 {np.percentile(v, 99):.1f}, max {v.max():.1f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--methods", default="lm,sqp")
    args = ap.parse_args()
    methods = args.methods.split(",")
    rows = []
    for name, motion, frames in TRIALS:
        model = mko.Model.load(f"models/{name}.json")
        trial = mko.synthesize(model, motion, frames=frames, rate=100.0, noise_mm=1.0, seed=1).trial
        for method in methods:
            before, after, whole, wall, cpu = [], [], [], [], []
            for rep in range(args.reps):
                before.append(per_frame_solve(model, trial, method))
                fps, w, c = tracked(model, trial, method)
                after.append(fps)
                wall.append(w)
                cpu.append(c)
                whole.append(whole_trial(model, trial, method))
                print(f"{name} {method}: repetition {rep + 1}/{args.reps} done", file=sys.stderr)
            wall, cpu = np.concatenate(wall), np.concatenate(cpu)
            b, a, t = np.median(before), np.median(after), np.median(whole)
            rows.append((f"{name} {motion} ({frames} frames), {method}", b, a, t, wall, cpu))
    print(f"\nmedians of {args.reps} alternating repetitions; warm steps pooled (us)\n")
    print("| trial, method | mko.solve per frame (frames/s) | Tracker.step (frames/s) | whole-trial mko.solve (frames/s) | Tracker / whole trial | warm step, wall (us) | warm step, CPU (us) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for label, b, a, t, wall, cpu in rows:
        print(f"| {label} | {b:,.0f} | {a:,.0f} | {t:,.0f} | {a / t:.2f}x | {distribution(wall)} | {distribution(cpu)} |")


if __name__ == "__main__":
    sys.exit(main())
