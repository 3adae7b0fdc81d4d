//! `mko`: multibody kinematics optimisation from the command line.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use mko_core::io::{load_model, write_csv, write_mot};
use mko_core::solve::{solve_trial, MarkerMap, Method, SolveOptions, SolveSettings};
use mko_core::synth::{synthesize, MotionKind, SynthSettings};
use mko_core::{Error, Model};

#[derive(Parser)]
#[command(name = "mko", version, about = "Multibody kinematics optimisation: joint coordinates from markers")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the model's counts (bodies, coordinates, markers, loops).
    Info {
        /// Model file (.json)
        model: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Synthesise a trial with known truth.
    Synth {
        model: PathBuf,
        /// rom (each joint over its range) or throw (whole-body overhead throw).
        #[arg(long, default_value = "rom")]
        motion: String,
        #[arg(long, default_value_t = 500)]
        frames: usize,
        /// Sampling rate, Hz.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Marker noise, mm (standard deviation per axis).
        #[arg(long = "noise-mm", default_value_t = 0.0)]
        noise_mm: f64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output trial (.trc, mm).
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
        /// Output truth (.csv: time, then every coordinate in rad and m).
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Solve a trial: joint coordinates for every frame.
    Solve {
        model: PathBuf,
        /// Marker trial (.trc or .c3d).
        trial: PathBuf,
        /// Rotate the lab axes into the model's, e.g. `x:-90` for a Z-up capture and a Y-up model
        /// (comma-separated AXIS:DEGREES, applied in order).
        #[arg(long = "lab-rotation", value_delimiter = ',', allow_hyphen_values = true)]
        lab_rotation: Vec<String>,
        /// lm (penalty Levenberg-Marquardt, the paper's IR) or sqp (hard constraints, the paper's OR).
        #[arg(long, default_value = "lm")]
        method: String,
        /// QP solver of the SQP: active-set (on the tree's sparsity, Clarabel for the QPs it gives
        /// up on) or clarabel (every QP).
        #[arg(long = "qp-solver", default_value = "active-set")]
        qp_solver: String,
        /// Output coordinates: .csv (rad, m), or .mot / .sto (OpenSim, degrees).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Write the metrics summary (JSON) here.
        #[arg(long)]
        metrics: Option<PathBuf>,
        /// OpenSim IK setup (.xml): marker weights, coordinate tasks and time range.
        #[arg(long)]
        setup: Option<PathBuf>,
        /// Write one row per frame here (.csv: status, iterations, time, metrics).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write a self-contained HTML report here (summary, coordinates, residuals, 3D replay).
        #[arg(long)]
        html: Option<PathBuf>,
        /// Loop-closure weight (LM).
        #[arg(long)]
        gamma: Option<f64>,
        /// Bound-penalty weight (LM).
        #[arg(long)]
        zeta: Option<f64>,
        /// Relative cost-change tolerance.
        #[arg(long)]
        tolerance: Option<f64>,
        /// Most iterations per frame.
        #[arg(long = "max-iterations")]
        max_iterations: Option<usize>,
        /// Do not print the summary.
        #[arg(long, short = 'q')]
        quiet: bool,
        /// Solve on N threads (the frames are cut into N chunks, each with a cold start).
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Run both solvers on one trial and compare them (the paper's Tables 1 and 2).
    Compare {
        model: PathBuf,
        /// Marker trial (.trc or .c3d).
        trial: PathBuf,
        /// Rotate the lab axes into the model's (see `solve`).
        #[arg(long = "lab-rotation", value_delimiter = ',', allow_hyphen_values = true)]
        lab_rotation: Vec<String>,
        /// Write the comparison as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the tables as Markdown here (printed to stdout when absent).
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// IR tolerances to sweep, comma-separated (e.g. 1e-6,1e-5,1e-4,1e-3).
        #[arg(long, value_delimiter = ',')]
        tolerances: Vec<f64>,
        /// Write a self-contained HTML report of the paper's figures here.
        #[arg(long)]
        html: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                eprintln!("  caused by: {s}");
                src = s.source();
            }
            ExitCode::FAILURE
        }
    }
}

/// The file name of `path`, as a report names the trial.
fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string())
}

