"""C3D captures against ezc3d, and subject-prefixed labels end to end.

The comparison with ezc3d (pyomeca's C3D library): ezc3d keeps every point of POINT:USED in
file order, with its label from POINT:LABELS (then LABELS2, ...), returns coordinates in the
file's POINT:UNITS, and sets a point to NaN when its residual is negative (the C3D format's
invalid point). mko returns metres, names an empty label `pointN` and a repeated one
`LABEL#N`, and also treats a point whose three coordinates are exactly zero as a gap; so a
point is expected to be a gap in mko exactly where ezc3d has NaN or (0, 0, 0).
"""

import ezc3d
import numpy as np
import pytest

import mko

FILES = ["sidestep_ChgtDirection04.c3d", "walking_Marche.c3d", "biobuddy_static.c3d", "pyomeca_markers_analogs.c3d"]
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def _expected_labels(c):
    point = c["parameters"]["POINT"]
    labels = list(point["LABELS"]["value"])
    k = 2
    while f"LABELS{k}" in point:
        labels += list(point[f"LABELS{k}"]["value"])
        k += 1
    out = []
    for i, label in enumerate(labels[: point["USED"]["value"][0]]):
        label = label.strip() or f"point{i + 1}"
        out.append(f"{label}#{i + 1}" if label in out else label)
    return out


@pytest.mark.parametrize("name", FILES)
def test_c3d_matches_ezc3d(repo, name):
    path = repo / "tests" / "data" / "c3d" / name
    t = mko.read_c3d(path)
    c = ezc3d.c3d(str(path))
    assert t.marker_names == _expected_labels(c)
    rate = c["header"]["points"]["frame_rate"]
    assert t.rate == rate
    # ezc3d's header frame numbers are 0-based
    assert t.times[0] == pytest.approx(c["header"]["points"]["first_frame"] / rate, abs=1e-12)
    pts = c["data"]["points"]  # 4 x points x frames
    assert t.positions.shape == (pts.shape[2], pts.shape[1], 3)
    # ezc3d's convention: NaN exactly where the residual is negative
    residuals = c["data"]["meta_points"]["residuals"][0]
    assert np.array_equal(np.isnan(pts[0]), residuals < 0)
    ez = np.transpose(pts[:3], (2, 1, 0)) * UNITS[c["parameters"]["POINT"]["UNITS"]["value"][0]]
    ez_gap = np.isnan(ez).any(axis=2) | (ez == 0).all(axis=2)
    gap = np.isnan(t.positions).any(axis=2)
    np.testing.assert_array_equal(gap, ez_gap)
    assert np.isnan(t.positions[gap]).all()
    np.testing.assert_allclose(t.positions[~gap], ez[~ez_gap], rtol=0, atol=1e-6)


def test_c3d_with_prefixes_and_analogs(repo):
    t = mko.read_c3d(repo / "tests" / "data" / "c3d" / "pyomeca_markers_analogs.c3d")
    assert t.positions.shape == (580, 51, 3) and t.rate == 100.0
    assert {n.split(":")[0] for n in t.marker_names} == {"Daphnee", "boite"}


def test_marker_prefix_end_to_end(repo, tmp_path):
    upper = mko.Model.load(repo / "models" / "upperlimb67.json")
    tr = mko.synthesize(upper, "throw", frames=30, seed=3).trial
    plain = mko.solve(upper, tr.positions, tr.marker_names, times=tr.times)
    # one subject's prefix on every label: matched without being chosen
    s1 = ["S1:" + n for n in tr.marker_names]
    alone = mko.solve(upper, tr.positions, s1, times=tr.times)
    np.testing.assert_array_equal(alone.q, plain.q)
    # a second subject offers five of the names, half a metre away: ambiguous until chosen
    names = s1 + ["S2:" + n for n in tr.marker_names[:5]]
    positions = np.concatenate([tr.positions, tr.positions[:, :5] + 0.5], axis=1)
    path = tmp_path / "two_subjects.trc"
    mko.write_trc(path, names, tr.times, positions, tr.rate)
    t = mko.read_trc(path)
    assert t.marker_names == names
    with pytest.raises(mko.TrialError, match=r"`S1`, `S2`.*marker_prefix="):
        mko.solve(upper, t.positions, t.marker_names, times=t.times)
    res = mko.solve(upper, t.positions, t.marker_names, times=t.times, marker_prefix="S1")
    assert res.metrics["reconstruction_rms_m"]["mean"] < 1e-6
    # the chosen subject's markers alone, as read back (the file's rounding): the same solve
    n = len(tr.marker_names)
    same = mko.solve(upper, t.positions[:, :n], tr.marker_names, times=t.times)
    np.testing.assert_array_equal(res.q, same.q)
    np.testing.assert_allclose(res.q, plain.q, rtol=0, atol=1e-4)
    with pytest.raises(mko.TrialError, match=r"`S3`.*S1, S2"):
        mko.solve(upper, t.positions, t.marker_names, times=t.times, marker_prefix="S3")
