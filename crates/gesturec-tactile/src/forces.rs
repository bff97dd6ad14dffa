//! Force stream input.
//!
//! Takes: JSON lines, one force/torque sample per line,
//! `{"t": seconds, "f": [fx, fy, fz]}` in newtons (wrist sensor already
//! rotated into the trajectory frame; `fy` is out of plane and ignored), at
//! any fixed rate. A line may instead carry a run-time network command:
//! `{"t": s, "remove_agent": "confusion"}` or `{"t": s, "add_agent": {..agent config..}}`.
//! Blank lines and lines starting with `#` are ignored.
//! Gives: validated samples and commands (an added agent's configuration
//! fully checked), and a coded diagnostic with line and column for every bad
//! line (invalid UTF-8, not JSON, duplicate key, missing field, non-finite or
//! absurd value, time going backwards).
//! Must never: panic on outside input, drop a bad line silently, reorder
//! samples, or accept a time or force beyond [`MAX_TIME`] / [`MAX_FORCE`]
//! (non-finite or absurd values are rejected with their line, never clamped).

use crate::agents::{build, AgentConfig};
use crate::diag::{
    from_json_error, num, strict_json, utf8, Code, Diagnostic, Invalid, JsonPath, Seg,
};
pub use crate::nudge::Sample;
use serde_json::Value;

/// Largest |time| accepted (s, about 31 years).
pub const MAX_TIME: f64 = 1e9;
/// Largest |force component| accepted (N); a wrist sensor reads hundreds.
pub const MAX_FORCE: f64 = 1e5;

/// A run-time change of the agent network carried in the stream (an added
/// agent's configuration has already been checked).
#[derive(Debug, Clone)]
pub enum Command {
    AddAgent(Box<AgentConfig>),
    RemoveAgent(String),
}

#[derive(Debug, Clone)]
pub enum Item {
    Sample(Sample),
    Command { t: f64, command: Command },
}

/// Incremental, order-checking parser of the force stream.
#[derive(Debug, Default)]
pub struct Reader {
    last_t: Option<f64>,
    line: usize,
}

impl Reader {
    pub fn new() -> Reader {
        Reader::default()
    }

    /// Parses the next line (its bytes, without the newline). `Ok(None)` for
    /// blank and comment lines; a rejection carries its line and column.
    pub fn parse_line(&mut self, bytes: &[u8]) -> Result<Option<Item>, Diagnostic> {
        self.line += 1;
        let line = self.line;
        let text = utf8(bytes).map_err(|d| {
            let column = d.column;
            d.at(line, column)
        })?;
        self.parse_text(text).map_err(|d| {
            let column = d.column;
            d.at(line, column)
        })
    }

