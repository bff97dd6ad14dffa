//! Diagnostics and strict JSON reading shared by every tactile reader.
//!
//! Takes: bytes from a file or a stream line (configuration files, force
//! lines), and rejections raised anywhere in the crate with a stable code.
//! Gives: [`Diagnostic`] (code, file, line, column, message; its exit class:
//! 1 input rejected, 2 usage or I/O), and [`strict_json`], which reads JSON
//! only if it is valid UTF-8, within a size cap and free of duplicate keys,
//! locating every failure by line and column; [`locate`] turns a path inside
//! a parsed document (`agents[2].terms[0].when`) back into its line and column.
//! Must never: recurse deeper than serde_json's own recursion limit, print a
//! diagnostic without its code, or depend on any other module of this crate.

use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use std::collections::HashSet;
use std::fmt;

/// Every rejection the tactile commands can report (see docs/tactile.md, "Diagnostics").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Code {
    /// A command-line value is out of range or malformed.
    Usage,
    /// A file cannot be opened or read.
    Read,
    /// The output cannot be written.
    Write,
    /// The output names the same file as an input.
    SameFile,
    /// A file or line is not valid UTF-8.
    Utf8,
    /// A file is larger than its size cap.
    TooLarge,
    /// Not JSON, or JSON of the wrong shape.
    Json,
    /// A JSON object holds the same key twice.
    DuplicateKey,
    /// A configuration value is out of range.
    BadValue,
    /// Two agents share a name.
    DuplicateAgent,
    /// More agents than the network hosts.
    TooManyAgents,
    /// A rule expression is malformed.
    ExprSyntax,
    /// A rule expression reads an unknown feature.
    ExprUnknown,
    /// A rule expression nests deeper than the cap.
    ExprDepth,
    /// A rule expression is longer than the cap.
    ExprLength,
    /// A force line lacks a field or has one of the wrong type.
    Field,
    /// A time or force is not finite or beyond the plausible range.
    Range,
    /// A sample's time is earlier than the previous one's.
    Backwards,
    /// A stream line is longer than the line cap.
    LineTooLong,
    /// A stream had lines but not one usable sample.
    NoSample,
    /// `tactile-eval --check`: a goal was missed.
    GoalMissed,
}

impl Code {
    /// Every code, in the order of the table in docs/tactile.md.
    pub const ALL: [Code; 21] = [
        Code::Usage,
        Code::Read,
        Code::Write,
        Code::SameFile,
        Code::Utf8,
        Code::TooLarge,
        Code::Json,
        Code::DuplicateKey,
        Code::BadValue,
        Code::DuplicateAgent,
        Code::TooManyAgents,
        Code::ExprSyntax,
        Code::ExprUnknown,
        Code::ExprDepth,
        Code::ExprLength,
        Code::Field,
        Code::Range,
        Code::Backwards,
        Code::LineTooLong,
        Code::NoSample,
        Code::GoalMissed,
    ];

    /// The stable code printed in brackets.
    pub fn as_str(self) -> &'static str {
        match self {
            Code::Usage => "T0001",
            Code::Read => "T0002",
            Code::Write => "T0003",
            Code::SameFile => "T0004",
            Code::Utf8 => "T0101",
            Code::TooLarge => "T0102",
            Code::Json => "T0103",
            Code::DuplicateKey => "T0104",
            Code::BadValue => "T0105",
            Code::DuplicateAgent => "T0106",
            Code::TooManyAgents => "T0107",
            Code::ExprSyntax => "T0110",
            Code::ExprUnknown => "T0111",
            Code::ExprDepth => "T0112",
            Code::ExprLength => "T0113",
            Code::Field => "T0201",
            Code::Range => "T0202",
            Code::Backwards => "T0203",
            Code::LineTooLong => "T0204",
            Code::NoSample => "T0205",
            Code::GoalMissed => "T0301",
        }
    }

    /// Process exit status: 2 for usage and I/O, 1 for rejected input.
    pub fn exit(self) -> u8 {
        match self {
            Code::Usage | Code::Read | Code::Write | Code::SameFile => 2,
            _ => 1,
        }
    }
}

