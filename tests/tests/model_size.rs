//! Model memory (issue 14, defect 4): a serial chain of N bodies took O(N^2) memory (8,000
//! bodies 557 MB, 100,000 bodies 24 GB). A chain of a few thousand bodies builds in bounded
//! memory, and an absurd one is refused, quickly and before anything large is allocated.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Tracks the bytes in use and their peak (a global allocator wrapping the system's).
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grow(by: usize) {
    let now = LIVE.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        grow(l.size());
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if n > l.size() {
            grow(n - l.size());
        } else {
            LIVE.fetch_sub(l.size() - n, Ordering::Relaxed);
        }
        System.realloc(p, l, n)
    }
}

/// One test at a time: the tests of this file run in parallel threads and share the counters,
/// so each holds this throughout (a panicking one poisons it; the next goes on).
static ONE_TEST: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_test() -> std::sync::MutexGuard<'static, ()> {
    ONE_TEST.lock().unwrap_or_else(|e| e.into_inner())
}

/// Peak bytes in use while `f` runs, above what was in use before (under [`one_test`]).
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed) - base)
}

#[global_allocator]
static A: Counting = Counting;

/// The model file of a serial chain of `n` bodies, each turning about Z on one coordinate, 5 cm
/// after its parent, with a marker on the last body.
fn chain(n: usize) -> String {
    chain_of(n, 1)
}

/// As [`chain`], each joint with `k` motions (Z, X, Y, Z... rotations) of its one coordinate.
fn chain_of(n: usize, k: usize) -> String {
    let axes = ["[0.0, 0.0, 1.0]", "[1.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]"];
    let coordinates: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"name": "q{i}", "kind": "rotational", "lower": -1.0, "upper": 1.0, "default": 0.0}}"#))
        .collect();
    let bodies: Vec<String> = (0..n)
        .map(|i| {
            let parent = if i == 0 { "ground".to_string() } else { format!("b{}", i - 1) };
            format!(
                r#"{{"name": "b{i}", "parent": "{parent}", "joint": {{"frame_in_parent": {{"translation": [0.05, 0.0, 0.0]}},
                "motions": [{}]}}}}"#,
                (0..k)
                    .map(|j| format!(r#"{{"kind": "rotation", "axis": {}, "coordinate": "q{i}"}}"#, axes[j % 3]))
                    .collect::<Vec<_>>()
                    .join(",")
            )
        })
        .collect();
    format!(
        r#"{{"format": "mko-model", "version": 1, "name": "chain{n}", "coordinates": [{}], "bodies": [{}],
        "markers": [{{"name": "tip", "body": "b{}", "position": [0.05, 0.0, 0.0]}}]}}"#,
        coordinates.join(","),
        bodies.join(","),
        n - 1
    )
}

#[test]
fn a_chain_of_thousands_of_bodies_builds_in_bounded_memory_and_an_absurd_one_is_refused() {
    let _one = one_test();
    let text = chain(3000);
    let (m, used) = peak_of(|| mko_core::io::parse_model(&text, std::path::Path::new("chain3000.json")).unwrap());
    assert_eq!(m.nq(), 3000);
    // the motion paths of a chain are inherently 3000^2 / 2 entries (36 MB of indices)
    assert!(used < 120_000_000, "{} MB at the peak", used / 1_000_000);
    // its kinematics are right: the tip at 3001 x 5 cm along X at the default pose
    let mut d = mko_core::Data::new(&m);
    mko_core::forward_kinematics(&m, &mut d, &m.independent_defaults());
    mko_core::update_markers(&m, &mut d);
    assert!((d.markers[0].x - 3001.0 * 0.05).abs() < 1e-9, "{}", d.markers[0].x);

    let text = chain(100_000);
    let start = std::time::Instant::now();
    let (e, used) =
        peak_of(|| mko_core::io::parse_model(&text, std::path::Path::new("chain100000.json")).unwrap_err().to_string());
    assert!(
        e.contains("chain100000.json") && e.contains("100000 independent coordinates") && e.contains("at most"),
        "{e}"
    );
    assert!(used < 400_000_000, "{} MB at the peak before refusing", used / 1_000_000);
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());

    // within the coordinate limit but deep: three motions a joint, 2,500 joints deep, would
    // hold 9.4 million path entries; refused, naming the depth
    let e = mko_core::io::parse_model(&chain_of(2500, 3), std::path::Path::new("deep.json")).unwrap_err().to_string();
    assert!(e.contains("too deep") && e.contains("7500 motions"), "{e}");
    assert!(mko_core::io::parse_model(&chain_of(2000, 3), std::path::Path::new("ok.json")).is_ok());
}