    fn parse_text(&mut self, text: &str) -> Result<Option<Item>, Diagnostic> {
        let trimmed = text.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            return Ok(None);
        }
        let lead = text.len() - text.trim_start().len();
        let here = |inv: Invalid| {
            let mut d = inv.locate_in(trimmed, 0);
            if !matches!(inv.path.0.first(), Some(Seg::Key(k)) if k == "add_agent") {
                // the column already points at the field
                d.message = inv.message.clone();
            }
            d.column = d.column.map(|c| c + text[..lead].chars().count());
            d
        };
        let root = JsonPath::default();
        let v: Value = strict_json(trimmed, Code::Json).map_err(|mut d| {
            if d.code == Code::Json && (trimmed.contains("NaN") || trimmed.contains("Infinity")) {
                d.code = Code::Range;
                d.message = format!(
                    "non-finite number (NaN or Infinity) is not JSON: {}",
                    d.message
                );
            } else if d.code == Code::Json {
                d.message = format!("not JSON: {}", d.message);
            }
            d.column = d.column.map(|c| c + text[..lead].chars().count());
            d
        })?;
        let obj = v
            .as_object()
            .ok_or_else(|| here(Invalid::new(Code::Field, &root, "not a JSON object")))?;
        let t = match obj.get("t") {
            Some(tv) => tv.as_f64().ok_or_else(|| {
                here(Invalid::new(
                    Code::Field,
                    &root.clone().key("t"),
                    "\"t\" is not a number",
                ))
            })?,
            None => return Err(here(Invalid::new(Code::Field, &root, "missing \"t\""))),
        };
        if !(t.is_finite() && t.abs() <= MAX_TIME) {
            return Err(here(Invalid::new(
                Code::Range,
                &root.clone().key("t"),
                format!(
                    "\"t\" = {} s is beyond the plausible range of +-{MAX_TIME:e} s",
                    num(t)
                ),
            )));
        }
        if let Some(last) = self.last_t {
            if t < last {
                return Err(here(Invalid::new(
                    Code::Backwards,
                    &root.clone().key("t"),
                    format!("time goes backwards ({} after {})", num(t), num(last)),
                )));
            }
        }
        if let Some(name) = obj.get("remove_agent") {
            let name = name.as_str().ok_or_else(|| {
                here(Invalid::new(
                    Code::Field,
                    &root.clone().key("remove_agent"),
                    "\"remove_agent\" must be an agent name",
                ))
            })?;
            self.last_t = Some(t);
            return Ok(Some(Item::Command {
                t,
                command: Command::RemoveAgent(name.to_string()),
            }));
        }
        if let Some(cfg) = obj.get("add_agent") {
            let path = root.clone().key("add_agent");
            let c: AgentConfig = serde_json::from_value(cfg.clone()).map_err(|e| {
                let d = from_json_error(&e, Code::Json);
                here(Invalid::new(
                    d.code,
                    &path,
                    format!("bad agent config: {}", d.message),
                ))
            })?;
            build(&c, &path).map_err(here)?;
            self.last_t = Some(t);
            return Ok(Some(Item::Command {
                t,
                command: Command::AddAgent(Box::new(c)),
            }));
        }
        let fpath = root.clone().key("f");
        let f = obj
            .get("f")
            .ok_or_else(|| here(Invalid::new(Code::Field, &root, "missing \"f\"")))?;
        let arr = f.as_array().ok_or_else(|| {
            here(Invalid::new(
                Code::Field,
                &fpath,
                "\"f\" must be an array [fx, fy, fz]",
            ))
        })?;
        if arr.len() != 2 && arr.len() != 3 {
            return Err(here(Invalid::new(
                Code::Field,
                &fpath,
                format!(
                    "\"f\" has {} components, expected 3 (or the in-plane pair)",
                    arr.len()
                ),
            )));
        }
        let mut comps = Vec::with_capacity(3);
        for (i, c) in arr.iter().enumerate() {
            let x = c.as_f64().ok_or_else(|| {
                here(Invalid::new(
                    Code::Field,
                    &fpath.clone().index(i),
                    "\"f\" holds a non-number (NaN or null?)",
                ))
            })?;
            if !(x.is_finite() && x.abs() <= MAX_FORCE) {
                return Err(here(Invalid::new(
                    Code::Range,
                    &fpath.clone().index(i),
                    format!(
                        "force component {} N is beyond the plausible range of +-{MAX_FORCE:e} N",
                        num(x)
                    ),
                )));
            }
            comps.push(x);
        }
        // [fx, fy, fz], or the in-plane pair [fx, fz]
        let (fx, fz) = if comps.len() == 3 {
            (comps[0], comps[2])
        } else {
            (comps[0], comps[1])
        };
        self.last_t = Some(t);
        Ok(Some(Item::Sample(Sample { t, f: [fx, fz] })))
    }
}

