//! The scene (world model): the `gesturec-scene` JSON format, read, validated, written.
//!
//! Takes: `gesturec-scene` version 1 JSON text (see `docs/scene.md`).
//! Gives: a validated [`Scene`] (metres, z up) or located diagnostics (line
//! and column for syntax, the object's index and id for content), and the same
//! format back out (the simulator writes final scenes with it).
//! Must never: accept NaN, negative sizes, duplicate ids or an unknown version;
//! know about programs or gestures.

use crate::diagnostics::{Diagnostic, Diagnostics, Severity};
use crate::language::token::Span;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

pub const FORMAT: &str = "gesturec-scene";
pub const VERSION: u32 = 1;
/// Largest accepted length or coordinate, metres (a table top is a few metres):
/// larger finite numbers overflow the geometry and the clustering.
pub const MAX_METRES: f64 = 1e3;
/// Longest accepted object id, characters.
pub const MAX_ID_LEN: usize = 128;

/// Whether `id` is a valid object id: what a script can write after `@`
/// (`[A-Za-z0-9_][A-Za-z0-9_.-]*`, at most [`MAX_ID_LEN`] characters), so ids
/// survive every emitter (BehaviorTree.CPP's `;`-separated queues included).
pub fn valid_id(id: &str) -> bool {
    let b = id.as_bytes();
    !b.is_empty()
        && b.len() <= MAX_ID_LEN
        && (b[0].is_ascii_alphanumeric() || b[0] == b'_')
        && b.iter()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'-'))
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub table: Table,
    pub robot: Robot,
    #[serde(default)]
    pub objects: Vec<Object>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    #[serde(default)]
    pub z: f64,
}

