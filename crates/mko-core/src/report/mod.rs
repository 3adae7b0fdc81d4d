//! Self-contained HTML reports of a solved trial ([`solve_report`]) and of an OR-IR
//! comparison ([`compare_report`]).
//!
//! A report is one HTML file that fetches nothing: the charting library (uPlot, vendored
//! unmodified under `assets/report/vendor/`), the report's own style and scripts
//! (`assets/report/`) and the data, one JSON object (layout in `docs/report.md`), are all
//! embedded. The 3D replay is drawn by the report's own script on a 2D canvas (a perspective
//! projection of the markers and the stick figure), so it needs no WebGL.
//!
//! The front ends only call this module: build the input, get the page, write it with
//! [`write_report`] after checking the path with [`check_output_path`].

mod data;
mod html;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

pub use data::{CompareReportInput, SolveReportInput, DATA_VERSION};
pub use html::{compare_report, solve_report};

/// `path` made absolute with its folder resolved (the file itself need not exist).
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let parent = parent.canonicalize().unwrap_or(parent);
    match path.file_name() {
        Some(name) => parent.join(name),
        None => parent,
    }
}

/// Refuses a report path that names one of `others` (the run's inputs and its other outputs):
/// writing the report must never replace a trial, a model or another result.
pub fn check_output_path(path: &Path, others: &[&Path]) -> Result<()> {
    let target = resolved(path);
    for other in others {
        if resolved(other) == target {
            return Err(Error::settings(
                "html",
                format!(
                    "{}: the report would overwrite {}, an input or another output",
                    path.display(),
                    other.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Writes `html` to `path` through a temporary file in the same folder, renamed over `path`
/// once complete: an existing file is replaced whole or left as it was, never truncated.
pub fn write_report(path: &Path, html: &str) -> Result<()> {
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| io(std::io::Error::other("not a file name")))?;
    let tmp = folder.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let written = (|| {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(html.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An empty folder of this test process.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mko-report-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn report_path_may_not_name_an_input() {
        let dir = scratch("paths");
        let trial = dir.join("trial.trc");
        std::fs::write(&trial, "x").unwrap();
        let same = dir.join(".").join("trial.trc");
        assert!(check_output_path(&same, &[Path::new("model.json"), &trial]).is_err());
        assert!(check_output_path(&dir.join("report.html"), &[&trial]).is_ok());
        // two outputs, neither existing yet
        assert!(check_output_path(&dir.join("a.html"), &[&dir.join("a.html")]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writing_replaces_the_file_whole_and_leaves_no_temporary() {
        let dir = scratch("write");
        let p = dir.join("r.html");
        std::fs::write(&p, "old content that is longer").unwrap();
        write_report(&p, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // a folder that does not exist: an error naming the path, nothing written
        let bad = dir.join("missing").join("r.html");
        let e = write_report(&bad, "x").unwrap_err().to_string();
        assert!(e.contains("r.html"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