/// Parses a whole text; returns the items and the rejected lines.
pub fn parse_all(text: &str) -> (Vec<Item>, Vec<Diagnostic>) {
    let mut r = Reader::new();
    let mut items = Vec::new();
    let mut bad = Vec::new();
    for line in text.lines() {
        match r.parse_line(line.as_bytes()) {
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

    fn sample(i: &Item) -> Option<Sample> {
        match i {
            Item::Sample(s) => Some(*s),
            _ => None,
        }
    }

    #[test]
    fn parses_good_and_reports_bad_lines() {
        let text = "{\"t\":0.0,\"f\":[1,2,3]}\n\n# comment\n{\"t\":0.01,\"f\":[NaN,0,0]}\n{\"t\":-0.5,\"f\":[0,0,0]}\nnot json\n{\"t\":0.02,\"f\":[4,0,5]}\n{\"t\":0.03,\"remove_agent\":\"confusion\"}\n";
        let (items, bad) = parse_all(text);
        assert_eq!(items.len(), 3);
        assert_eq!(
            sample(&items[0]),
            Some(Sample {
                t: 0.0,
                f: [1.0, 3.0]
            })
        );
        assert_eq!(
            sample(&items[1]),
            Some(Sample {
                t: 0.02,
                f: [4.0, 5.0]
            })
        );
        assert!(
            matches!(&items[2], Item::Command { command: Command::RemoveAgent(n), .. } if n == "confusion")
        );
        let lines: Vec<Option<usize>> = bad.iter().map(|b| b.line).collect();
        assert_eq!(lines, vec![Some(4), Some(5), Some(6)]);
        assert_eq!(bad[0].code, Code::Range);
        assert!(bad[0].message.contains("NaN"), "{}", bad[0]);
        assert_eq!(
            (bad[1].code, bad[1].column),
            (Code::Backwards, Some(6)),
            "{}",
            bad[1]
        );
        assert_eq!(bad[2].code, Code::Json);
    }

    #[test]
    fn rejects_null_wrong_arity_duplicates_and_absurd_values() {
        let (items, bad) = parse_all(concat!(
            "{\"t\":0,\"f\":[null,0,0]}\n{\"t\":0,\"f\":[1]}\n{\"f\":[1,2,3]}\n[1,2]\n",
            "{\"t\":0,\"t\":1,\"f\":[0,0,0]}\n{\"t\":0,\"f\":[1.7e308,0,0]}\n{\"t\":1e300,\"f\":[0,0,0]}\n",
            "  {\"t\":0,\"f\":[0,0,1e6]}\n"
        ));
        assert!(items.is_empty());
        let codes: Vec<Code> = bad.iter().map(|b| b.code).collect();
        use Code::*;
        assert_eq!(
            codes,
            vec![
                Field,
                Field,
                Field,
                Field,
                DuplicateKey,
                Range,
                Range,
                Range
            ]
        );
        assert_eq!(bad[0].column, Some(13), "{}", bad[0]);
        assert_eq!(bad[7].column, Some(19), "{}", bad[7]);
    }

    #[test]
    fn invalid_utf8_is_located() {
        let mut r = Reader::new();
        assert!(r.parse_line(b"{\"t\":0,\"f\":[0,0,0]}").unwrap().is_some());
        let e = r
            .parse_line(b"{\"t\":0.1,\"f\":[0,0,0],\"x\":\"\xc3\x28\"}")
            .unwrap_err();
        assert_eq!(
            (e.code, e.line, e.column),
            (Code::Utf8, Some(2), Some(27)),
            "{e}"
        );
    }

    #[test]
    fn added_agents_are_checked_at_their_line() {
        let line = r#"{"t":1,"add_agent":{"kind":"interpretation","name":"x","action":{"shape":"cross"},"terms":[{"when":"corner &&","weight":1}]}}"#;
        let (items, bad) = parse_all(line);
        assert!(items.is_empty());
        assert_eq!(
            (bad[0].code, bad[0].line, bad[0].column),
            (Code::ExprSyntax, Some(1), Some(100)),
            "{}",
            bad[0]
        );
        let deep = format!(
            r#"{{"t":1,"add_agent":{{"kind":"interpretation","name":"x","action":{{"shape":"cross"}},"terms":[{{"when":"{}corner{}","weight":1}}]}}}}"#,
            "(".repeat(100_000),
            ")".repeat(100_000)
        );
        assert_eq!(parse_all(&deep).1[0].code, Code::ExprLength);
        let (_, bad) = parse_all(r#"{"t":1,"add_agent":{"kind":"robot","name":"x"}}"#);
        assert_eq!(
            (bad[0].code, bad[0].column),
            (Code::Json, Some(20)),
            "{}",
            bad[0]
        );
    }

    #[test]
    fn roundtrip() {
        let s = vec![Sample {
            t: 0.5,
            f: [1.25, -3.0],
        }];
        let (items, bad) = parse_all(&to_jsonl(&s));
        assert!(bad.is_empty());
        assert_eq!(
            items.iter().map(sample).collect::<Vec<_>>(),
            vec![Some(s[0])]
        );
    }
}