fn model_of(path: &Path) -> Result<Model, Error> {
    load_model(path)
}

/// Reads a trial and puts its markers in model order, warning about unmatched names.
fn trial_of(m: &Model, path: &Path, rotation: &[String]) -> Result<(mko_core::io::Trial, Vec<f64>), Error> {
    let mut tr = mko_core::io::read_trial(path)?;
    if !rotation.is_empty() {
        tr.rotate(&mko_core::io::lab_rotation(rotation)?);
    }
    let map = MarkerMap::new(m, &tr.marker_names);
    if !map.ignored.is_empty() {
        eprintln!(
            "warning: {} trial marker(s) not in the model, ignored: {}",
            map.ignored.len(),
            map.ignored.join(", ")
        );
    }
    if !map.absent.is_empty() {
        eprintln!("warning: {} model marker(s) absent from the trial: {}", map.absent.len(), map.absent.join(", "));
    }
    let positions = map.to_model_order(&tr.positions, tr.marker_names.len());
    Ok((tr, positions))
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Info { model, json } => {
            let m = model_of(&model)?;
            let info = serde_json::json!({
                "name": m.name(),
                "bodies": m.bodies().len() - 1,
                "coordinates": m.coordinates().len(),
                "independent_coordinates": m.nq(),
                "dependent_coordinates": m.coordinates().len() - m.nq(),
                "markers": m.markers().len(),
                "loops": m.loops().len(),
                "loop_equations": m.loop_equations(),
                "motions": m.motions().len(),
            });
            if json {
                println!("{info}");
            } else {
                println!("model {}", m.name());
                for k in [
                    "bodies",
                    "coordinates",
                    "independent_coordinates",
                    "dependent_coordinates",
                    "markers",
                    "loops",
                    "loop_equations",
                ] {
                    println!("  {:<24} {}", k.replace('_', " "), info[k]);
                }
            }
            Ok(())
        }
        Command::Synth { model, motion, frames, rate, noise_mm, seed, output, truth } => {
            let m = model_of(&model)?;
            let s = SynthSettings { motion: MotionKind::parse(&motion)?, frames, rate, noise_mm, seed };
            let syn = synthesize(&m, &s)?;
            mko_core::io::trc::write_trc(&syn.trial, &output)?;
            if let Some(t) = truth {
                write_csv(&m, &syn.trial.times, &syn.truth_all, &t)?;
            }
            eprintln!(
                "wrote {} frames of {} markers to {} (noise {} mm, largest loop residual {:.1e})",
                frames,
                m.markers().len(),
                output.display(),
                noise_mm,
                syn.max_loop_residual
            );
            Ok(())
        }
        Command::Compare { model, trial, lab_rotation, json, markdown, tolerances, html } => {
            if let Some(h) = &html {
                let others = [Some(&model), Some(&trial), json.as_ref(), markdown.as_ref()];
                mko_core::report::check_output_path(
                    h,
                    &others.iter().flatten().map(|p| p.as_path()).collect::<Vec<_>>(),
                )?;
            }
            let m = model_of(&model)?;
            let (tr, positions) = trial_of(&m, &trial, &lab_rotation)?;
            if let Some(bad) = tolerances.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
                return Err(Error::settings("tolerances", format!("{bad} must be positive")));
            }
            let runs = mko_core::solve::compare::compare_runs(&m, &positions, &SolveSettings::default(), &tolerances)?;
            let c = &runs.comparison;
            if let Some(h) = &html {
                let page = mko_core::report::compare_report(&mko_core::report::CompareReportInput {
                    model: &m,
                    trial_name: &file_name(&trial),
                    times: &tr.times,
                    comparison: c,
                    or: &runs.or,
                    ir: &runs.ir,
                })?;
                mko_core::report::write_report(h, &page)?;
            }
            if let Some(p) = &json {
                let text = serde_json::to_string_pretty(c).expect("comparison serialises");
                std::fs::write(p, text + "\n").map_err(|source| Error::Io { path: p.clone(), source })?;
            }
            let md = c.to_markdown();
            match &markdown {
                Some(p) => std::fs::write(p, md).map_err(|source| Error::Io { path: p.clone(), source })?,
                None => print!("{md}"),
            }
            Ok(())
        }
        Command::Solve {
            model,
            trial,
            lab_rotation,
            method,
            qp_solver,
            output,
            metrics,
            setup,
            report,
            html,
            gamma,
            zeta,
            tolerance,
            max_iterations,
            quiet,
            threads,
        } => {
            if let Some(h) = &html {
                let others =
                    [Some(&model), Some(&trial), setup.as_ref(), output.as_ref(), metrics.as_ref(), report.as_ref()];
                mko_core::report::check_output_path(
                    h,
                    &others.iter().flatten().map(|p| p.as_path()).collect::<Vec<_>>(),
                )?;
            }
            let m = model_of(&model)?;
            let method = Method::parse(&method)?;
            let (mut tr, mut positions) = trial_of(&m, &trial, &lab_rotation)?;
            let mut settings = SolveSettings::default();
            if let Some(sp) = &setup {
                let ik = mko_core::io::ik_setup::read_ik_setup(sp)?;
                let keep = ik.apply(&m, sp, &tr.times, &mut settings)?;
                positions = mko_core::solve::select_frames(&positions, m.markers().len(), &keep);
                tr.times = keep.iter().map(|&f| tr.times[f]).collect();
            }
            settings.apply(&SolveOptions { gamma, zeta, tolerance, max_iterations, qp_solver: Some(&qp_solver) })?;
            let bar = if std::io::stderr().is_terminal() && !quiet {
                let b = indicatif::ProgressBar::new(tr.times.len() as u64);
                b.set_style(
                    indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames {per_sec} eta {eta}")
                        .expect("valid template"),
                );
                Some(b)
            } else {
                None
            };
            let mut tick = |done: usize, _total: usize| {
                if let Some(b) = &bar {
                    b.set_position(done as u64);
                }
            };
            let res = if threads > 1 {
                mko_core::solve::solve_trial_parallel(&m, &positions, &settings, method, threads)?
            } else {
                solve_trial(&m, &positions, &settings, method, Some(&mut tick))?
            };
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            if let Some(out) = &output {
                match out.extension().and_then(|e| e.to_str()) {
                    Some("mot") | Some("sto") => write_mot(&m, &tr.times, &res.q_all, out)?,
                    Some("csv") => write_csv(&m, &tr.times, &res.q_all, out)?,
                    _ => {
                        return Err(Error::settings(
                            "output",
                            format!("{}: expected a .csv, .mot or .sto file", out.display()),
                        ))
                    }
                }
            }
            if let Some(p) = &report {
                mko_core::io::results::write_frame_report(&tr.times, &res.frames, p)?;
            }
            if let Some(h) = &html {
                let page = mko_core::report::solve_report(&mko_core::report::SolveReportInput {
                    model: &m,
                    trial_name: &file_name(&trial),
                    times: &tr.times,
                    positions: &positions,
                    result: &res,
                    settings: &settings,
                    dropped: None,
                })?;
                mko_core::report::write_report(h, &page)?;
            }
            let summary = res.summary();
            let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
            if let Some(p) = &metrics {
                std::fs::write(p, json + "\n").map_err(|source| Error::Io { path: p.clone(), source })?;
            }
            if !quiet {
                let s = &summary;
                eprintln!(
                    "{} frames, {}: mean {:.0} Hz per frame ({:.0} frames/s wall); reconstruction RMS {:.3} mm (sd {:.3}); \
                     loop violation {:.2e} m / {:.2e}; limits violation {:.3} deg / {:.3} mm; iterations {:.1}; status {:?}",
                    s.frames,
                    s.method,
                    s.frequency_hz,
                    s.wall_throughput_hz,
                    s.reconstruction_rms_m.mean * 1e3,
                    s.reconstruction_rms_m.sd * 1e3,
                    s.constraint_violation_position_m.mean,
                    s.constraint_violation_rotation.mean,
                    s.limits_violation_revolute_deg.mean,
                    s.limits_violation_prismatic_m.mean * 1e3,
                    s.iterations.mean,
                    s.status_counts
                );
            }
            Ok(())
        }
    }
}
