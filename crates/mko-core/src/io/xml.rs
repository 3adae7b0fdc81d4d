//! Parsing the XML files mko reads (OpenSim models, IK setups), with errors naming the line.

use std::path::Path;

use roxmltree::{Document, Node};

use crate::error::{Error, Result};

/// The line (1-based) in `source`, the text `n`'s document was parsed from, where `n` starts.
pub fn line_of(source: &str, n: Node) -> usize {
    source[..n.range().start].bytes().filter(|&b| b == b'\n').count() + 1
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
