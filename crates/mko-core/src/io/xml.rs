//! Parsing the XML files mko reads (OpenSim models, IK setups), with errors naming the line.

use std::path::Path;

use roxmltree::{Document, Node};

use crate::error::{Error, Result};

/// `n`'s first child element `tag`.
pub fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.is_element() && c.has_tag_name(tag))
}

/// The trimmed text of `n`'s child `tag` (`""` for an empty one), `None` when absent.
pub fn text<'a>(n: Node<'a, '_>, tag: &str) -> Option<&'a str> {
    child(n, tag).map(|c| c.text().unwrap_or("").trim())
}

/// A boolean as OpenSim reads one: `true` or `false` in any case, or `1` or `0` (`None` for
/// anything else; OpenSim reads that as false, mko refuses it where it matters).
pub fn flag_value(v: &str) -> Option<bool> {
    if v.eq_ignore_ascii_case("true") || v == "1" {
        Some(true)
    } else if v.eq_ignore_ascii_case("false") || v == "0" {
        Some(false)
    } else {
        None
    }
}

/// `n`'s boolean child `tag` ([`flag_value`]), `absent` when missing or empty; else the
/// message saying what it is (for the caller to place).
pub fn flag(n: Node, tag: &str, absent: bool) -> std::result::Result<bool, String> {
    match text(n, tag) {
        None | Some("") => Ok(absent),
        Some(v) => flag_value(v).ok_or_else(|| format!("<{tag}> is `{v}`, expected true or false")),
    }
}

/// The line (1-based) in `source`, the text `n`'s document was parsed from, where `n` starts.
pub fn line_of(source: &str, n: Node) -> usize {
    source[..n.range().start].bytes().filter(|&b| b == b'\n').count() + 1
}

/// The text of the XML file `path`: UTF-8, or Latin-1 when its declaration says so
/// (`encoding="ISO-8859-1"`, as OpenSim reads such files). Other bytes that are not UTF-8 are
/// a format error naming the line of the first; an unreadable file an I/O error.
pub fn read_xml_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.into(), source })?;
    match String::from_utf8(bytes) {
        Ok(text) => Ok(text),
        Err(e) => {
            let bad = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            if declares_latin1(&bytes) {
                return Ok(bytes.iter().map(|&b| char::from(b)).collect());
            }
            let line = bytes[..bad].iter().filter(|&&b| b == b'\n').count() + 1;
            Err(Error::format(
                path,
                Some(line),
                format!(
                    "not UTF-8 text (byte 0x{:02X}); a Latin-1 file must declare it: <?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>",
                    bytes[bad]
                ),
            ))
        }
    }
}

/// Whether the XML declaration at the start of `bytes` names a Latin-1 encoding.
fn declares_latin1(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(200)];
    let Some(end) = head.windows(2).position(|w| w == b"?>") else { return false };
    let decl = String::from_utf8_lossy(&head[..end]).to_ascii_lowercase();
    decl.trim_start().starts_with("<?xml")
        && ["iso-8859-1", "iso8859-1", "latin1", "latin-1"]
            .iter()
            .any(|enc| decl.contains(&format!("\"{enc}\"")) || decl.contains(&format!("'{enc}'")))
}

/// `source` parsed, or a format error naming `path` and the line: where the parser stopped,
/// or, for a file that ends before its root element closes (the parser places those at line
/// 1), its last line, said to be truncated.
pub fn parse_xml<'a>(source: &'a str, path: &Path) -> Result<Document<'a>> {
    Document::parse(source).map_err(|e| match e {
        roxmltree::Error::UnexpectedEndOfStream | roxmltree::Error::UnclosedRootNode => {
            let last = source.trim_end().lines().count().max(1);
            Error::format(
                path,
                Some(last),
                format!("not well-formed XML: the file ends before its root element closes (truncated?): {e}"),
            )
        }
        e => Error::format(path, Some(e.pos().row as usize), format!("not well-formed XML: {e}")),
    })
}