/// One located, coded rejection.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub code: Code,
    /// The file (or `-` for standard input) the problem is in, when there is one.
    pub file: Option<String>,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column (characters), when known.
    pub column: Option<usize>,
    pub message: String,
}

impl Diagnostic {
    pub fn new(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            file: None,
            line: None,
            column: None,
            message: message.into(),
        }
    }

    pub fn at(mut self, line: usize, column: Option<usize>) -> Diagnostic {
        self.line = Some(line);
        self.column = column;
        self
    }

    pub fn in_file(mut self, file: &str) -> Diagnostic {
        self.file = Some(file.to_string());
        self
    }

    /// `FILE:LINE:COL` (as much of it as is known), empty when nothing is.
    pub fn location(&self) -> String {
        let mut s = self.file.clone().unwrap_or_default();
        if let Some(l) = self.line {
            if self.file.is_none() {
                s.push_str("line ");
            } else {
                s.push(':');
            }
            s.push_str(&l.to_string());
            if let Some(c) = self.column {
                s.push(':');
                s.push_str(&c.to_string());
            }
        }
        s
    }

    pub fn exit(&self) -> u8 {
        self.code.exit()
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let loc = self.location();
        if !loc.is_empty() {
            write!(f, "{loc}: ")?;
        }
        write!(f, "error[{}]: {}", self.code.as_str(), self.message)
    }
}

/// A number for a message: plain when of ordinary size, in exponent form otherwise.
pub fn num(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-4 && x.abs() < 1e9) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The message of a serde_json error without its " at line L column C" tail.
fn bare_message(e: &serde_json::Error) -> String {
    let full = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    full.strip_suffix(&tail).unwrap_or(&full).to_string()
}

/// A serde_json error as a located diagnostic (`code` for data errors; syntax
/// errors are always [`Code::Json`]).
pub fn from_json_error(e: &serde_json::Error, code: Code) -> Diagnostic {
    let code = if e.is_data() { code } else { Code::Json };
    let d = Diagnostic::new(code, bare_message(e));
    if e.line() > 0 {
        d.at(e.line(), Some(e.column()))
    } else {
        d
    }
}

/// Accepts any JSON value, failing on a duplicate key in any object.
struct UniqueKeys;

impl<'de> de::Deserialize<'de> for UniqueKeys {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueKeys)
    }
}

