//! OpenSim marker set files (`<OpenSimDocument><MarkerSet>`, as OpenSim's Scale tool and GUI
//! write them), applied to a model as OpenSim's `Model::updateMarkerSet` does: a marker of the
//! set replaces the model's marker of the same name, and one the model lacks is added.
//!
//! Each `<Marker>` names its body by `<socket_parent_frame>` (OpenSim 4: `/bodyset/NAME`, or
//! `/ground`) or `<body>` (OpenSim 2 and 3) and holds `<location>`, in that body's frame (m).
//! A marker on ground carries no information about the coordinates and is left out, as the
//! `.osim` reader leaves such markers out (a model marker of its name is then removed). Offset
//! frames as a marker's parent are not supported (an error naming the marker and line).
//! Replaced markers keep their weight; added ones weigh 1. `<fixed>true</fixed>` (the Scale
//! tool's marker placer leaves such a marker where it is) holds the marker in calibration; a
//! replaced marker takes the set's `<fixed>` (false when absent), as OpenSim's does. With `only`, the model's markers
//! the set does not name are removed (a model fitted with another lab's marker set).

use std::collections::{HashMap, HashSet};
use std::path::Path;

use roxmltree::Node;

use crate::error::{Error, Result};
use crate::io::xml::{self, child, line_of, parse_xml, read_xml_text};
use crate::model::{MarkerSpec, Model};

/// One marker of a marker set file.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerSetEntry {
    /// Its `name` attribute.
    pub name: String,
    /// Its body's name; `None` for ground.
    pub body: Option<String>,
    /// Position in the body's frame, m.
    pub position: [f64; 3],
    /// Line of its `<Marker>` in the file.
    pub line: usize,
    /// Its `<fixed>` (held in calibration, [`crate::model::MarkerSpec::fixed`]); false when
    /// absent.
    pub fixed: bool,
}

/// What [`apply_marker_set`] changed, by marker name, in the set's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MarkerSetChanges {
    /// Model markers the set replaced (moved to the set's body and place).
    pub replaced: Vec<String>,
    /// Markers the model did not have.
    pub added: Vec<String>,
    /// Markers on ground in the set: left out (a model marker of the name is removed).
    pub on_ground: Vec<String>,
    /// With `only`: the model's markers the set does not name, removed (model order).
    pub removed: Vec<String>,
}

/// Reads the marker set file `path` ([`parse_marker_set`]).
pub fn read_marker_set(path: impl AsRef<Path>) -> Result<Vec<MarkerSetEntry>> {
    let path = path.as_ref();
    let text = read_xml_text(path)?;
    parse_marker_set(&text, path)
}

