//! Force stream input.
//!
//! Takes: JSON lines, one force/torque sample per line,
//! `{"t": seconds, "f": [fx, fy, fz]}` in newtons (wrist sensor already
//! rotated into the trajectory frame; `fy` is out of plane and ignored), at
//! any fixed rate. A line may instead carry a run-time network command:
//! `{"t": s, "remove_agent": "confusion"}` or `{"t": s, "add_agent": {..agent config..}}`.
//! Blank lines and lines starting with `#` are ignored.
//! Gives: validated samples and commands, and a report (line number and
//! reason) for every bad line (unparsable, non-finite, time going backwards).
//! Must never: panic on outside input, drop a bad line silently, or reorder samples.

use serde::Serialize;
use serde_json::Value;

/// One force sample in the trajectory plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub t: f64,
    /// In-plane force `[fx, fz]` in newtons.
    pub f: [f64; 2],
}

/// A run-time change of the agent network carried in the stream.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    AddAgent(Value),
    RemoveAgent(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Sample(Sample),
    Command { t: f64, command: Command },
}

/// A rejected line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BadLine {
    pub line: usize,
    pub reason: String,
}

impl std::fmt::Display for BadLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

/// Incremental, order-checking parser of the force stream.
#[derive(Debug, Default)]
pub struct Reader {
    last_t: Option<f64>,
    line: usize,
}

fn number(v: &Value) -> Option<f64> {
    v.as_f64()
}

impl Reader {
    pub fn new() -> Reader {
        Reader::default()
    }

    /// Parses the next line. `Ok(None)` for blank/comment lines.
    pub fn parse_line(&mut self, text: &str) -> Result<Option<Item>, BadLine> {
        self.line += 1;
        let line = self.line;
        let bad = |reason: String| BadLine { line, reason };
        let trimmed = text.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            return Ok(None);
        }
        let v: Value = serde_json::from_str(trimmed).map_err(|e| {
            if trimmed.contains("NaN") || trimmed.contains("Infinity") {
                bad("non-finite number (NaN or Infinity)".into())
            } else {
                bad(format!("not JSON: {e}"))
            }
        })?;
        let obj = v.as_object().ok_or_else(|| bad("not a JSON object".into()))?;
        let t = match obj.get("t") {
            Some(tv) => number(tv).ok_or_else(|| bad("\"t\" is not a number".into()))?,
            None => return Err(bad("missing \"t\"".into())),
        };
        if !t.is_finite() {
            return Err(bad("\"t\" is not finite".into()));
        }
        if let Some(last) = self.last_t {
            if t < last {
                return Err(bad(format!("time goes backwards ({t} after {last})")));
            }
        }
        if let Some(name) = obj.get("remove_agent") {
            let name = name
                .as_str()
                .ok_or_else(|| bad("\"remove_agent\" must be an agent name".into()))?;
            self.last_t = Some(t);
            return Ok(Some(Item::Command {
                t,
                command: Command::RemoveAgent(name.to_string()),
            }));
        }
        if let Some(cfg) = obj.get("add_agent") {
            self.last_t = Some(t);
            return Ok(Some(Item::Command {
                t,
                command: Command::AddAgent(cfg.clone()),
            }));
        }
        let f = obj.get("f").ok_or_else(|| bad("missing \"f\"".into()))?;
        let arr = f
            .as_array()
            .ok_or_else(|| bad("\"f\" must be an array [fx, fy, fz]".into()))?;
        let comps: Vec<f64> = arr.iter().filter_map(number).collect();
        if comps.len() != arr.len() {
            return Err(bad("\"f\" holds a non-number (NaN or null?)".into()));
        }
        let (fx, fz) = match comps.len() {
            3 => (comps[0], comps[2]),
            // also accept the in-plane pair [fx, fz]
            2 => (comps[0], comps[1]),
            n => return Err(bad(format!("\"f\" has {n} components, expected 3"))),
        };
        if !fx.is_finite() || !fz.is_finite() || comps.iter().any(|c| !c.is_finite()) {
            return Err(bad("force is not finite".into()));
        }
        self.last_t = Some(t);
        Ok(Some(Item::Sample(Sample { t, f: [fx, fz] })))
    }
}

/// Parses a whole text; returns the items and the bad lines.
pub fn parse_all(text: &str) -> (Vec<Item>, Vec<BadLine>) {
    let mut r = Reader::new();
    let mut items = Vec::new();
    let mut bad = Vec::new();
    for line in text.lines() {
        match r.parse_line(line) {
            Ok(Some(i)) => items.push(i),
            Ok(None) => {}
            Err(b) => bad.push(b),
        }
    }
    (items, bad)
}

/// Writes samples as JSON lines (the format `parse_all` reads).
pub fn to_jsonl(samples: &[Sample]) -> String {
    let mut out = String::with_capacity(samples.len() * 48);
    for s in samples {
        out.push_str(&format!(
            "{{\"t\":{:.5},\"f\":[{:.4},0.0,{:.4}]}}\n",
            s.t, s.f[0], s.f[1]
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_good_and_reports_bad_lines() {
        let text = "{\"t\":0.0,\"f\":[1,2,3]}\n\n# comment\n{\"t\":0.01,\"f\":[NaN,0,0]}\n{\"t\":-0.5,\"f\":[0,0,0]}\nnot json\n{\"t\":0.02,\"f\":[4,0,5]}\n{\"t\":0.03,\"remove_agent\":\"confusion\"}\n";
        let (items, bad) = parse_all(text);
        assert_eq!(items.len(), 3);
        assert_eq!(items[0], Item::Sample(Sample { t: 0.0, f: [1.0, 3.0] }));
        assert_eq!(items[1], Item::Sample(Sample { t: 0.02, f: [4.0, 5.0] }));
        assert!(matches!(&items[2], Item::Command { command: Command::RemoveAgent(n), .. } if n == "confusion"));
        let lines: Vec<usize> = bad.iter().map(|b| b.line).collect();
        assert_eq!(lines, vec![4, 5, 6]);
        assert!(bad[0].reason.contains("NaN"), "{}", bad[0].reason);
        assert!(bad[1].reason.contains("backwards"));
    }

    #[test]
    fn rejects_null_and_wrong_arity() {
        let (items, bad) = parse_all("{\"t\":0,\"f\":[null,0,0]}\n{\"t\":0,\"f\":[1]}\n{\"f\":[1,2,3]}\n[1,2]\n");
        assert!(items.is_empty());
        assert_eq!(bad.len(), 4);
    }

    #[test]
    fn roundtrip() {
        let s = vec![Sample { t: 0.5, f: [1.25, -3.0] }];
        let (items, bad) = parse_all(&to_jsonl(&s));
        assert!(bad.is_empty());
        assert_eq!(items, vec![Item::Sample(s[0])]);
    }
}