impl<'de> Visitor<'de> for UniqueKeys {
    type Value = UniqueKeys;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_i64<E>(self, _: i64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_u64<E>(self, _: u64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_f64<E>(self, _: f64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_str<E>(self, _: &str) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_unit<E>(self) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<UniqueKeys, A::Error> {
        while seq.next_element::<UniqueKeys>()?.is_some() {}
        Ok(UniqueKeys)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<UniqueKeys, A::Error> {
        let mut seen = HashSet::new();
        while let Some(k) = map.next_key::<String>()? {
            if !seen.insert(k.clone()) {
                return Err(de::Error::custom(format!("duplicate key \"{k}\"")));
            }
            map.next_value::<UniqueKeys>()?;
        }
        Ok(UniqueKeys)
    }
}

/// Where the first invalid UTF-8 byte is: (1-based line, 1-based column in characters).
pub fn utf8_position(bytes: &[u8], valid_up_to: usize) -> (usize, usize) {
    let before = &bytes[..valid_up_to];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    // valid up to here, so this cannot fail; count characters of the line so far
    let col = 1 + std::str::from_utf8(&before[start..]).map_or(0, |s| s.chars().count());
    (line, col)
}

/// Decodes UTF-8, locating the first invalid byte.
pub fn utf8(bytes: &[u8]) -> Result<&str, Diagnostic> {
    if let Some(problem) = gesturec_fsio::utf16_problem(bytes) {
        return Err(Diagnostic::new(
            Code::Utf8,
            format!("{problem}; {}", gesturec_fsio::UTF16_HELP),
        )
        .at(1, Some(1)));
    }
    std::str::from_utf8(bytes).map_err(|e| {
        let (line, col) = utf8_position(bytes, e.valid_up_to());
        Diagnostic::new(Code::Utf8, "not valid UTF-8").at(line, Some(col))
    })
}

/// Parses JSON text into `T`, rejecting duplicate keys (located) first;
/// errors of shape carry `code`.
pub fn strict_json<T: DeserializeOwned>(text: &str, code: Code) -> Result<T, Diagnostic> {
    serde_json::from_str::<UniqueKeys>(text).map_err(|e| {
        let c = if e.is_data() {
            Code::DuplicateKey
        } else {
            Code::Json
        };
        from_json_error(&e, c)
    })?;
    serde_json::from_str::<T>(text).map_err(|e| from_json_error(&e, code))
}

/// One step of a path into a JSON document.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A path into a JSON document, e.g. `agents[2].terms[0].when`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JsonPath(pub Vec<Seg>);

impl JsonPath {
    pub fn key(mut self, k: &str) -> JsonPath {
        self.0.push(Seg::Key(k.to_string()));
        self
    }
    pub fn index(mut self, i: usize) -> JsonPath {
        self.0.push(Seg::Index(i));
        self
    }
}

impl fmt::Display for JsonPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A rejection of a value at a path inside a parsed document.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub code: Code,
    pub path: JsonPath,
    pub message: String,
}

impl Invalid {
    pub fn new(code: Code, path: &JsonPath, message: impl Into<String>) -> Invalid {
        Invalid {
            code,
            path: path.clone(),
            message: message.into(),
        }
    }

    /// As a diagnostic located in `text` (the document it was found in);
    /// `line_offset` is added to the line (a stream line's number minus 1).
    pub fn locate_in(&self, text: &str, line_offset: usize) -> Diagnostic {
        let d = Diagnostic::new(self.code, format!("{}: {}", self.path, self.message));
        // a value left to its default is not in the text: point at the
        // nearest enclosing value that is
        let found = (0..=self.path.0.len())
            .rev()
            .find_map(|n| locate(text, &JsonPath(self.path.0[..n].to_vec())));
        match found {
            Some((l, c)) => d.at(l + line_offset, Some(c)),
            None => d.at(line_offset.max(1), None),
        }
    }
}

struct Scan<'a> {
    b: &'a [u8],
    i: usize,
}

impl Scan<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> Option<()> {
        self.ws();
        if self.b.get(self.i) == Some(&c) {
            self.i += 1;
            Some(())
        } else {
            None
        }
    }
    /// A string starting at `i`; returns its decoded text.
    fn string(&mut self) -> Option<String> {
        self.ws();
        let st = self.i;
        if self.b.get(self.i) != Some(&b'"') {
            return None;
        }
        self.i += 1;
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    let raw = std::str::from_utf8(&self.b[st..self.i]).ok()?;
                    return serde_json::from_str(raw).ok();
                }
                _ => self.i += 1,
            }
        }
        None
    }
    /// Skips one value (the text was accepted by serde_json, so its nesting is bounded).
    fn skip(&mut self) -> Option<()> {
        self.ws();
        match *self.b.get(self.i)? {
            b'"' => self.string().map(|_| ()),
            b'{' => {
                self.i += 1;
                if self.eat(b'}').is_some() {
                    return Some(());
                }
                loop {
                    self.string()?;
                    self.eat(b':')?;
                    self.skip()?;
                    if self.eat(b',').is_none() {
                        return self.eat(b'}');
                    }
                }
            }
            b'[' => {
                self.i += 1;
                if self.eat(b']').is_some() {
                    return Some(());
                }
                loop {
                    self.skip()?;
                    if self.eat(b',').is_none() {
                        return self.eat(b']');
                    }
                }
            }
            _ => {
                while self.i < self.b.len()
                    && !matches!(
                        self.b[self.i],
                        b',' | b'}' | b']' | b' ' | b'\n' | b'\r' | b'\t'
                    )
                {
                    self.i += 1;
                }
                Some(())
            }
        }
    }
    /// Byte offset of the value at `path` from the value starting here.
    fn find(&mut self, path: &[Seg]) -> Option<usize> {
        self.ws();
        let Some(first) = path.first() else {
            return Some(self.i);
        };
        match first {
            Seg::Key(k) => {
                self.eat(b'{')?;
                if self.eat(b'}').is_some() {
                    return None;
                }
                loop {
                    let key = self.string()?;
                    self.eat(b':')?;
                    if &key == k {
                        return self.find(&path[1..]);
                    }
                    self.skip()?;
                    self.eat(b',')?;
                }
            }
            Seg::Index(n) => {
                self.eat(b'[')?;
                for _ in 0..*n {
                    self.skip()?;
                    self.eat(b',')?;
                }
                self.find(&path[1..])
            }
        }
    }
}