/// Parses marker set text; `path` is only used in messages, which name the line.
pub fn parse_marker_set(text: &str, path: &Path) -> Result<Vec<MarkerSetEntry>> {
    let doc = parse_xml(text, path)?;
    let err = |n: Node, msg: String| Error::format(path, Some(line_of(text, n)), msg);
    let root = doc.root_element();
    let set = if root.has_tag_name("MarkerSet") {
        root
    } else if root.has_tag_name("OpenSimDocument") {
        child(root, "MarkerSet").ok_or_else(|| {
            let found = root.children().find(|c| c.is_element()).map(|c| c.tag_name().name().to_string());
            err(
                root,
                match found {
                    Some(f) => format!("expected a <MarkerSet> in the <OpenSimDocument>, found <{f}> (a marker set file holds only markers)"),
                    None => "expected a <MarkerSet> in the <OpenSimDocument>, found nothing".into(),
                },
            )
        })?
    } else {
        return Err(err(
            root,
            format!("expected <OpenSimDocument> or <MarkerSet>, found <{}>", root.tag_name().name()),
        ));
    };
    let Some(objects) = child(set, "objects") else {
        return Ok(Vec::new());
    };
    let mut out: Vec<MarkerSetEntry> = Vec::new();
    // (lines counted on from the last marker's, and names looked up by hash: a set of 10^5
    // markers read in a fraction of a second, not minutes)
    let mut first_line: HashMap<String, usize> = HashMap::new();
    let (mut at, mut line) = (0usize, 1usize);
    for m in objects.children().filter(|c| c.is_element()) {
        if !m.has_tag_name("Marker") {
            return Err(err(m, format!("<{}> in the MarkerSet: only <Marker> is supported", m.tag_name().name())));
        }
        let name = m.attribute("name").unwrap_or("").trim().to_string();
        if name.is_empty() {
            return Err(err(m, "a <Marker> without a name".into()));
        }
        let start = m.range().start;
        line += text.as_bytes()[at..start].iter().filter(|&&b| b == b'\n').count();
        at = start;
        if let Some(first) = first_line.get(&name) {
            return Err(err(m, format!("marker `{name}` is defined twice (first at line {first})")));
        }
        first_line.insert(name.clone(), line);
        let body = match (xml::text(m, "socket_parent_frame"), xml::text(m, "body")) {
            (Some(frame), _) => body_of_frame(frame).ok_or_else(|| {
                err(
                    m,
                    format!(
                        "marker `{name}`: parent frame `{frame}` is not supported: expected a body (`/bodyset/NAME`) or `/ground` (offset frames are not read in a marker set file)"
                    ),
                )
            })?,
            (None, Some(b)) if !b.is_empty() => b.to_string(),
            (None, Some(_)) => return Err(err(m, format!("marker `{name}`: its <body> is empty"))),
            (None, None) => return Err(err(m, format!("marker `{name}`: missing <socket_parent_frame> (or <body>)"))),
        };
        let location = child(m, "location").ok_or_else(|| err(m, format!("marker `{name}`: missing <location>")))?;
        let values: std::result::Result<Vec<f64>, _> =
            location.text().unwrap_or("").split_whitespace().map(str::parse::<f64>).collect();
        let position = match values {
            Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => [v[0], v[1], v[2]],
            _ => {
                return Err(err(
                    location,
                    format!(
                        "marker `{name}`: <location> `{}` must be 3 finite numbers (m)",
                        location.text().unwrap_or("").trim()
                    ),
                ))
            }
        };
        let fixed = xml::flag(m, "fixed", false).map_err(|e| err(m, format!("marker `{name}`: {e}")))?;
        out.push(MarkerSetEntry { name, body: (body != "ground").then_some(body), position, line, fixed });
    }
    Ok(out)
}