#[test]
fn a_model_whose_marker_or_loop_matrices_would_not_fit_is_refused() {
    let _one = one_test();
    // 11,000 markers on 1,000 coordinates: a 33,000 x 1,000 marker Jacobian (264 MB) in every
    // workspace; refused before any is allocated (on the first body: their motion paths, one
    // entry each, are far within MAX_PATH_ENTRIES)
    let markers: Vec<String> =
        (0..11_000).map(|i| format!(r#"{{"name": "m{i}", "body": "b0", "position": [0.05, 0.0, 0.0]}}"#)).collect();
    let text =
        chain(1000).replacen(r#"{"name": "tip", "body": "b999", "position": [0.05, 0.0, 0.0]}"#, &markers.join(","), 1);
    let (e, used) =
        peak_of(|| mko_core::io::parse_model(&text, std::path::Path::new("markers.json")).unwrap_err().to_string());
    assert!(
        e.contains("markers.json")
            && e.contains("11000 markers and 1000 independent coordinates: the markers' Jacobian"),
        "{e}"
    );
    assert!(used < 200_000_000, "{} MB at the peak before refusing", used / 1_000_000);
    // 1,000 loop closures between two bodies: a 6,000 x 6,000 loop matrix in the cold start
    let loops: Vec<String> = (0..1000)
        .map(|i| {
            format!(
                r#"{{"name": "l{i}", "shadow": "b9", "node_body": "b1", "node": {{"translation": [0.0, 0.0, 0.0]}}}}"#
            )
        })
        .collect();
    let text = chain(10).replacen(r#""markers": ["#, &format!(r#""loops": [{}], "markers": ["#, loops.join(",")), 1);
    let e = mko_core::io::parse_model(&text, std::path::Path::new("loops.json")).unwrap_err().to_string();
    assert!(e.contains("loops.json") && e.contains("1000 loop closures: the matrix of their 6000 equations"), "{e}");
    // as position-only loops, 3,000 equations: built
    let position_only = text.replace(r#""node_body": "b1","#, r#""node_body": "b1", "position_only": true,"#);
    assert!(mko_core::io::parse_model(&position_only, std::path::Path::new("points.json")).is_ok());
    // each within the bound but stacked over it (as the joint calibration holds them): 10,000
    // markers (30 M entries) and 400 loops (2.4 M) on 1,000 coordinates
    let text = chain(1000)
        .replacen(r#"{"name": "tip", "body": "b999", "position": [0.05, 0.0, 0.0]}"#, &markers[..10_000].join(","), 1)
        .replacen(r#""markers": ["#, &format!(r#""loops": [{}], "markers": ["#, loops[..400].join(",")), 1);
    let e = mko_core::io::parse_model(&text, std::path::Path::new("stacked.json")).unwrap_err().to_string();
    assert!(
        e.contains("10000 markers, 400 loop closures and 1000 independent coordinates: their Jacobians stacked"),
        "{e}"
    );
    // at the bound: 3 x 10,666 x 1,000 = 31,998,000 entries build, 10,667 do not
    for (count, builds) in [(10_666, true), (10_667, false)] {
        let text = chain(1000).replacen(
            r#"{"name": "tip", "body": "b999", "position": [0.05, 0.0, 0.0]}"#,
            &markers[..count].join(","),
            1,
        );
        match mko_core::io::parse_model(&text, std::path::Path::new("edge.json")) {
            Ok(_) => assert!(builds, "{count} markers built"),
            Err(e) => assert!(!builds && e.to_string().contains("the markers' Jacobian"), "{count}: {e}"),
        }
    }
}
