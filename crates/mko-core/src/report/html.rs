//! The report page: the template with its style, scripts and data filled in.

use crate::error::Result;
use crate::report::calibration::{calibration_data, CalibrationReportInput};
use crate::report::data::{compare_data, solve_data, CompareReportInput, SolveReportInput};

const TEMPLATE: &str = include_str!("../../assets/report/report.html");
const STYLE: &str = include_str!("../../assets/report/report.css");
const COMMON_JS: &str = include_str!("../../assets/report/common.js");
const SOLVE_JS: &str = include_str!("../../assets/report/solve.js");
const COMPARE_JS: &str = include_str!("../../assets/report/compare.js");
const CALIBRATION_JS: &str = include_str!("../../assets/report/calibration.js");
const UPLOT_JS: &str = include_str!("../../assets/report/vendor/uplot/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../../assets/report/vendor/uplot/uPlot.min.css");

/// Escapes text for HTML element content and attribute values.
fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// JSON made safe inside a `<script>` element: no `<` can close it or open a comment
/// (`\u003c` is the same string to a JSON parser).
fn script_safe_json(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// Fills `{{name}}` slots of the template in one pass (so a value holding `{{...}}` is left
/// as it is). Panics on a slot without a value: the template is part of this crate.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let extra: usize = values.iter().map(|(_, v)| v.len()).sum();
    let mut out = String::with_capacity(template.len() + extra);
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("}}").expect("template slot is closed") + start;
        let name = &rest[start + 2..end];
        let value = values.iter().find(|(k, _)| *k == name).unwrap_or_else(|| panic!("no value for slot {name}"));
        out.push_str(value.1);
        rest = &rest[end + 2..];
    }
    out.push_str(rest);
    out
}

fn page(title: &str, script: &str, data_json: &str) -> String {
    let title = escape_html(title);
    let data = script_safe_json(data_json);
    fill(
        TEMPLATE,
        &[
            ("title", &title),
            ("uplot_css", UPLOT_CSS),
            ("style", STYLE),
            ("data", &data),
            ("uplot_js", UPLOT_JS),
            ("common_js", COMMON_JS),
            ("report_js", script),
        ],
    )
}

/// The HTML report of a solved trial: one self-contained page (summary, joint coordinates
/// against their limits, marker residuals, per-frame status, a 3D replay).
///
/// Errors when the input's arrays do not match the model and the result's frame count.
pub fn solve_report(input: &SolveReportInput) -> Result<String> {
    let title =
        format!("mko: {} on {} ({})", input.trial_name, input.model.name(), input.result.method.name().to_uppercase());
    Ok(page(&title, SOLVE_JS, &solve_data(input)?))
}

/// The HTML report of an OR-IR comparison: the paper's figures (coordinate overlays, time
/// above the noise threshold, RMS categories, the tolerance sweep) and its Table 1.
pub fn compare_report(input: &CompareReportInput) -> Result<String> {
    let title = format!("mko: OR against IR, {} on {}", input.trial_name, input.model.name());
    Ok(page(&title, COMPARE_JS, &compare_data(input)?))
}

/// The HTML report of a calibration: scale factors, marker displacements, the ellipsoids and
/// the capture's marker RMS frame by frame with the generic model and with the subject's.
///
/// Errors when `times` does not hold one time per capture frame.
pub fn calibration_report(input: &CalibrationReportInput) -> Result<String> {
    let static_part = input.static_name.map(|s| format!(" and {s}")).unwrap_or_default();
    let title =
        format!("mko: calibration of {} on {}{static_part}", input.calibration.report.model, input.capture_name);
    Ok(page(&title, CALIBRATION_JS, &calibration_data(input)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_fill_once_and_values_are_not_rescanned() {
        assert_eq!(fill("a{{x}}b{{y}}c", &[("x", "{{y}}"), ("y", "2")]), "a{{y}}b2c");
    }

    #[test]
    fn data_cannot_close_its_script_element() {
        let s = script_safe_json(r#"{"name":"</script><script>alert(1)</script>"}"#);
        assert!(!s.contains('<'));
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["name"], "</script><script>alert(1)</script>");
        assert_eq!(escape_html("<a & 'b'>"), "&lt;a &amp; &#39;b&#39;&gt;");
    }

    #[test]
    fn embedded_assets_cannot_close_their_elements() {
        for (name, text) in [
            ("common.js", COMMON_JS),
            ("solve.js", SOLVE_JS),
            ("compare.js", COMPARE_JS),
            ("calibration.js", CALIBRATION_JS),
            ("uPlot.iife.min.js", UPLOT_JS),
        ] {
            let t = text.to_ascii_lowercase();
            assert!(!t.contains("</script") && !t.contains("<!--"), "{name} could end its script element");
        }
        for (name, text) in [("report.css", STYLE), ("uPlot.min.css", UPLOT_CSS)] {
            assert!(!text.to_ascii_lowercase().contains("</style"), "{name} holds </style");
        }
    }
}