/// `model` with the markers of the marker set file `path` ([`read_marker_set`]) in place of
/// its own of the same names, and besides the others (with `only`: instead of them), and what
/// changed. Errors name the file, the line and the marker: a body the model lacks, a
/// malformed entry.
pub fn apply_marker_set(model: &Model, path: impl AsRef<Path>, only: bool) -> Result<(Model, MarkerSetChanges)> {
    let path = path.as_ref();
    let entries = read_marker_set(path)?;
    let mut spec = model.spec().clone();
    let mut changes = MarkerSetChanges::default();
    if only {
        let named: HashSet<&str> = entries.iter().map(|e| e.name.as_str()).collect();
        let (kept, removed): (Vec<MarkerSpec>, Vec<MarkerSpec>) =
            spec.markers.drain(..).partition(|m| named.contains(m.name.as_str()));
        spec.markers = kept;
        changes.removed = removed.into_iter().map(|m| m.name).collect();
    }
    // the model's markers by name; those the set puts on ground are removed at the end
    let mut index: HashMap<String, usize> = spec.markers.iter().enumerate().map(|(i, m)| (m.name.clone(), i)).collect();
    let mut grounded = vec![false; spec.markers.len()];
    for e in entries {
        let existing = index.get(&e.name).copied();
        let Some(body) = e.body else {
            if let Some(i) = existing {
                grounded[i] = true;
            }
            changes.on_ground.push(e.name);
            continue;
        };
        if model.body_index(&body).is_none() {
            return Err(Error::format(
                path,
                Some(e.line),
                format!("marker `{}`: the model `{}` has no body `{body}`", e.name, model.name()),
            ));
        }
        match existing {
            Some(i) => {
                let m = &mut spec.markers[i];
                m.body = body;
                m.position = e.position;
                m.fixed = e.fixed;
                changes.replaced.push(e.name);
            }
            None => {
                index.insert(e.name.clone(), spec.markers.len());
                spec.markers.push(MarkerSpec {
                    name: e.name.clone(),
                    body,
                    position: e.position,
                    weight: 1.0,
                    fixed: e.fixed,
                });
                grounded.push(false);
                changes.added.push(e.name);
            }
        }
    }
    let this = format!("{}{}", path.display(), if only { " (only)" } else { "" });
    spec.marker_set = Some(match spec.marker_set.take() {
        Some(before) => format!("{before}; {this}"),
        None => this,
    });
    let mut k = 0;
    spec.markers.retain(|_| {
        k += 1;
        !grounded[k - 1]
    });
    if spec.markers.is_empty() {
        return Err(Error::format(
            path,
            None,
            if only {
                "with only its markers, the model has none (the set names no marker on a body)"
            } else {
                "the model has no markers, and the set adds none on a body"
            },
        ));
    }
    let built = Model::build(spec).map_err(|source| Error::Model { path: Some(path.into()), source })?;
    Ok((built, changes))
}