/// Line and column (1-based, columns in characters) of the value at `path`
/// in `text`, a JSON document serde_json has accepted.
pub fn locate(text: &str, path: &JsonPath) -> Option<(usize, usize)> {
    let mut s = Scan {
        b: text.as_bytes(),
        i: 0,
    };
    let off = s.find(&path.0)?;
    let before = text.get(..off)?;
    let line = 1 + before.matches('\n').count();
    let start = before.rfind('\n').map_or(0, |p| p + 1);
    Some((line, 1 + before[start..].chars().count()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_classed() {
        let mut seen = HashSet::new();
        for c in Code::ALL {
            assert!(seen.insert(c.as_str()), "{c:?}");
            assert_eq!(c.exit() == 2, c.as_str().starts_with("T000"), "{c:?}");
        }
    }

    #[test]
    fn numbers_stay_short() {
        assert_eq!(num(1.7e308), "1.7e308");
        assert_eq!(num(-1.0), "-1");
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(1e-9), "1e-9");
    }

    #[test]
    fn duplicate_keys_are_located() {
        let e = strict_json::<serde_json::Value>(
            "{\"a\": 1,\n \"b\": {\"c\": 1, \"c\": 2}}",
            Code::Json,
        )
        .unwrap_err();
        assert_eq!(e.code, Code::DuplicateKey);
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("\"c\""), "{}", e.message);
        assert!(
            strict_json::<serde_json::Value>("{\"a\": [{\"c\": 1}, {\"c\": 2}]}", Code::Json)
                .is_ok()
        );
        let e = strict_json::<serde_json::Value>("{\"a\": ", Code::Json).unwrap_err();
        assert_eq!(e.code, Code::Json);
    }

    #[test]
    fn invalid_utf8_is_located() {
        let e = utf8(b"ok\nab\xffc").unwrap_err();
        assert_eq!((e.code, e.line, e.column), (Code::Utf8, Some(2), Some(3)));
        let mut b = "é\néx".as_bytes().to_vec();
        b.push(0xc3);
        let e = utf8(&b).unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(3)));
    }

    #[test]
    fn paths_are_located() {
        let text = "{\n  \"agents\": [\n    {\"name\": \"a\", \"s\": \"x,]}\"},\n    {\"name\": \"b\",\n     \"terms\": [1, {\"when\": \"q\"}]}\n  ]\n}";
        let p = JsonPath::default()
            .key("agents")
            .index(1)
            .key("terms")
            .index(1)
            .key("when");
        assert_eq!(p.to_string(), "agents[1].terms[1].when");
        assert_eq!(locate(text, &p), Some((5, 28)));
        let p = JsonPath::default().key("agents").index(0).key("s");
        assert_eq!(locate(text, &p), Some((3, 24)));
        assert_eq!(locate(text, &JsonPath::default().key("nope")), None);
        let inv = Invalid::new(
            Code::BadValue,
            &JsonPath::default().key("agents").index(1).key("absent"),
            "x",
        );
        let d = inv.locate_in(text, 0);
        assert_eq!(
            (d.line, d.column),
            (Some(4), Some(5)),
            "the enclosing agent"
        );
        assert_eq!(
            locate(text, &JsonPath::default().key("agents").index(5)),
            None
        );
    }
}
