//! Malformed OpenSim models, IK setups, TRC and C3D files give clear errors, never a panic; the
//! parsers are fuzzed (bounded proptest runs on mutated real files).

use std::path::Path;

use mko_core::io::c3d::{inspect_c3d, parse_c3d};
use mko_core::io::ik_setup::parse_ik_setup;
use mko_core::io::osim::parse_osim;
use mko_core::io::parse_model;
use mko_core::io::scale_setup::{parse_scale_setup, read_scale_setup, ScalingStep};
use mko_core::io::stream::FrameLine;
use mko_core::io::trc::parse_trc;
use mko_core::Model;
use mko_tests::{repo, test_data};
use proptest::prelude::*;

fn osim_text() -> String {
    std::fs::read_to_string(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap()
}

fn osim_error(text: &str) -> String {
    let p = Path::new("bad.osim");
    match parse_osim(text, p) {
        Ok(spec) => match Model::build(spec) {
            Ok(_) => panic!("accepted a malformed model"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_osim_files() {
    let good = osim_text();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("truncated", good[..good.len() / 2].to_string(), vec!["bad.osim", "not well-formed XML"]),
        (
            "wrong type",
            good.replacen("<range>-2.0943950999999998 0.17453293</range>", "<range>low high</range>", 1),
            vec!["line", "`low high` is not a list of numbers"],
        ),
        (
            "unknown frame",
            good.replacen(
                "<socket_parent_frame>femur_r_offset</socket_parent_frame>",
                "<socket_parent_frame>femur_x_offset</socket_parent_frame>",
                1,
            ),
            vec!["line", "unknown frame `femur_x_offset`"],
        ),
        (
            "marker without location",
            good.replacen("<location>0.12048792 0.30716102000000001 -0.0032541499999999999</location>", "", 1),
            vec!["Marker `Sternum`", "missing <location>"],
        ),
        (
            "unsupported joint",
            good.replacen("<CustomJoint name=\"knee_r\">", "<EllipsoidJoint name=\"knee_r\">", 1).replacen(
                "</CustomJoint>\n\t\t\t\t<CustomJoint name=\"ankle_r\">",
                "</EllipsoidJoint>\n\t\t\t\t<CustomJoint name=\"ankle_r\">",
                1,
            ),
            vec!["joint type <EllipsoidJoint>", "knee_r"],
        ),
        (
            "an OpenSim 4 layout under an OpenSim 3 version",
            good.replacen("Version=\"40000\"", "Version=\"30000\"", 1),
            vec!["line 2", "version 30000", "<JointSet>"],
        ),
        (
            "older than OpenSim 2",
            good.replacen("Version=\"40000\"", "Version=\"10901\"", 1),
            vec!["older than OpenSim 2"],
        ),
        (
            // a second definition of a body was silently merged into the first
            "duplicate body",
            {
                let i = good.find("<Body name=\"tibia_r\">").unwrap();
                let j = i + good[i..].find("</Body>").unwrap() + "</Body>".len();
                format!("{}\n{}{}", &good[..j], &good[i..j], &good[j..])
            },
            vec!["line", "body `tibia_r` is defined twice (first at line"],
        ),
        ("not opensim", "<?xml version=\"1.0\"?><Foo/>".to_string(), vec!["expected <OpenSimDocument>"]),
        (
            "unknown function",
            good.replacen("<SimmSpline>", "<StepFunction>", 1).replacen("</SimmSpline>", "</StepFunction>", 1),
            vec!["<StepFunction>", "not supported"],
        ),
        (
            // (a regression: the recursion over nested functions exhausted the stack)
            "nested multipliers",
            good.replacen("<SimmSpline>", &"<MultiplierFunction><function>".repeat(50_000), 1).replacen(
                "</SimmSpline>",
                &"</function></MultiplierFunction>".repeat(50_000),
                1,
            ),
            vec!["bad.osim", "MultiplierFunction nested more than 16 deep"],
        ),
    ];
    for (name, text, words) in cases {
        let e = osim_error(&text);
        for w in words {
            assert!(e.contains(w), "{name}: `{e}` lacks `{w}`");
        }
    }
}

#[test]
fn malformed_ik_setups() {
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_Setup_IK.xml")).unwrap();
    let p = Path::new("setup.xml");
    let err = |t: &str| parse_ik_setup(t, p).unwrap_err().to_string();
    // (a user's walk) a truncated file was reported at line 1: now at its last line
    let cut = &good[..good.len() / 3];
    let last = cut.trim_end().lines().count();
    let e = err(cut);
    assert!(e.contains(&format!("line {last}: not well-formed XML: the file ends before")) && last > 1, "{e}");
    let osim = osim_text();
    let cut = &osim[..osim.find("</Model>").unwrap()];
    let e = osim_error(cut);
    let last = cut.trim_end().lines().count();
    assert!(e.contains(&format!("line {last}: ")) && e.contains("(truncated?)"), "{e}");
    assert!(err(&good.replacen("<weight>1</weight>", "<weight>heavy</weight>", 1))
        .contains("`heavy`, expected a finite number"));
    assert!(err(&good.replacen("<time_range> 0.5 2.5</time_range>", "<time_range>2.5 0.5</time_range>", 1))
        .contains("two increasing times"));
    assert!(err(&good.replacen("<value_type>default_value<", "<value_type>guess<", 1)).contains("`guess`"));
    assert!(err("<OpenSimDocument/>").contains("no <InverseKinematicsTool>"));
    // a task naming a coordinate the model lacks
    let m = mko_core::io::load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
    let s = parse_ik_setup(
        &good.replacen("IKCoordinateTask name=\"subtalar_angle_r\"", "IKCoordinateTask name=\"wing_angle\"", 1),
        p,
    )
    .unwrap();
    assert!(s.coordinate_tasks(&m, p, &[0.5]).unwrap_err().to_string().contains("wing_angle"));
    // from_file without a coordinate file
    let s = parse_ik_setup(&good.replacen("<value_type>default_value<", "<value_type>from_file<", 1), p).unwrap();
    assert!(s.coordinate_tasks(&m, p, &[0.5]).unwrap_err().to_string().contains("no <coordinate_file>"));
    // a coordinate file without rows, or whose times go back, cannot be interpolated
    let dir = mko_tests::scratch("coordinate-file");
    let header = "Coordinates\nendheader\ntime\tknee_angle_l\n";
    for (name, rows, says) in [
        ("empty.mot", "", "holds no rows"),
        ("back.mot", "0.0\t1.0\n0.2\t2.0\n0.1\t3.0\n", "time of row 3 (0.1 s) is before the previous row's"),
    ] {
        let file = dir.join(name);
        std::fs::write(&file, format!("{header}{rows}")).unwrap();
        let text = good
            .replacen(
                "<coordinate_file></coordinate_file>",
                &format!("<coordinate_file>{}</coordinate_file>", file.display()),
                1,
            )
            .replacen("<value_type>default_value<", "<value_type>from_file<", 1)
            .replacen("IKCoordinateTask name=\"subtalar_angle_r\"", "IKCoordinateTask name=\"knee_angle_l\"", 1);
        let e = parse_ik_setup(&text, p).unwrap().coordinate_tasks(&m, p, &[0.5]).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(says), "{e}");
    }
}

/// OpenSim's own Scale setup of Gait2392's subject01 (opensim-models), as OpenSim reads it:
/// the static trial and its time range from `<MarkerPlacer>`, the marker set and the generic
/// model from `<GenericModelMaker>`, the placer's tasks; what mko does not use counted.
#[test]
fn scale_setups_read_as_opensim_writes_them() {
    let path = test_data("opensim/gait2392/subject01_Setup_Scale.xml");
    let s = read_scale_setup(&path).unwrap();
    let dir = path.parent().unwrap();
    assert_eq!(s.placer.marker_file.as_deref(), Some(dir.join("subject01_static.trc").as_path()));
    assert_eq!(s.placer.time_range, Some((1.0, 2.0)));
    assert_eq!(s.marker_set_file.as_deref(), Some(dir.join("gait2392_Scale_MarkerSet.xml").as_path()));
    assert_eq!(s.model_file.as_deref(), Some(dir.join("gait2392_simbody.osim").as_path()));
    assert_eq!(s.output_model_file.as_deref(), Some(dir.join("subject01_simbody.osim").as_path()));
    assert_eq!(s.placer.marker_tasks.len(), 39);
    assert!(s.placer.marker_tasks.iter().all(|t| t.apply));
    let asis = s.placer.marker_tasks.iter().find(|t| t.name == "R.ASIS").unwrap();
    assert_eq!(asis.weight, 1000.0);
    assert_eq!(s.placer.coordinate_tasks.len(), 5);
    assert_eq!(s.scaling_order, [ScalingStep::Measurements, ScalingStep::Manual]);
    assert_eq!(s.scaler_time_range, Some((1.0, 2.0)));
    let names: Vec<&str> = s.measurements.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["torso", "pelvis", "thigh", "shank", "foot"]);
    let thigh = &s.measurements[2];
    assert_eq!(thigh.pairs, [("R.ASIS".into(), "R.Knee.Lat".into()), ("L.ASIS".into(), "L.Knee.Lat".into())]);
    let bodies: Vec<&str> = thigh.bodies.iter().map(|(b, _)| b.as_str()).collect();
    assert_eq!(bodies, ["femur_r", "femur_l", "patella_r", "patella_l"]);
    assert!(thigh.bodies.iter().all(|(_, axes)| *axes == [true; 3]));
    let manual: Vec<(&str, f64)> = s.manual_scales.iter().map(|m| (m.body.as_str(), m.factors[1])).collect();
    assert_eq!(manual, [("femur_r", 1.14724), ("femur_l", 1.14724), ("tibia_r", 0.988523), ("tibia_l", 0.988523)]);
    let unused = s.unused().join("; ");
    assert!(unused.contains("subject01_simbody.osim"), "{unused}");

    let good = std::fs::read_to_string(&path).unwrap();
    let p = Path::new("scale.xml");
    let read = |t: &str| parse_scale_setup(t, p);
    let err = |t: &str| read(t).unwrap_err().to_string();
    // a placer without a marker file takes the scaler's, and its time range
    let placer_at = good.find("<MarkerPlacer").unwrap();
    let mut no_file = good.clone();
    let at = placer_at + no_file[placer_at..].find("<marker_file>").unwrap();
    let end = at + no_file[at..].find("</marker_file>").unwrap() + "</marker_file>".len();
    no_file.replace_range(at..end, "<marker_file>Unassigned</marker_file>");
    let t = placer_at + no_file[placer_at..].find("<time_range>").unwrap();
    let t_end = t + no_file[t..].find("</time_range>").unwrap() + "</time_range>".len();
    no_file.replace_range(t..t_end, "<time_range> -1 -1</time_range>");
    let s = read(&no_file).unwrap();
    assert_eq!(s.placer.marker_file.as_deref(), Some(Path::new("subject01_static.trc")));
    assert_eq!(s.placer.time_range, Some((1.0, 2.0)));
    // an unapplied placer's tasks weigh nothing (its trial still says where the subject stood)
    let mut off = good.clone();
    let a = placer_at + off[placer_at..].find("<apply> true </apply>").unwrap();
    off.replace_range(a..a + "<apply> true </apply>".len(), "<apply> false </apply>");
    let s = read(&off).unwrap();
    assert!(s.placer.marker_tasks.is_empty() && s.placer.coordinate_tasks.is_empty());
    assert!(s.placer.marker_file.is_some() && s.placer.time_range.is_some());
    // errors name the line and what was expected
    let bad_range = good.replacen("1.00000000       2.00000000 </time_range>", "2 1 </time_range>", 1);
    assert_ne!(bad_range, good);
    let e = err(&bad_range);
    assert!(e.contains("scale.xml") && e.contains("line ") && e.contains("two increasing times"), "{e}");
    let e = err(&good.replacen("<weight>       1.00000000 </weight>", "<weight>heavy</weight>", 1));
    assert!(e.contains("`heavy`, expected a finite number"), "{e}");
    let e = err(&good.replacen("<apply> true </apply>", "<apply> maybe </apply>", 1));
    assert!(e.contains("`maybe`, expected true or false"), "{e}");
    // the scaler's parts: a pair of one marker, an unknown axis or step, a bad factor
    let e = err(&good.replacen("<markers> V.Sacral Top.Head </markers>", "<markers> V.Sacral </markers>", 1));
    assert!(e.contains("measurement `torso`") && e.contains("names 1 marker(s), expected 2"), "{e}");
    let e = err(&good.replacen("<axes> X Y Z </axes>", "<axes> X W </axes>", 1));
    assert!(e.contains("axis `W`"), "{e}");
    let e = err(&good.replacen(
        "<scaling_order> measurements manualScale </scaling_order>",
        "<scaling_order> measurements guesses </scaling_order>",
        1,
    ));
    assert!(e.contains("`guesses`") && e.contains("line "), "{e}");
    let e = err(&good.replacen(
        "<scales>       1.14724000       1.14724000       1.14724000 </scales>",
        "<scales> 1.1 -2 </scales>",
        1,
    ));
    assert!(e.contains("femur_r") && e.contains("three positive factors"), "{e}");
    let e = err(&good.replacen(
        "<scales>       1.14724000       1.14724000       1.14724000 </scales>",
        "<scales> 1.1 abc 1.2 </scales>",
        1,
    ));
    assert!(e.contains("femur_r") && e.contains("`1.1 abc 1.2`"), "{e}");
    let e = err(&good.replacen("<segment> femur_r </segment>", "<segment></segment>", 1));
    assert!(e.contains("without a <segment>") && e.contains("line "), "{e}");
    let e = err(&good.replacen("<BodyScale name=\"torso\">", "<BodyScale>", 1));
    assert!(e.contains("measurement `torso`") && e.contains("<BodyScale> without a name"), "{e}");
    // an unapplied scaler scales nothing
    let a = good.find("<ModelScaler").unwrap();
    let mut off = good.clone();
    let at = a + off[a..].find("<apply> true </apply>").unwrap();
    off.replace_range(at..at + "<apply> true </apply>".len(), "<apply> false </apply>");
    let s = read(&off).unwrap();
    assert!(s.scaling_order.is_empty() && s.measurements.is_empty() && s.manual_scales.is_empty());
    // each tool's reader points to the other's command
    let ik = std::fs::read_to_string(test_data("opensim/gait2392/subject01_Setup_IK.xml")).unwrap();
    let e = err(&ik);
    assert!(e.contains("no <ScaleTool>") && e.contains("mko solve --setup"), "{e}");
    let e = parse_ik_setup(&good, p).unwrap_err().to_string();
    assert!(e.contains("Scale setup") && e.contains("mko calibrate --setup"), "{e}");
}

const C3D_FILES: [&str; 4] =
    ["walking_Marche.c3d", "sidestep_ChgtDirection04.c3d", "biobuddy_static.c3d", "pyomeca_markers_analogs.c3d"];

fn c3d_bytes(name: &str) -> Vec<u8> {
    std::fs::read(test_data(&format!("c3d/{name}"))).unwrap()
}

#[test]
fn malformed_c3d_files() {
    let p = Path::new("bad.c3d");
    for name in C3D_FILES {
        let good = c3d_bytes(name);
        for bytes in [&good[..good.len() / 2], &good[..600], &good[..good.len() - 1], &[][..], b"not a c3d file at all"]
        {
            let e = parse_c3d(bytes, p).unwrap_err().to_string();
            assert!(e.contains("bad.c3d"), "{name}: {e}");
        }
        // cut at every block boundary of the header and parameter section, and through the data
        for cut in (0..good.len()).step_by(512).take(24).chain((1..16).map(|k| k * good.len() / 16)) {
            if let Err(e) = parse_c3d(&good[..cut], p) {
                assert!(e.to_string().starts_with("bad.c3d: "), "{name} cut at {cut}: {e}");
            }
        }
    }
}

/// Flips bits (half of them in the header and parameter blocks, where they change the layout)
/// and truncates.
fn flip_bits(base: &[u8], flips: &[(usize, u8)], truncate: Option<usize>) -> Vec<u8> {
    let mut b = base.to_vec();
    for (k, &(i, bit)) in flips.iter().enumerate() {
        let span = if k % 2 == 0 { b.len().min(6 * 512) } else { b.len() };
        if span > 0 {
            b[i % span] ^= 1 << (bit % 8);
        }
    }
    if let Some(t) = truncate {
        b.truncate(t % (b.len() + 1));
    }
    b
}

fn mutate(base: &[u8], cuts: &[(usize, u8)], truncate: Option<usize>) -> Vec<u8> {
    let mut b = base.to_vec();
    for &(i, v) in cuts {
        if !b.is_empty() {
            let k = i % b.len();
            b[k] = v & 0x7f; // stay ASCII so the text parsers see most mutations
        }
    }
    if let Some(t) = truncate {
        b.truncate(t % (b.len() + 1));
    }
    b
}

/// Regression: CI's fuzz run found these flips in biobuddy_static.c3d's parameters (ANALOG:RATE
/// far above POINT:RATE) overflowing the analog samples per frame, a panic in a debug build.
#[test]
fn c3d_huge_analog_rate_is_an_error_not_an_overflow() {
    let flips =
        [(2242882543657556523, 0), (2, 0), (59482527580, 46), (3994579412025855310, 230), (15128574033506704332, 110)];
    let bytes = flip_bits(&c3d_bytes(C3D_FILES[2]), &flips, Some(8389449373958006497));
    let p = Path::new("f.c3d");
    let errors: Vec<_> = [parse_c3d(&bytes, p).err(), inspect_c3d(&bytes, p).err()].into_iter().flatten().collect();
    assert!(!errors.is_empty(), "the corrupt file was read");
    for e in errors {
        assert!(e.to_string().starts_with("f.c3d: "), "{e}");
    }
}

/// Cases a fuzz test runs: 48, or `MKO_FUZZ_CASES` for a longer campaign (each CI run draws new
/// inputs; before a release, `MKO_FUZZ_CASES=300000 cargo test --test parser_defects fuzz`).
fn fuzz_cases() -> u32 {
    std::env::var("MKO_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn fuzz_parsers_never_panic(cuts in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..12), truncate in proptest::option::of(any::<usize>())) {
        let osim = osim_text();
        let m = mutate(osim.as_bytes(), &cuts, truncate);
        if let Ok(t) = std::str::from_utf8(&m) {
            if let Ok(spec) = parse_osim(t, Path::new("f.osim")) {
                let _ = Model::build(spec);
            }
        }
        let setup = std::fs::read(test_data("opensim/gait2392/subject01_Setup_IK.xml")).unwrap();
        if let Ok(t) = String::from_utf8(mutate(&setup, &cuts, truncate)) {
            let _ = parse_ik_setup(&t, Path::new("f.xml"));
        }
        let scale = std::fs::read(test_data("opensim/gait2392/subject01_Setup_Scale.xml")).unwrap();
        if let Ok(t) = String::from_utf8(mutate(&scale, &cuts, truncate)) {
            let _ = parse_scale_setup(&t, Path::new("f.xml"));
        }
        let trc = std::fs::read(test_data("opensim/gait2392/subject01_walk1.trc")).unwrap();
        if let Ok(t) = String::from_utf8(mutate(&trc, &cuts, truncate)) {
            let _ = parse_trc(&t, Path::new("f.trc"));
        }
        // the same text streamed, a line at a time, as `mko track` reads it: TRC rows and
        // plain lines (time and the rows' coordinates)
        if let Ok(t) = String::from_utf8(mutate(&trc, &cuts, truncate)) {
            let good = String::from_utf8(trc.clone()).unwrap();
            let lines: Vec<&str> = good.lines().collect();
            let header = mko_core::io::trc::parse_trc_header(&lines, Path::new("stdin")).unwrap();
            let rows = FrameLine::Trc(header.clone());
            let plain = FrameLine::plain(header.marker_names.len(), "mm").unwrap();
            let mut p = vec![0.0; 3 * header.marker_names.len()];
            for line in t.lines() {
                if let Ok(Some(time)) = rows.parse(line, &mut p) {
                    prop_assert!(time.is_finite());
                }
                let words: String = line.split('\t').skip(1).collect::<Vec<_>>().join(" ");
                if let Ok(Some(time)) = plain.parse(&words, &mut p) {
                    prop_assert!(time.is_finite() && p.iter().all(|v| !v.is_infinite()));
                }
            }
        }
        let json = std::fs::read(repo().join("models/upperlimb67.json")).unwrap();
        if let Ok(t) = String::from_utf8(mutate(&json, &cuts, truncate)) {
            let _ = parse_model(&t, Path::new("f.json"));
        }
        let c3d = std::fs::read(test_data("c3d/sidestep_ChgtDirection04.c3d")).unwrap();
        let _ = parse_c3d(&mutate(&c3d, &cuts, truncate), Path::new("f.c3d"));
    }

    #[test]
    fn fuzz_c3d_bit_flips_never_panic(file in 0..4usize, flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..16), truncate in proptest::option::of(any::<usize>())) {
        let bytes = flip_bits(&c3d_bytes(C3D_FILES[file]), &flips, truncate);
        let p = Path::new("f.c3d");
        match parse_c3d(&bytes, p) {
            Ok(t) => prop_assert_eq!(t.positions.len(), t.frames() * t.marker_names.len() * 3),
            Err(e) => prop_assert!(e.to_string().starts_with("f.c3d: "), "{}", e),
        }
        if let Err(e) = inspect_c3d(&bytes, p) {
            prop_assert!(e.to_string().starts_with("f.c3d: "), "{}", e);
        }
    }
}

/// Regression: `mko inspect` read a TRC's first frame number unchecked, and its last frame
/// number (first + frames - 1) overflowed for one near 2^64.
#[test]
fn trc_inspect_with_a_huge_frame_number() {
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_walk1.trc")).unwrap();
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let first = lines.iter().skip(5).position(|l| !l.trim().is_empty()).unwrap() + 5;
    let rest = lines[first].split_once('\t').unwrap().1.to_string();
    lines[first] = format!("{}\t{rest}", u64::MAX);
    let dir = mko_tests::scratch("inspect-frame");
    let path = dir.join("big.trc");
    std::fs::write(&path, lines.join("\n")).unwrap();
    let info = mko_core::io::inspect::inspect_trial(&path).unwrap();
    assert_eq!((info.first_frame as u64, info.last_frame as u64, info.frames), (u64::MAX, u64::MAX, 151));
}

/// Every TRC header value replaced by extreme numbers: an error naming the file (or, for
/// fields mko does not read, the trial), never a panic or an abort.
#[test]
fn trc_header_values_at_extremes() {
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_walk1.trc")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let fields = lines[2].split('\t').count();
    let extremes = ["1e308", "-1", "NaN", "inf", "-inf", "18446744073709551616", "0", "1e15", "0.5", "", "x"];
    for k in 0..fields {
        for v in extremes {
            let mut values: Vec<&str> = lines[2].split('\t').collect();
            values[k] = v;
            let row = values.join("\t");
            let text = [&lines[..2], &[row.as_str()], &lines[3..]].concat().join("\n");
            match parse_trc(&text, Path::new("x.trc")) {
                Ok(t) => assert_eq!(t.frames(), 151, "field {k} = `{v}`"),
                Err(e) => assert!(e.to_string().starts_with("x.trc:"), "field {k} = `{v}`: {e}"),
            }
        }
    }
}

/// Regression: a TRC header's NumFrames sized the buffers before the rows were counted, so
/// 1e15 aborted the process (an allocation of 8e15 bytes) instead of an error.
#[test]
fn trc_huge_num_frames_is_an_error_not_an_abort() {
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_walk1.trc")).unwrap();
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let mut values: Vec<String> = lines[2].split('\t').map(String::from).collect();
    values[2] = "1000000000000000".into();
    lines[2] = values.join("\t");
    let e = parse_trc(&lines.join("\n"), Path::new("huge.trc")).unwrap_err().to_string();
    assert!(e.starts_with("huge.trc: ") && e.contains("NumFrames 1000000000000000 but 151 frames"), "{e}");
}

#[test]
fn trc_header_values_padded_with_extra_tabs() {
    // OpenSim's Rajagopal captures write `100.0\t\t  100.0\t\t    238\t\t ...` under the keys;
    // OpenSim reads them, so must mko
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_walk1.trc")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let padded_values = lines[2].split('\t').map(|v| format!("  {v}")).collect::<Vec<_>>().join("\t\t");
    let padded = [&lines[..2], &[padded_values.as_str()], &lines[3..]].concat().join("\n");
    let (a, b) = (parse_trc(&good, Path::new("a.trc")).unwrap(), parse_trc(&padded, Path::new("b.trc")).unwrap());
    assert_eq!((b.rate, b.frames(), &b.marker_names), (a.rate, a.frames(), &a.marker_names));
    assert_eq!(a.positions, b.positions);
    // (a user's walk) inspect read the padded header's units by position: `238`, the frame count
    let d = mko_tests::scratch("padded");
    std::fs::write(d.join("padded.trc"), &padded).unwrap();
    assert_eq!(mko_core::io::inspect::inspect_trial(d.join("padded.trc")).unwrap().units, "mm");
}

/// Model files with one number at an extreme (1e308, -1e308, 0, 1e6, tiny), at about 24 places
/// spread over each paper model: refused with an error naming the file, or built and solved (3
/// frames of the shipped model's synthetic motion, LM and SQP) with every frame either solved with
/// finite coordinates or reported unsolved with NaN rows; never a panic.
#[test]
fn model_numbers_at_extremes_are_refused_or_solved_never_a_panic() {
    use mko_core::trial::{solve_trial, Method, SolveSettings};
    for (name, motion) in
        [("upperlimb67", mko_core::synth::SynthMotion::Throw), ("fullbody47", mko_core::synth::SynthMotion::Rom)]
    {
        let text = std::fs::read_to_string(repo().join(format!("models/{name}.json"))).unwrap();
        let good = parse_model(&text, Path::new("m.json")).unwrap();
        let settings =
            mko_core::synth::SynthSettings { motion, frames: 3, noise_mm: 1.0, seed: 1, ..Default::default() };
        let positions = mko_core::synth::synthesize(&good, &settings).unwrap().trial.positions;
        let spans = json_number_spans(&text);
        let extremes = ["1e308", "-1e308", "0", "1e6", "1e-300"];
        // (how many solves of edited models ran, two methods each: most edits build)
        let mut runs = 0;
        for (k, &(start, end)) in spans.iter().step_by((spans.len() / 24).max(1)).enumerate() {
            let v = extremes[k % extremes.len()];
            let edited = format!("{}{v}{}", &text[..start], &text[end..]);
            let what = format!("{name}: `{}` at byte {start} as {v}", &text[start..end]);
            let m = match parse_model(&edited, Path::new("m.json")) {
                Ok(m) => m,
                Err(e) => {
                    assert!(e.to_string().starts_with("m.json"), "{what}: {e}");
                    continue;
                }
            };
            for method in [Method::Lm, Method::Sqp] {
                let Ok(r) = solve_trial(&m, &positions, &SolveSettings::new(method), None) else { continue };
                runs += 1;
                let n = m.nq();
                for (f, report) in r.frames.iter().enumerate() {
                    let row = &r.q[f * n..(f + 1) * n];
                    let ok = if report.status.is_solved() {
                        row.iter().all(|v| v.is_finite())
                    } else {
                        row.iter().all(|v| v.is_nan())
                    };
                    assert!(ok, "{what}, {method:?}, frame {f}: {:?} with {row:?}", report.status);
                }
            }
        }
        assert!(runs >= 40, "{name}: only {runs} of 50 solves of edited models ran (48 when written)");
    }
}

/// Byte spans of the JSON numbers in `text` (outside strings).
fn json_number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let (mut out, mut i, mut in_string) = (Vec::new(), 0, false);
    while i < b.len() {
        let c = b[i];
        if in_string {
            if c == b'\\' {
                i += 1;
            } else if c == b'"' {
                in_string = false;
            }
            i += 1;
        } else if c == b'"' {
            in_string = true;
            i += 1;
        } else if c == b'-' || c.is_ascii_digit() {
            let start = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'+' | b'-')) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn writers_take_only_their_own_extension_and_leave_another_file_alone() {
    // (noticed at a review) Python's `res.to_csv("trial.trc")` and `Model.save("x.osim")` wrote
    // over the user's file in the wrong format: the core writers check the extension first
    let m = mko_tests::model("upperlimb67");
    let trial = mko_core::io::read_trial(repo().join("models/trials/upperlimb67_throw.trc")).unwrap();
    let dir = mko_tests::scratch("writers");
    let (times, q) = (vec![0.0], m.coordinates().iter().map(|_| 0.0).collect::<Vec<_>>());
    type Write<'a> = &'a dyn Fn(&Path) -> mko_core::Result<()>;
    let cases: [(&str, Write); 4] = [
        ("trial.trc", &|p| mko_core::io::write_csv(&m, &times, &q, p)),
        ("coordinates.csv", &|p| mko_core::io::write_mot(&m, &times, &q, p).map(|_| ())),
        ("model.osim", &|p| mko_core::io::save_model(m.spec(), p)),
        ("trial.csv", &|p| mko_core::io::trc::write_trc(&trial, p)),
    ];
    for (name, write) in cases {
        let p = dir.join(name);
        std::fs::write(&p, "the user's file\n").unwrap();
        let e = write(&p).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("expected a ."), "{name}: {e}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "the user's file\n", "{name}");
    }
    mko_core::io::write_csv(&m, &times, &q, dir.join("q.CSV")).unwrap();
    mko_core::io::write_mot(&m, &times, &q, dir.join("q.sto")).unwrap();
}

#[test]
fn opensim_booleans_read_in_any_case() {
    // OpenSim 4.6 reads a boolean's True, TRUE, False, 1 and 0 (mko refused all but lowercase
    // true/false, or read isEnforced False as true): an IK task's <apply>, a coordinate's
    // <locked>
    let good = std::fs::read_to_string(test_data("opensim/gait2392/subject01_Setup_IK.xml")).unwrap();
    let p = Path::new("setup.xml");
    let first = |text: &str| parse_ik_setup(text, p).unwrap().marker_tasks[0].apply;
    assert!(first(&good));
    for (v, apply) in [("False", false), ("FALSE", false), ("0", false), ("True", true), ("1", true)] {
        assert_eq!(first(&good.replacen("<apply>true</apply>", &format!("<apply>{v}</apply>"), 1)), apply, "{v}");
    }
    assert!(parse_ik_setup(&good.replacen("<apply>true</apply>", "<apply>yes</apply>", 1), p)
        .unwrap_err()
        .to_string()
        .contains("<apply> is `yes`, expected true or false"));
    let osim = osim_text();
    let locked = |text: &str| {
        let spec = parse_osim(text, Path::new("m.osim")).unwrap();
        spec.coordinates.iter().filter(|c| c.locked).count()
    };
    assert_eq!(locked(&osim), 0);
    assert_eq!(locked(&osim.replacen("<locked>false</locked>", "<locked>TRUE</locked>", 2)), 2);
    assert_eq!(locked(&osim.replacen("<locked>false</locked>", "<locked>False</locked>", 2)), 0);
}
