//! Writing a file whole or not at all.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Writes `text` to `path` without ever leaving it half written: the text goes to a temporary
/// file in the same folder, which then replaces `path` (an existing file is untouched when
/// anything fails).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    let io = |source| Error::Io { path: path.into(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| io(std::io::Error::other("not a file name")))?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(text.as_bytes())?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Checks, before any work, the files a command will write: each output's folder exists and
/// takes a new file, and no output is one of the `inputs` or another output (which writing
/// would destroy). Outputs are `(what, path)`, `what` naming the option in messages.
pub fn check_outputs(inputs: &[&Path], outputs: &[(&str, &Path)]) -> Result<()> {
    let key = |p: &Path| -> std::path::PathBuf {
        if let Ok(c) = p.canonicalize() {
            return c;
        }
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf()).join(p.file_name().unwrap_or_default())
    };
    let input_keys: Vec<_> = inputs.iter().map(|p| key(p)).collect();
    for (k, (what, out)) in outputs.iter().enumerate() {
        let bad = |m: String| Error::settings(*what, format!("{}: {m}", out.display()));
        if out.file_name().is_none() || out.is_dir() {
            return Err(bad("is a folder, expected a file name".into()));
        }
        let ko = key(out);
        if let Some(i) = input_keys.iter().position(|ki| *ki == ko) {
            return Err(bad(format!("is the input {}; writing it would destroy it", inputs[i].display())));
        }
        if let Some((other, _)) = outputs[..k].iter().find(|(_, p)| key(p) == ko) {
            return Err(bad(format!("is also the output of `{other}`")));
        }
        let dir = match out.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            return Err(bad(format!("its folder {} does not exist", dir.display())));
        }
        let probe = dir.join(format!(".mko-write-check-{}", std::process::id()));
        match std::fs::File::create(&probe) {
            Ok(_) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) => return Err(bad(format!("its folder {} takes no new file: {e}", dir.display()))),
        }
    }
    Ok(())
}

/// The lower-case extension of `p`, if any.
pub(crate) fn extension(p: &Path) -> Option<String> {
    p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase())
}

/// Checks an output file's extension (case-insensitive) against `allowed`; `what` names the
/// option in the error.
pub fn check_extension(what: &str, p: &Path, allowed: &[&str]) -> Result<()> {
    match extension(p) {
        Some(e) if allowed.contains(&e.as_str()) => Ok(()),
        _ => Err(Error::settings(what, {
            let dotted: Vec<String> = allowed.iter().map(|a| format!(".{a}")).collect();
            let choices = match dotted.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => dotted.join(""),
            };
            format!("{}: expected a {choices} file", p.display())
        })),
    }
}