impl Default for Table {
    fn default() -> Self {
        Table { z: 0.0 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Robot {
    pub base: [f64; 3],
    /// Largest distance from `base` at which the robot can pick or place, metres.
    pub reach: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Object {
    pub id: String,
    #[serde(default)]
    pub label: String,
    /// Centre of the object's box, metres.
    pub center: [f64; 3],
    /// Full extent along the object's own axes, metres.
    pub size: [f64; 3],
    /// Rotation about z, radians (ignored when `rotation` is given).
    #[serde(default)]
    pub yaw: f64,
    /// Optional unit quaternion [w, x, y, z] replacing `yaw`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[f64; 4]>,
}

impl Object {
    /// The rotation as a unit quaternion [w, x, y, z].
    pub fn quaternion(&self) -> [f64; 4] {
        match self.rotation {
            Some(q) => {
                let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
                [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
            }
            None => [(self.yaw / 2.0).cos(), 0.0, 0.0, (self.yaw / 2.0).sin()],
        }
    }
}

fn bad(msg: String, help: &str) -> Diagnostic {
    Diagnostic::unlocated("E0301", Severity::Error, msg).with_help(help)
}

/// Where in the scene's JSON a problem is: a top-level key, or an object
/// (by index) and optionally one of its keys.
#[derive(Clone, Copy, Debug, PartialEq)]
enum At {
    Top(&'static str),
    Object(usize, Option<&'static str>),
}

impl Scene {
    /// A bare table at z = 0 with no objects (robot at the origin, reach 1 m): for
    /// measurements that need only the table plane.
    pub fn empty_table() -> Scene {
        Scene {
            format: FORMAT.into(),
            version: VERSION,
            table: Table::default(),
            robot: Robot {
                base: [0.0; 3],
                reach: 1.0,
            },
            objects: vec![],
        }
    }

    /// Parses and validates scene JSON.
    ///
    /// ```
    /// let s = gesturec::world::scene::Scene::from_json(r#"{"format":"gesturec-scene","version":1,
    ///   "robot":{"base":[0,0,0],"reach":0.85},
    ///   "objects":[{"id":"a","label":"cube","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}]}"#)?;
    /// assert_eq!(s.objects[0].id, "a");
    /// assert!(gesturec::world::scene::Scene::from_json(r#"{"format":"gesturec-scene","version":2,"robot":{"base":[0,0,0],"reach":1}}"#).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_json(text: &str) -> Result<Scene, Diagnostics> {
        // One rule for every JSON reader: duplicate keys rejected, with line and column.
        let scene: Scene = crate::io::json_typed(text).map_err(|e| {
            let at = offset_of(text, e.line(), e.column());
            Diagnostics::one(
                Diagnostic::error(
                    "E0300",
                    format!("the scene is not valid gesturec-scene JSON at line {}, column {}: {e}", e.line(), e.column()),
                    Span::Script { start: at, end: (at + 1).min(text.len()) },
                    "here",
                )
                .with_help("see docs/scene.md for the format: format, version, table, robot {base, reach}, objects [{id, label, center, size, yaw}]"),
            )
        })?;
        let problems = scene.problems();
        if problems.is_empty() {
            return Ok(scene);
        }
        let map = locate(text);
        Err(Diagnostics(
            problems
                .into_iter()
                .map(|(at, d)| match map.span(at) {
                    Some(span) => Diagnostic {
                        labels: vec![crate::diagnostics::Label {
                            span,
                            message: "here".into(),
                        }],
                        ..d
                    },
                    None => d,
                })
                .collect(),
        ))
    }

    /// Checks the content: format and version, finite numbers, sizes, ids
    /// (unlocated; [`Scene::from_json`] locates them in the text).
    pub fn validate(&self) -> Result<(), Diagnostics> {
        let ds: Vec<Diagnostic> = self.problems().into_iter().map(|(_, d)| d).collect();
        if ds.is_empty() {
            Ok(())
        } else {
            Err(Diagnostics(ds))
        }
    }

    fn problems(&self) -> Vec<(At, Diagnostic)> {
        let mut ds: Vec<(At, Diagnostic)> = Vec::new();
        if self.format != FORMAT {
            ds.push((
                At::Top("format"),
                bad(
                    format!(
                        "the scene's format is \"{}\", expected \"{FORMAT}\"",
                        self.format
                    ),
                    "set \"format\": \"gesturec-scene\"",
                ),
            ));
        }
        if self.version != VERSION {
            ds.push((
                At::Top("version"),
                bad(
                    format!(
                        "unknown scene version {} (this gesturec reads version {VERSION})",
                        self.version
                    ),
                    "set \"version\": 1",
                ),
            ));
        }
        let finite = |xs: &[f64]| xs.iter().all(|v| v.is_finite());
        if !finite(&[self.table.z]) || !finite(&self.robot.base) || !finite(&[self.robot.reach]) {
            ds.push((
                At::Top("robot"),
                bad(
                    "the table or robot has a number that is not finite".into(),
                    "use plain numbers in metres",
                ),
            ));
        }
        if self.robot.reach.is_nan() || self.robot.reach <= 0.0 {
            ds.push((
                At::Top("robot"),
                bad(
                    format!("robot.reach is {}, it must be positive", self.robot.reach),
                    "give the robot's reach in metres, e.g. 0.85",
                ),
            ));
        }
        let huge = |xs: &[f64]| xs.iter().any(|v| v.abs() > MAX_METRES);
        if huge(&[self.table.z]) {
            ds.push((
                At::Top("table"),
                bad(
                    format!("table.z is {:e} m, beyond {MAX_METRES} m", self.table.z),
                    "give lengths in metres",
                ),
            ));
        }
        if huge(&self.robot.base) || huge(&[self.robot.reach]) {
            ds.push((
                At::Top("robot"),
                bad(
                    format!("the robot's base or reach is beyond {MAX_METRES} m"),
                    "give lengths in metres",
                ),
            ));
        }
        let mut seen = HashSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            let at = format!("objects[{i}] (id \"{}\")", o.id);
            if o.id.is_empty() {
                ds.push((
                    At::Object(i, Some("id")),
                    bad(
                        format!("objects[{i}] has an empty id"),
                        "give every object a unique id",
                    ),
                ));
            } else if !valid_id(&o.id) {
                let shown: String = o.id.chars().take(40).collect();
                ds.push((
                    At::Object(i, Some("id")),
                    bad(
                        format!("objects[{i}]: the id \"{}\" has a character a script cannot write after `@`", shown.escape_debug()),
                        "ids are letters, digits, `_`, `.` and `-` (not first), at most 128 characters (docs/scene.md)",
                    ),
                ));
            } else if !seen.insert(o.id.as_str()) {
                ds.push((
                    At::Object(i, Some("id")),
                    bad(
                        format!("{at}: the id is used twice"),
                        "give every object a unique id",
                    ),
                ));
            }
            let mut nums: Vec<f64> = o.center.to_vec();
            nums.extend(o.size);
            nums.push(o.yaw);
            if let Some(q) = o.rotation {
                nums.extend(q);
            }
            if !finite(&nums) {
                ds.push((
                    At::Object(i, None),
                    bad(
                        format!("{at}: a number is NaN or infinite"),
                        "use plain numbers in metres and radians",
                    ),
                ));
                continue;
            }
            if huge(&o.center) || huge(&o.size) || nums.iter().any(|v| v.abs() > 1e6) {
                let field = if huge(&o.center) {
                    "center"
                } else if huge(&o.size) {
                    "size"
                } else {
                    "yaw"
                };
                let field = if field == "yaw" && o.rotation.is_some() && o.yaw.abs() <= 1e6 {
                    "rotation"
                } else {
                    field
                };
                ds.push((
                    At::Object(i, Some(field)),
                    bad(format!("{at}: `{field}` has a number beyond {MAX_METRES} m (or 1e6 for angles)"), "give lengths in metres"),
                ));
                continue;
            }
            if o.size.iter().any(|s| *s <= 0.0) {
                ds.push((
                    At::Object(i, Some("size")),
                    bad(
                        format!("{at}: size {:?} has a negative or zero extent", o.size),
                        "size is the full extent along the object's axes, all positive",
                    ),
                ));
            }
            if let Some(q) = o.rotation {
                let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
                if n < 1e-9 {
                    ds.push((
                        At::Object(i, Some("rotation")),
                        bad(
                            format!("{at}: the rotation quaternion is zero"),
                            "give a unit quaternion [w, x, y, z]",
                        ),
                    ));
                }
            }
        }
        ds
    }

    /// The object with this id.
    pub fn object(&self, id: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// Pretty JSON in the same format (one object per line where it fits).
    pub fn to_json(&self) -> String {
        serde_json::to_value(self)
            .map(|v| pretty_json(&v))
            .unwrap_or_default()
    }
}

/// Indented JSON that keeps a value on one line when it fits in 120 columns
/// (so positions and scene objects read as one line each).
pub fn pretty_json(v: &serde_json::Value) -> String {
    use serde_json::Value;
    /// Appends the one-line form of `v` to `out`; false as soon as `out`
    /// grows past `max` (then `out` holds a cut-off prefix). Stopping early
    /// keeps the whole layout linear in the output: each level formats at
    /// most one line's worth before it decides to break (issue 12).
    fn flat_into(v: &Value, out: &mut String, max: usize) -> bool {
        match v {
            Value::Array(items) => {
                out.push('[');
                for (i, x) in items.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    if !flat_into(x, out, max) {
                        return false;
                    }
                }
                out.push(']');
            }
            Value::Object(map) => {
                out.push('{');
                for (i, (k, x)) in map.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&serde_json::to_string(k).unwrap_or_default());
                    out.push_str(": ");
                    if !flat_into(x, out, max) {
                        return false;
                    }
                }
                out.push('}');
            }
            scalar => out.push_str(&serde_json::to_string(scalar).unwrap_or_default()),
        }
        out.len() <= max
    }
    fn go(v: &Value, indent: usize, out: &mut String) {
        let mut f = String::new();
        if flat_into(v, &mut f, 120usize.saturating_sub(indent * 2)) {
            out.push_str(&f);
            return;
        }
        let pad = "  ".repeat(indent + 1);
        match v {
            Value::Array(items) => {
                out.push_str("[\n");
                for (i, x) in items.iter().enumerate() {
                    out.push_str(&pad);
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
                }
                out.push_str(&"  ".repeat(indent));
                out.push(']');
            }
            Value::Object(map) => {
                out.push_str("{\n");
                for (i, (k, x)) in map.iter().enumerate() {
                    out.push_str(&pad);
                    out.push_str(&serde_json::to_string(k).unwrap_or_default());
                    out.push_str(": ");
                    go(x, indent + 1, out);
                    out.push_str(if i + 1 < map.len() { ",\n" } else { "\n" });
                }
                out.push_str(&"  ".repeat(indent));
                out.push('}');
            }
            scalar => out.push_str(&serde_json::to_string(scalar).unwrap_or_default()),
        }
    }
    let mut out = String::new();
    go(v, 0, &mut out);
    out
}

/// Byte offset of a 1-based line and column.
pub(crate) fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (off + column.saturating_sub(1)).min(text.len());
        }
        off += l.len();
    }
    text.len()
}