/// The body a marker's `<socket_parent_frame>` names: `/bodyset/NAME` (or `bodyset/NAME`,
/// `../bodyset/NAME`), `/ground`; `None` for any other frame.
fn body_of_frame(frame: &str) -> Option<String> {
    let parts: Vec<&str> = frame.split('/').filter(|p| !p.is_empty() && *p != "..").collect();
    match parts.as_slice() {
        ["ground"] => Some("ground".into()),
        ["bodyset", name] => Some((*name).to_string()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::test_data;

    fn parse(text: &str) -> Result<Vec<MarkerSetEntry>> {
        parse_marker_set(text, Path::new("set.xml"))
    }

    #[test]
    fn reads_opensim_4_and_3_markers() {
        let set = parse(
            r#"<?xml version="1.0"?>
<OpenSimDocument Version="40000">
<MarkerSet name="s"><objects>
  <Marker name="A"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame><location>0.1 -0.2 0.3</location></Marker>
  <Marker name="B"><body> torso </body><location> 1e-2 0 0 </location><fixed>true</fixed></Marker>
  <Marker name="G"><socket_parent_frame>/ground</socket_parent_frame><location>0 0 0</location></Marker>
</objects></MarkerSet></OpenSimDocument>"#,
        )
        .unwrap();
        assert_eq!(set.len(), 3);
        assert_eq!(
            set[0],
            MarkerSetEntry {
                name: "A".into(),
                body: Some("pelvis".into()),
                position: [0.1, -0.2, 0.3],
                line: 4,
                fixed: false
            }
        );
        // (<fixed>true</fixed>: held in calibration)
        assert!(set[1].fixed && !set[2].fixed);
        assert_eq!(set[1].body.as_deref(), Some("torso"));
        assert_eq!(set[1].position, [0.01, 0.0, 0.0]);
        assert_eq!(set[2].body, None);
    }

    #[test]
    fn fixed_reads_as_opensim_reads_booleans() {
        // OpenSim 4.6 reads <fixed> True, TRUE and 1 as true, FALSE as false (mko refused
        // all but lowercase true/false and 1/0)
        let marker = |v: &str| {
            format!("<Marker name=\"{v}\"><body>b</body><location>0 0 0</location><fixed>{v}</fixed></Marker>")
        };
        let values = ["True", "TRUE", "1", "true", "FALSE", "False", "0"];
        let body: String = values.iter().map(|v| marker(v)).collect();
        let set = parse(&format!("<MarkerSet><objects>{body}</objects></MarkerSet>")).unwrap();
        let fixed: Vec<bool> = set.iter().map(|e| e.fixed).collect();
        assert_eq!(fixed, vec![true, true, true, true, false, false, false]);
    }

    #[test]
    fn bad_entries_name_the_line_and_marker() {
        let cases = [
            (
                r#"<MarkerSet><objects><Marker name="A"><body>b</body><location>0 0</location></Marker></objects></MarkerSet>"#,
                "marker `A`: <location> `0 0` must be 3 finite numbers",
            ),
            (
                r#"<MarkerSet><objects>
<Marker name="A"><socket_parent_frame>/jointset/hip/pelvis_offset</socket_parent_frame><location>0 0 0</location></Marker></objects></MarkerSet>"#,
                "line 2: marker `A`: parent frame `/jointset/hip/pelvis_offset` is not supported",
            ),
            (
                r#"<MarkerSet><objects><Marker name="A"><location>0 0 0</location></Marker></objects></MarkerSet>"#,
                "missing <socket_parent_frame>",
            ),
            (
                r#"<MarkerSet><objects><Marker name="A"><body> </body><location>0 0 0</location></Marker></objects></MarkerSet>"#,
                "marker `A`: its <body> is empty",
            ),
            (
                r#"<MarkerSet><objects><Marker name="A"><body>b</body><location>0 0 0</location><fixed>maybe</fixed></Marker></objects></MarkerSet>"#,
                "marker `A`: <fixed> is `maybe`, expected true or false",
            ),
            (
                r#"<MarkerSet><objects><Marker name="A"><body>b</body><location>0 0 0</location></Marker>
<Marker name="A"><body>b</body><location>0 0 0</location></Marker></objects></MarkerSet>"#,
                "defined twice (first at line 1)",
            ),
            (r#"<OpenSimDocument><Model/></OpenSimDocument>"#, "found <Model>"),
            (r#"<IKTool/>"#, "expected <OpenSimDocument> or <MarkerSet>, found <IKTool>"),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains("set.xml") && e.contains(want), "{e}");
        }
    }

    #[test]
    fn a_large_set_keeps_its_line_numbers() {
        // (a user's walk) each marker's line was counted from the file's start: 10^5 markers
        // took 8 minutes. Counted on from the last marker's, the lines are the same
        let mut text = String::from("<?xml version=\"1.0\"?>\n<MarkerSet><objects>\n");
        for i in 0..20_000 {
            text += &format!("<Marker name=\"M{i}\">\n<body>b</body><location>0 0 {i}</location></Marker>\n");
        }
        let set = parse(&(text.clone() + "</objects></MarkerSet>\n")).unwrap();
        assert_eq!(set.len(), 20_000);
        assert!(set.iter().enumerate().all(|(i, e)| e.line == 3 + 2 * i && e.position[2] == i as f64));
        text += "<Marker name=\"M17\"><body>b</body><location>0 0 0</location></Marker></objects></MarkerSet>";
        let e = parse(&text).unwrap_err().to_string();
        assert!(e.contains("line 40003") && e.contains("`M17` is defined twice (first at line 37)"), "{e}");
    }

    #[test]
    fn latin1_sets_are_read_when_they_say_so() {
        let dir = std::env::temp_dir().join(format!("mko-markerset-latin1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let body = b"<MarkerSet><objects>\n<Marker name=\"Genou_\xe9\"><body>b</body><location>0 0 0</location></Marker></objects></MarkerSet>\n";
        let declared = dir.join("declared.xml");
        std::fs::write(&declared, [&b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n"[..], body].concat()).unwrap();
        assert_eq!(read_marker_set(&declared).unwrap()[0].name, "Genou_\u{e9}");
        // undeclared: a format error naming the line (it was an I/O error, Python's OSError)
        let bare = dir.join("bare.xml");
        std::fs::write(&bare, [&b"<?xml version=\"1.0\"?>\n"[..], body].concat()).unwrap();
        let e = read_marker_set(&bare).unwrap_err();
        assert!(matches!(e, Error::Format { line: Some(3), .. }), "{e}");
        assert!(e.to_string().contains("not UTF-8 text (byte 0xE9)"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn applies_as_opensim_update_marker_set() {
        let dir = std::env::temp_dir().join(format!("mko-markerset-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = crate::io::model_file::load_model(test_data("opensim/gait2392/subject01_simbody.osim")).unwrap();
        let first = model.spec().markers[0].clone();
        let file = dir.join("set.xml");
        std::fs::write(
            &file,
            format!(
                r#"<OpenSimDocument Version="40000"><MarkerSet><objects>
<Marker name="{}"><socket_parent_frame>/bodyset/femur_r</socket_parent_frame><location>0.01 0.02 0.03</location><fixed>true</fixed></Marker>
<Marker name="NEW"><body>tibia_l</body><location>0 -0.1 0</location></Marker>
<Marker name="{}"><socket_parent_frame>/ground</socket_parent_frame><location>0 0 0</location></Marker>
</objects></MarkerSet></OpenSimDocument>"#,
                first.name,
                model.spec().markers[1].name
            ),
        )
        .unwrap();
        let (changed, changes) = apply_marker_set(&model, &file, false).unwrap();
        assert_eq!(changes.replaced, vec![first.name.clone()]);
        assert_eq!(changes.added, vec!["NEW".to_string()]);
        assert_eq!(changes.on_ground, vec![model.spec().markers[1].name.clone()]);
        assert_eq!(changed.markers().len(), model.markers().len());
        let m = &changed.spec().markers[0];
        assert_eq!((m.body.as_str(), m.position, m.weight), ("femur_r", [0.01, 0.02, 0.03], first.weight));
        // the set's <fixed> carried onto the replaced marker; the added one's absent: false
        assert!(m.fixed && !changed.spec().markers[changed.marker_index("NEW").unwrap()].fixed);
        let new = changed.marker_index("NEW").unwrap();
        assert_eq!(changed.markers()[new].body, changed.body_index("tibia_l").unwrap());
        assert!(changed.marker_index(&model.spec().markers[1].name).is_none());
        assert!(changes.removed.is_empty());
        assert_eq!(changed.spec().marker_set.as_deref(), Some(file.display().to_string().as_str()));
        // only: the model keeps just the set's markers (here the replaced one and the new)
        let (only, changes) = apply_marker_set(&model, &file, true).unwrap();
        assert_eq!(only.markers().len(), 2);
        assert_eq!(changes.removed.len(), model.markers().len() - 2);
        assert!(!changes.removed.contains(&first.name) && changes.on_ground.len() == 1);
        assert_eq!(only.spec().markers[0].position, [0.01, 0.02, 0.03]);
        // only, with a set of ground markers alone: no marker left, said of the set
        std::fs::write(&file, "<MarkerSet><objects><Marker name=\"G\"><socket_parent_frame>/ground</socket_parent_frame><location>0 0 0</location></Marker></objects></MarkerSet>").unwrap();
        let e = apply_marker_set(&model, &file, true).unwrap_err().to_string();
        assert!(e.contains("set.xml") && e.contains("the model has none"), "{e}");
        // a body the model lacks: the file, line and marker named
        std::fs::write(&file, "<MarkerSet><objects>\n<Marker name=\"X\"><body>wing</body><location>0 0 0</location></Marker></objects></MarkerSet>").unwrap();
        let e = apply_marker_set(&model, &file, true).unwrap_err().to_string();
        assert!(
            e.contains("set.xml") && e.contains("line 2") && e.contains("marker `X`") && e.contains("no body `wing`"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
