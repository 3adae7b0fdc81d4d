//! The batch layer (`trial::batch`): a batch on 1 and 2 threads gives the same bits as a trial
//! solved alone, in the order given, with progress counted in trials; the summary CSV quotes
//! what must be quoted; plans refuse clashing stems and keep in-memory batches file-free.

use std::path::PathBuf;

use mko_core::io::trc::write_trc;
use mko_core::synth::{synthesize, SynthMotion, SynthSettings};
use mko_core::trial::batch::{plan_batch, plan_in_memory, run_batch, summary_csv, OutputFormat};
use mko_core::trial::{prepare_job, BatchRow, JobOptions, TrialSource};
use mko_tests::{model, scratch};

#[test]
fn a_batch_is_the_single_solves_whatever_its_threads() {
    let m = model("fullbody47");
    let d = scratch("threads");
    let trials: Vec<PathBuf> = (0..3)
        .map(|k| {
            let s =
                SynthSettings { motion: SynthMotion::Rom, frames: 30, noise_mm: 1.0, seed: k, ..Default::default() };
            let p = d.join(format!("rom{k}.trc"));
            write_trc(&synthesize(&m, &s).unwrap().trial, &p).unwrap();
            p
        })
        .collect();
    let options = JobOptions::default();
    let plan = plan_in_memory(&trials).unwrap();
    let ticks = std::sync::Mutex::new(Vec::new());
    let tick = |done: usize, total: usize| {
        ticks.lock().unwrap().push((done, total));
        true
    };
    let two = run_batch(&m, &plan, &options, 2, true, Some(&tick)).unwrap();
    let one = run_batch(&m, &plan, &options, 1, true, None).unwrap();
    let mut t = ticks.into_inner().unwrap();
    t.sort();
    assert_eq!(t, vec![(1, 3), (2, 3), (3, 3)]);
    for (k, p) in trials.iter().enumerate() {
        let job = prepare_job(&m, TrialSource::File(p), &options).unwrap();
        let alone = job.run(&m, None).unwrap();
        for s in [&one[k], &two[k]] {
            assert!(s.row.is_ok() && s.row.trial == p.display().to_string(), "{:?}", s.row);
            assert_eq!(s.row.output, "");
            let (res, _) = s.solved.as_ref().unwrap();
            assert_eq!(res.q_all, alone.q_all, "trial {k}");
        }
    }
    // nothing written without an output folder
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 3);
}

#[test]
fn plans_refuse_clashing_stems_and_the_summary_quotes_its_fields() {
    let d = scratch("plan");
    let (a, b) = (d.join("x/walk.trc"), d.join("y/walk.c3d"));
    let e = plan_batch(&[a.clone(), b.clone()], &d.join("out"), OutputFormat::Csv, &[]).unwrap_err().to_string();
    assert!(e.contains(&a.display().to_string()) && e.contains(&b.display().to_string()), "{e}");
    assert!(!d.join("out").exists());
    // (a user's walk) stems that differ by case were said to be the same; a trial named as
    // the summary was not named
    let (lower, upper) = (d.join("x/walk.trc"), d.join("y/WALK.trc"));
    let e = plan_batch(&[lower, upper], &d.join("out"), OutputFormat::Csv, &[]).unwrap_err().to_string();
    assert!(e.contains("file stems `walk` and `WALK`, one file on a case-insensitive file system"), "{e}");
    let named = d.join("x/batch-summary.trc");
    let e = plan_batch(std::slice::from_ref(&named), &d.join("out"), OutputFormat::Csv, &[]).unwrap_err().to_string();
    assert!(e.contains(&named.display().to_string()) && e.contains("the batch's summary"), "{e}");
    assert!(!d.join("out").exists());
    // a lab rotation not AXIS:DEGREES is refused before any trial is read
    let m = model("upperlimb67");
    let options = JobOptions { lab_rotation: vec!["x".into()], ..Default::default() };
    let plan = plan_in_memory(&[d.join("x/none.trc")]).unwrap();
    let e = run_batch(&m, &plan, &options, 1, false, None).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("lab_rotation") && !e.contains("none.trc"), "{e}");
    let plan = plan_batch(std::slice::from_ref(&a), &d.join("out"), OutputFormat::Mot, &[]).unwrap();
    let o = plan.items[0].outputs.as_ref().unwrap();
    assert_eq!((o.output.clone(), o.metrics.clone()), (d.join("out/walk.mot"), d.join("out/walk.metrics.json")));
    assert_eq!(plan.summary, Some(d.join("out/batch-summary.csv")));
    assert!("xlsx".parse::<OutputFormat>().is_err() && "MOT".parse::<OutputFormat>().ok() == Some(OutputFormat::Mot));
    let row = BatchRow {
        trial: "a,b.trc".into(),
        status: "error".into(),
        error: "line 3: \"x\" is not a number".into(),
        reconstruction_rms_m_mean: f64::NAN,
        ..Default::default()
    };
    let csv = summary_csv(&[row]);
    let line = csv.lines().nth(1).unwrap();
    assert!(line.starts_with("\"a,b.trc\",error,0,"), "{line}");
    assert!(line.ends_with(",NaN,0,0,0,0.000000,,\"line 3: \"\"x\"\" is not a number\""), "{line}");
}
