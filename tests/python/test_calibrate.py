"""mko.calibrate, mko.synthetic_subject and Model.save (issue 20): a synthetic subject
recovered and judged on a trial the calibration did not see, a real capture, typed errors."""

import json

import numpy as np
import pytest

import mko


@pytest.fixture(scope="module")
def generic(repo):
    return mko.Model.load(repo / "models/fullbody47.json")


@pytest.fixture(scope="module")
def calibrated(generic):
    subject = mko.synthetic_subject(generic, seed=2)
    rom = mko.synthesize(subject, "rom", frames=940, noise_mm=1.0, seed=12).trial
    still = mko.synthesize(subject, "static", frames=20, noise_mm=1.0, seed=22).trial
    model, report = mko.calibrate(
        generic, rom.positions, rom.marker_names, static_positions=still.positions, threads=2
    )
    return subject, model, report


def test_the_subject_fits_a_trial_the_calibration_did_not_see(generic, calibrated):
    subject, model, report = calibrated
    throw = mko.synthesize(subject, "throw", frames=150, noise_mm=1.0, seed=32).trial
    rms = {}
    for name, m in [("generic", generic), ("subject", subject), ("calibrated", model)]:
        res = mko.solve(m, throw.positions, throw.marker_names)
        rms[name] = float(np.mean(res.reconstruction_rms_m))
    assert rms["generic"] > 0.015
    assert rms["calibrated"] < 0.002
    assert rms["calibrated"] < rms["subject"] * 1.1
    # the report: before and after, the segments, the markers, the frames used
    assert report["rms_after_m"] < 0.002 < report["rms_before_m"]
    assert len(report["frames_used"]) == 60 and report["static_frames"] == 20
    names = [s["name"] for s in report["segments"]]
    assert "RThigh" in names and all(s["scale"] > 0.5 for s in report["segments"])
    assert [m["name"] for m in report["markers"]] == generic.marker_names
    assert all(m["displacement_mm"] >= 0.0 for m in report["markers"])


def test_save_and_load_give_the_same_model(calibrated, tmp_path):
    _, model, _ = calibrated
    path = tmp_path / "subject.json"
    model.save(path)
    again = mko.Model.load(path)
    q = model.defaults
    assert np.array_equal(again.forward_kinematics(q), model.forward_kinematics(q))
    assert json.loads(path.read_text())["format"] == "mko-model"


def test_a_real_capture_calibrated_on_itself(repo, generic):
    trial = mko.read_c3d(repo / "tests/data/c3d/walking_Marche.c3d", lab_rotation=["x:-90"])
    with pytest.warns(mko.MkoWarning, match="not in the model") as caught:
        model, report = mko.calibrate(generic, trial.positions, trial.marker_names)
    # (a user's walk) the report left out the set-up's warnings that were raised
    assert [str(w.message) for w in caught if issubclass(w.category, mko.MkoWarning)] == report["warnings"]
    assert any("13 trial marker(s) not in the model" in w for w in report["warnings"])
    # CusToM's geometric calibration reaches 11.5 mm on this capture
    assert report["rms_before_m"] > 0.03 and report["rms_after_m"] < 0.0115
    res = mko.solve(model, trial.positions, trial.marker_names)
    assert abs(np.mean(res.reconstruction_rms_m) - report["rms_after_m"]) < 1e-9


def test_errors_are_typed(generic):
    rom = mko.synthesize(generic, "rom", frames=50).trial
    with pytest.raises(mko.ShapeError):
        mko.calibrate(generic, rom.positions[:, :, :2], rom.marker_names)
    with pytest.raises(mko.TrialError, match="markers are missing"):
        mko.calibrate(generic, rom.positions[:, :10], rom.marker_names[:10])
    with pytest.raises(mko.SettingsError):
        mko.calibrate(generic, rom.positions, rom.marker_names, frames=0)
    with pytest.raises(mko.SettingsError):
        mko.calibrate(generic, rom.positions, rom.marker_names, noise_mm=-1.0)
    with pytest.raises(mko.SettingsError):
        mko.synthetic_subject(generic, spread=0.7)
    # the page's path is checked before any work, as the CLI checks it
    with pytest.raises(mko.SettingsError, match=r"\.html"):
        mko.calibrate(generic, rom.positions, rom.marker_names, html="calibration.txt")
    with pytest.raises(mko.SettingsError, match="does not exist"):
        mko.calibrate(generic, rom.positions, rom.marker_names, html="/no/such/folder/c.html")


