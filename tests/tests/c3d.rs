//! The C3D reader: every vendored capture, and tiny files written here for each processor type
//! (Intel, DEC, MIPS) and storage (integer, float) read back to known values.

use std::path::Path;

use mko_core::io::c3d::{inspect_c3d, parse_c3d, Processor};
use mko_core::io::read_trial;
use mko_tests::test_data;

#[test]
fn every_vendored_capture_reads_with_its_frames_rate_and_markers() {
    // (file, frames, rate, points, first frame, analog channels, analog rate)
    let cases = [
        ("sidestep_ChgtDirection04.c3d", 203, 200.0, 59, 249, 35, 1000.0),
        ("walking_Marche.c3d", 217, 200.0, 53, 508, 41, 1000.0),
        ("biobuddy_static.c3d", 138, 100.0, 49, 1164, 20, 2000.0),
        ("pyomeca_markers_analogs.c3d", 580, 100.0, 51, 1, 38, 2000.0),
    ];
    for (name, frames, rate, points, first, analogs, analog_rate) in cases {
        let path = test_data(&format!("c3d/{name}"));
        let t = read_trial(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((t.frames(), t.rate, t.marker_names.len()), (frames, rate, points), "{name}");
        assert_eq!(t.positions.len(), frames * points * 3, "{name}");
        assert!((t.times[0] - (first - 1) as f64 / rate).abs() < 1e-12, "{name}: first time {}", t.times[0]);
        // metres: a standing person's markers span about 1.5 m in height (Z up)
        let z: Vec<f64> = t.positions.chunks(3).map(|p| p[2]).filter(|v| !v.is_nan()).collect();
        let span = z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
        assert!(span > 0.8 && span < 2.5, "{name}: height span {span} m");
        let bytes = std::fs::read(&path).unwrap();
        let (info, gaps) = inspect_c3d(&bytes, &path).unwrap();
        assert_eq!((info.processor, info.float), (Processor::Intel, true), "{name}");
        assert_eq!((info.analog_channels, info.analog_rate, info.first_frame), (analogs, analog_rate, first), "{name}");
        let nan_points = t.positions.chunks(3).filter(|p| p[0].is_nan()).count();
        assert_eq!(gaps.iter().sum::<usize>(), nan_points, "{name}");
    }
}

#[test]
fn biobuddy_float_data_with_a_scale_unlike_the_header() {
    // POINT:SCALE is -0.0539 (float data) while the header says 1.0: the parameter wins
    let t = read_trial(test_data("c3d/biobuddy_static.c3d")).unwrap();
    assert!(t.positions.iter().all(|v| v.is_finite()), "a static trial without gaps");
    assert_eq!(&t.marker_names[..3], ["HV", "OCC", "LTEMP"]);
}

#[test]
fn pyomeca_prefixed_labels_and_gaps() {
    let t = read_trial(test_data("c3d/pyomeca_markers_analogs.c3d")).unwrap();
    assert_eq!(t.marker_names[0], "boite:gauche_ext");
    assert!(t.marker_names.iter().any(|n| n == "Daphnee:STER"));
    let n = t.marker_names.len();
    let gaps_of = |k: usize| (0..t.frames()).filter(|&f| t.positions[(f * n + k) * 3].is_nan()).count();
    assert_eq!(gaps_of(0), 6);
    assert_eq!((0..n).map(gaps_of).sum::<usize>(), 305);
}

// ---- a test-only C3D writer ------------------------------------------------------------------

/// One stored point: raw coordinates (integers before POINT:SCALE, or floats) and whether the
/// residual word marks it invalid.
#[derive(Clone, Copy)]
struct Raw {
    xyz: [f32; 3],
    invalid: bool,
}

struct Spec {
    processor: u8,
    float: bool,
    labels: Vec<&'static str>,
    /// frames x points
    data: Vec<Vec<Raw>>,
    first_frame: u16,
    rate: f32,
    /// POINT:SCALE magnitude (the parameter gets the sign from `float`).
    scale: f32,
    analog_channels: u16,
    analog_per_channel: u16,
    /// POINT:FRAMES, when it should differ from the data.
    stated_frames: Option<u16>,
}

fn i16b(p: u8, v: i16) -> [u8; 2] {
    if p == 86 {
        v.to_be_bytes()
    } else {
        v.to_le_bytes()
    }
}

/// DEC F-floating: IEEE exponent plus 2 (bias 128 and a 0.1f mantissa), 16-bit words swapped.
fn dec(v: f32) -> [u8; 4] {
    if v == 0.0 {
        return [0; 4];
    }
    let b = (v.to_bits() + (2 << 23)).to_be_bytes();
    [b[1], b[0], b[3], b[2]]
}

fn f32b(p: u8, v: f32) -> [u8; 4] {
    match p {
        84 => v.to_le_bytes(),
        86 => v.to_be_bytes(),
        _ => dec(v),
    }
}

/// The parameter section's entries (groups and parameters chained by next-offsets).
struct Entries {
    p: u8,
    buf: Vec<u8>,
    last: usize,
}

impl Entries {
    fn entry(&mut self, id: i8, name: &str, body: &[u8]) {
        self.last = self.buf.len() + 2 + name.len();
        self.buf.push(name.len() as u8);
        self.buf.push(id as u8);
        self.buf.extend_from_slice(name.as_bytes());
        // the next entry starts after this word, the body and an empty description
        self.buf.extend_from_slice(&i16b(self.p, (2 + body.len() + 1) as i16));
        self.buf.extend_from_slice(body);
        self.buf.push(0);
    }
    fn group(&mut self, id: i8, name: &str) {
        self.entry(-id, name, &[]);
    }
    fn param(&mut self, group: i8, name: &str, kind: i8, dims: &[u8], data: &[u8]) {
        let mut body = vec![kind as u8, dims.len() as u8];
        body.extend_from_slice(dims);
        body.extend_from_slice(data);
        self.entry(group, name, &body);
    }
    fn int(&mut self, group: i8, name: &str, v: i16) {
        let d = i16b(self.p, v);
        self.param(group, name, 2, &[], &d);
    }
    fn float(&mut self, group: i8, name: &str, v: f32) {
        let d = f32b(self.p, v);
        self.param(group, name, 4, &[], &d);
    }
    fn text(&mut self, group: i8, name: &str, width: u8, items: &[&str]) {
        let mut d = Vec::new();
        for s in items {
            let mut b = s.as_bytes().to_vec();
            b.resize(width as usize, b' ');
            d.extend(b);
        }
        self.param(group, name, -1, &[width, items.len() as u8], &d);
    }
}

fn write_c3d(s: &Spec) -> Vec<u8> {
    let p = s.processor;
    let (n, frames) = (s.labels.len(), s.data.len());
    let analog_per_frame = s.analog_channels * s.analog_per_channel;
    let data_start = 3u16;
    let scale = if s.float { -s.scale } else { s.scale };
    let mut e = Entries { p, buf: Vec::new(), last: 0 };
    e.group(1, "POINT");
    e.int(1, "USED", n as i16);
    e.float(1, "SCALE", scale);
    e.float(1, "RATE", s.rate);
    e.int(1, "FRAMES", s.stated_frames.unwrap_or(frames as u16) as i16);
    e.int(1, "DATA_START", data_start as i16);
    e.text(1, "UNITS", 2, &["mm"]);
    // two labels in LABELS, the rest in LABELS2
    e.text(1, "LABELS", 8, &s.labels[..2.min(n)]);
    if n > 2 {
        e.text(1, "LABELS2", 8, &s.labels[2..]);
    }
    e.group(2, "ANALOG");
    e.int(2, "USED", s.analog_channels as i16);
    e.float(2, "RATE", s.rate * s.analog_per_channel as f32);
    // the last entry ends the chain
    let at = e.last;
    e.buf[at..at + 2].copy_from_slice(&[0, 0]);

    let mut f = vec![0u8; 512];
    f[0] = 2;
    f[1] = 0x50;
    let mut word = |w: usize, b: &[u8]| f[2 * (w - 1)..2 * (w - 1) + b.len()].copy_from_slice(b);
    word(2, &i16b(p, n as i16));
    word(3, &i16b(p, analog_per_frame as i16));
    word(4, &i16b(p, s.first_frame as i16));
    word(5, &i16b(p, (s.first_frame as usize + frames - 1) as i16));
    // the header's scale disagrees (as in files edited after capture): the parameter decides
    word(7, &f32b(p, 1.0));
    word(9, &i16b(p, data_start as i16));
    word(10, &i16b(p, s.analog_per_channel as i16));
    word(11, &f32b(p, s.rate));
    let mut params = vec![1, 0x50, 1, p];
    params.extend(e.buf);
    assert!(params.len() <= 512);
    params.resize(512, 0);
    f.extend(params);
    for frame in &s.data {
        for pt in frame {
            if s.float {
                for v in pt.xyz {
                    f.extend(f32b(p, v));
                }
                f.extend(f32b(p, if pt.invalid { -1.0 } else { 2.0 }));
            } else {
                for v in pt.xyz {
                    f.extend(i16b(p, v as i16));
                }
                f.extend(i16b(p, if pt.invalid { -1 } else { 0x0203 }));
            }
        }
        for k in 0..analog_per_frame {
            if s.float {
                f.extend(f32b(p, k as f32));
            } else {
                f.extend(i16b(p, k as i16));
            }
        }
    }
    f
}

fn sample(processor: u8, float: bool) -> Spec {
    let pt = |x: f32, y: f32, z: f32| Raw { xyz: [x, y, z], invalid: false };
    let data = vec![
        vec![pt(100.0, -200.0, 300.0), pt(1.0, 2.0, 3.0), pt(0.0, 0.0, 0.0)],
        vec![pt(-1200.0, 50.0, 7.0), Raw { xyz: [4.0, 5.0, 6.0], invalid: true }, pt(9.0, -9.0, 18.0)],
        vec![pt(32000.0, -32000.0, 1.0), pt(-8.0, 0.0, 0.0), pt(11.0, 12.0, 13.0)],
    ];
    Spec {
        processor,
        float,
        labels: vec!["S:A", "B", "C"],
        data,
        first_frame: 5,
        rate: 50.0,
        scale: if float { 0.05 } else { 0.25 },
        analog_channels: 2,
        analog_per_channel: 3,
        stated_frames: None,
    }
}

#[test]
fn the_dec_writer_matches_the_known_encoding() {
    // VAX F-floating 1.0 is the word 0x4080 then 0x0000, stored little-endian
    assert_eq!(dec(1.0), [0x80, 0x40, 0x00, 0x00]);
    assert_eq!(dec(-2.5), [0x20, 0xc1, 0x00, 0x00]);
}

#[test]
fn every_processor_and_storage_reads_back_known_values() {
    for (processor, kind) in [(84, Processor::Intel), (85, Processor::Dec), (86, Processor::Mips)] {
        for float in [false, true] {
            let spec = sample(processor, float);
            let bytes = write_c3d(&spec);
            let what = format!("{kind:?} float={float}");
            let path = Path::new("tiny.c3d");
            let t = parse_c3d(&bytes, path).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(t.marker_names, ["S:A", "B", "C"], "{what}");
            assert_eq!((t.frames(), t.rate), (3, 50.0), "{what}");
            for (f, time) in t.times.iter().enumerate() {
                assert!((time - (4 + f) as f64 / 50.0).abs() < 1e-12, "{what}: time {time}");
            }
            let scale = if float { 1e-3 } else { 0.25e-3 };
            for (f, frame) in spec.data.iter().enumerate() {
                for (i, raw) in frame.iter().enumerate() {
                    let got = &t.frame(f)[3 * i..3 * i + 3];
                    let gap = raw.invalid || raw.xyz == [0.0; 3];
                    if gap {
                        assert!(got.iter().all(|v| v.is_nan()), "{what}: frame {f} point {i} should be a gap: {got:?}");
                    } else {
                        for a in 0..3 {
                            let want = raw.xyz[a] as f64 * scale;
                            assert!((got[a] - want).abs() < 1e-12, "{what}: frame {f} point {i}: {got:?}");
                        }
                    }
                }
            }
            let (info, gaps) = inspect_c3d(&bytes, path).unwrap();
            assert_eq!((info.processor, info.float, info.points, info.frames), (kind, float, 3, 3), "{what}");
            assert_eq!((info.analog_channels, info.analog_per_frame, info.analog_rate), (2, 6, 150.0), "{what}");
            assert_eq!(gaps, [0, 1, 1], "{what}");
        }
    }
}

#[test]
fn point_frames_one_past_the_data_falls_back_to_the_header() {
    // some writers state one frame more in POINT:FRAMES than they store
    let mut spec = sample(84, true);
    spec.stated_frames = Some(4);
    let t = parse_c3d(&write_c3d(&spec), Path::new("x.c3d")).unwrap();
    assert_eq!(t.frames(), 3);
    // but a data section shorter than both is refused
    spec.stated_frames = None;
    let mut bytes = write_c3d(&spec);
    bytes.truncate(bytes.len() - 4);
    let e = parse_c3d(&bytes, Path::new("x.c3d")).unwrap_err().to_string();
    assert!(e.contains("x.c3d") && e.contains("truncated") && e.contains("3 frames of 3 points"), "{e}");
}

#[test]
fn defects_of_a_tiny_file_are_named() {
    let good = write_c3d(&sample(84, false));
    let err = |b: &[u8]| parse_c3d(b, Path::new("d.c3d")).unwrap_err().to_string();
    let mut b = good.clone();
    b[512 + 3] = 90;
    assert!(err(&b).contains("processor type byte is 90, expected 84 (Intel), 85 (DEC) or 86 (MIPS)"), "{}", err(&b));
    let mut b = good.clone();
    b[1] = 0x51;
    assert!(err(&b).contains("expected 0x50"), "{}", err(&b));
    let mut b = good.clone();
    b[0] = 40;
    assert!(err(&b).contains("beyond the end of the file"), "{}", err(&b));
    assert!(err(&good[..100]).contains("512-byte header"));
    // units other than mm, cm, m
    let mut b = good.clone();
    let at = b.windows(2).position(|w| w == b"mm").unwrap();
    b[at..at + 2].copy_from_slice(b"in");
    let e = err(&b);
    assert!(e.contains("d.c3d") && e.contains("POINT:UNITS is `in`"), "{e}");
}