/// Byte ranges of the scene's top-level keys and of each object (and its keys).
/// A key and the byte range of its line.
type KeySpan = (String, usize, usize);

#[derive(Default, Debug)]
struct SourceMap {
    top: Vec<KeySpan>,
    /// Each object's byte range and its keys.
    objects: Vec<(usize, usize, Vec<KeySpan>)>,
}

impl SourceMap {
    fn span(&self, at: At) -> Option<Span> {
        let key = |keys: &[(String, usize, usize)], k: &str| {
            keys.iter()
                .find(|(n, _, _)| n == k)
                .map(|(_, s, e)| Span::Script { start: *s, end: *e })
        };
        match at {
            At::Top(k) => key(&self.top, k),
            At::Object(i, field) => {
                let (s, e, keys) = self.objects.get(i)?;
                field
                    .and_then(|f| key(keys, f))
                    .or(Some(Span::Script { start: *s, end: *e }))
            }
        }
    }
}

/// A small scanner over JSON text (already known to parse): records where the
/// top-level keys, the `objects` array's elements and their keys are.
fn locate(text: &str) -> SourceMap {
    let b = text.as_bytes();
    let mut map = SourceMap::default();
    let mut depth = 0usize;
    let mut i = 0;
    let mut last_key: Option<(String, usize)> = None;
    let mut in_objects = false;
    let mut objects_depth = 0;
    let mut obj_start: Option<usize> = None;
    let mut obj_keys: Vec<(String, usize, usize)> = Vec::new();
    while i < b.len() {
        match b[i] {
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                let s = text
                    .get(start + 1..i.min(text.len()))
                    .unwrap_or("")
                    .to_string();
                // a key if the next non-space is ':'
                let mut j = i + 1;
                while j < b.len() && (b[j] as char).is_whitespace() {
                    j += 1;
                }
                if j < b.len() && b[j] == b':' {
                    // the key's span runs to the end of its line
                    let end = text[start..]
                        .find('\n')
                        .map(|n| start + n)
                        .unwrap_or(text.len());
                    let end = text[start..end].trim_end().trim_end_matches(',').len() + start;
                    if depth == 1 {
                        map.top.push((s.clone(), start, end));
                    } else if in_objects && depth == objects_depth + 1 && obj_start.is_some() {
                        obj_keys.push((s.clone(), start, end));
                    }
                    last_key = Some((s, depth));
                }
            }
            b'{' | b'[' => {
                depth += 1;
                if b[i] == b'['
                    && !in_objects
                    && matches!(&last_key, Some((k, 1)) if k == "objects")
                    && depth == 2
                {
                    in_objects = true;
                    objects_depth = depth;
                } else if b[i] == b'{' && in_objects && depth == objects_depth + 1 {
                    obj_start = Some(i);
                    obj_keys.clear();
                }
            }
            b'}' | b']' => {
                if b[i] == b'}' && in_objects && depth == objects_depth + 1 {
                    if let Some(s) = obj_start.take() {
                        map.objects.push((s, i + 1, std::mem::take(&mut obj_keys)));
                    }
                }
                if b[i] == b']' && in_objects && depth == objects_depth {
                    in_objects = false;
                }
                depth = depth.saturating_sub(1);
            }
            _ => {}
        }
        i += 1;
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{"format": "gesturec-scene", "version": 1,
 "robot": {"base": [0, 0, 0], "reach": 0.85},
 "objects": [
   {"id": "a", "center": [0.4, 0.1, 0.02], "size": [0.04, 0.04, 0.04]},
   {"id": "b", "center": [0.3, 0.1, 0.02],
    "size": [0.04, -0.04, 0.04]},
   {"id": "a", "center": [0.2, 0.1, 0.02], "size": [0.04, 0.04, 0.04]}
 ]}"#;

    fn line_of(d: &Diagnostic, text: &str) -> usize {
        match d.span() {
            Some(Span::Script { start, .. }) => crate::diagnostics::line_col(text, start).0,
            other => panic!("not located: {other:?}"),
        }
    }

    #[test]
    fn content_errors_point_at_the_object_and_key() {
        let ds = Scene::from_json(GOOD).unwrap_err();
        assert_eq!(ds.0.len(), 2, "{ds:?}");
        let size = ds.iter().find(|d| d.message.contains("negative")).unwrap();
        assert_eq!(line_of(size, GOOD), 6);
        let dup = ds.iter().find(|d| d.message.contains("twice")).unwrap();
        assert_eq!(line_of(dup, GOOD), 7);
        assert!(ds.iter().all(|d| d.code == "E0301"));
    }

    #[test]
    fn version_and_syntax_errors_are_located() {
        let text = "{\"format\": \"gesturec-scene\",\n \"version\": 3,\n \"robot\": {\"base\": [0,0,0], \"reach\": 1}}";
        let ds = Scene::from_json(text).unwrap_err();
        assert_eq!(line_of(&ds.0[0], text), 2);
        let ds =
            Scene::from_json("{\"format\": \"gesturec-scene\",\n \"version\": 1,,}").unwrap_err();
        assert_eq!(ds.0[0].code, "E0300");
        assert_eq!(
            line_of(
                &ds.0[0],
                "{\"format\": \"gesturec-scene\",\n \"version\": 1,,}"
            ),
            2
        );
    }

    #[test]
    fn writes_back_what_it_reads() {
        let s = Scene::from_json(r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.85},
          "objects":[{"id":"a","label":"cube","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04],"yaw":0.3}]}"#).unwrap();
        assert_eq!(Scene::from_json(&s.to_json()).unwrap(), s);
    }
}
