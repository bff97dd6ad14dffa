//! The scene (world model): the `gesturec-scene` JSON format, read, validated, written.
//!
//! Takes: `gesturec-scene` version 1 JSON text (see `docs/scene.md`).
//! Gives: a validated [`Scene`] (metres, z up) or located diagnostics (line
//! and column for syntax, the object's index and id for content), and the same
//! format back out (the simulator writes final scenes with it).
//! Must never: accept NaN, negative sizes, duplicate ids or an unknown version;
//! know about programs or gestures.

use crate::diagnostics::{Diagnostic, Diagnostics, Severity};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

pub const FORMAT: &str = "gesturec-scene";
pub const VERSION: u32 = 1;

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

impl Scene {
    /// Parses and validates scene JSON.
    ///
    /// ```
    /// let s = gesturec::scene::Scene::from_json(r#"{"format":"gesturec-scene","version":1,
    ///   "robot":{"base":[0,0,0],"reach":0.85},
    ///   "objects":[{"id":"a","label":"cube","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}]}"#).unwrap();
    /// assert_eq!(s.objects[0].id, "a");
    /// assert!(gesturec::scene::Scene::from_json(r#"{"format":"gesturec-scene","version":2,"robot":{"base":[0,0,0],"reach":1}}"#).is_err());
    /// ```
    pub fn from_json(text: &str) -> Result<Scene, Diagnostics> {
        let scene: Scene = serde_json::from_str(text).map_err(|e| {
            Diagnostics::one(
                Diagnostic::unlocated(
                    "E0300",
                    Severity::Error,
                    format!("the scene is not valid gesturec-scene JSON at line {}, column {}: {e}", e.line(), e.column()),
                )
                .with_help("see docs/scene.md for the format: format, version, table, robot {base, reach}, objects [{id, label, center, size, yaw}]"),
            )
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks the content: format and version, finite numbers, sizes, ids.
    pub fn validate(&self) -> Result<(), Diagnostics> {
        let mut ds = Diagnostics::default();
        if self.format != FORMAT {
            ds.push(bad(format!("the scene's format is \"{}\", expected \"{FORMAT}\"", self.format), "set \"format\": \"gesturec-scene\""));
        }
        if self.version != VERSION {
            ds.push(bad(format!("unknown scene version {} (this gesturec reads version {VERSION})", self.version), "set \"version\": 1"));
        }
        let finite = |xs: &[f64]| xs.iter().all(|v| v.is_finite());
        if !finite(&[self.table.z]) || !finite(&self.robot.base) || !finite(&[self.robot.reach]) {
            ds.push(bad("the table or robot has a number that is not finite".into(), "use plain numbers in metres"));
        }
        if !(self.robot.reach > 0.0) {
            ds.push(bad(format!("robot.reach is {}, it must be positive", self.robot.reach), "give the robot's reach in metres, e.g. 0.85"));
        }
        let mut seen = HashSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            let at = format!("objects[{i}] (id \"{}\")", o.id);
            if o.id.is_empty() {
                ds.push(bad(format!("objects[{i}] has an empty id"), "give every object a unique id"));
            } else if !seen.insert(o.id.as_str()) {
                ds.push(bad(format!("{at}: the id is used twice"), "give every object a unique id"));
            }
            let mut nums: Vec<f64> = o.center.to_vec();
            nums.extend(o.size);
            nums.push(o.yaw);
            if let Some(q) = o.rotation {
                nums.extend(q);
            }
            if !finite(&nums) {
                ds.push(bad(format!("{at}: a number is NaN or infinite"), "use plain numbers in metres and radians"));
                continue;
            }
            if o.size.iter().any(|s| *s <= 0.0) {
                ds.push(bad(format!("{at}: size {:?} has a negative or zero extent", o.size), "size is the full extent along the object's axes, all positive"));
            }
            if let Some(q) = o.rotation {
                let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
                if n < 1e-9 {
                    ds.push(bad(format!("{at}: the rotation quaternion is zero"), "give a unit quaternion [w, x, y, z]"));
                }
            }
        }
        if ds.is_empty() {
            Ok(())
        } else {
            Err(ds)
        }
    }

    /// The object with this id.
    pub fn object(&self, id: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// Pretty JSON in the same format.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