def test_an_array_error_names_the_array(generic):
    # (noticed in the review of the infinite-position fix) an infinite value in the static trial
    # was reported as the "trial", as one in the capture was: the two are now told apart
    rom = mko.synthesize(generic, "rom", frames=50).trial
    still = mko.synthesize(generic, "static", frames=5).trial
    bad = still.positions.copy()
    bad[2, 4, 1] = np.inf
    with pytest.raises(mko.ShapeError, match=r"^static trial: marker positions.*frame 3"):
        mko.calibrate(generic, rom.positions, rom.marker_names, static_positions=bad)
    bad = rom.positions.copy()
    bad[7, 0, 0] = np.inf
    with pytest.raises(mko.ShapeError, match=r"^capture: marker positions.*frame 8"):
        mko.calibrate(generic, bad, rom.marker_names, static_positions=still.positions)


def test_calibrate_from_an_opensim_scale_setup(repo):
    # OpenSim's own Scale setup of Gait2392's subject01: the static trial (1 to 2 s of it) and
    # the segments' factors (OpenSim's measurements and manual factors) come from the setup;
    # the marker set is the model's to load (a warning says so)
    d = repo / "tests/data/opensim/gait2392"
    generic = mko.Model.load(d / "gait2392_simbody.osim", markerset=d / "gait2392_Scale_MarkerSet.xml")
    with pytest.warns(mko.MkoWarning) as caught:
        model, report = mko.calibrate(generic, setup=d / "subject01_Setup_Scale.xml", threads=2)
    said = [str(w.message) for w in caught]
    assert any("marker set" in w and "Model.load" in w for w in said), said
    assert report["static_frames"] == 61 and report["capture_frames"] == 61
    scales = {g["name"]: g["scale"] for g in report["segments"] if g["given"]}
    # OpenSim 4.6's ScaleTool on these files: pelvis and torso measured, femur and tibia manual
    assert scales["pelvis"] == pytest.approx(1.0245770378331935, abs=1e-9)
    assert scales["torso"] == pytest.approx(1.0797198918295747, abs=1e-9)
    assert scales["femur_r"] == pytest.approx(1.14724, abs=1e-9)
    # the walk fits at least as well as with the model OpenSim's Scale tool made from the setup
    walk = mko.read_trc(d / "subject01_walk1.trc")
    ours = np.mean(mko.solve(model, walk.positions, walk.marker_names).reconstruction_rms_m)
    scaled = mko.Model.load(d / "subject01_simbody.osim")
    with pytest.warns(mko.MkoWarning):
        theirs = np.mean(mko.solve(scaled, walk.positions, walk.marker_names).reconstruction_rms_m)
    assert ours < 1.01 * theirs
    # a static trial from arrays replaces the setup's, and needs its names without a capture
    still = mko.read_trc(d / "subject01_static.trc")
    with pytest.raises(mko.SettingsError, match="static_marker_names"):
        mko.calibrate(generic, static_positions=still.positions)
    with pytest.raises(mko.SettingsError, match="give the capture"):
        mko.calibrate(generic)
    with pytest.raises(mko.SettingsError, match="marker_names"):
        mko.calibrate(generic, walk.positions)


def test_a_static_trial_alone_with_an_ik_setup_takes_its_times(repo):
    # (review) without a capture the static trial is the capture, and an IK setup selects its
    # frames by time: its times were refused ("the capture's") while the setup asked for them
    d = repo / "tests/data/opensim/gait2392"
    model = mko.Model.load(d / "subject01_simbody.osim")
    walk = mko.read_trc(d / "subject01_walk1.trc")
    with pytest.warns(mko.MkoWarning):
        _, report = mko.calibrate(
            model,
            static_positions=walk.positions,
            static_marker_names=walk.marker_names,
            times=walk.times,
            setup=d / "subject01_Setup_IK.xml",
            frames=20,
            threads=2,
        )
    # the setup's 0.5 to 2.5 s of the walk is the capture; the static trial all of it
    assert report["capture_frames"] == 121 and report["static_frames"] == 151
    with pytest.raises(mko.ShapeError, match="times"):
        mko.calibrate(model, static_positions=walk.positions, static_marker_names=walk.marker_names,
                      times=walk.times[:10], setup=d / "subject01_Setup_IK.xml")
