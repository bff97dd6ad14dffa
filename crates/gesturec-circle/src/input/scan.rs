//! A byte scanner for the well-formed arena (issue 16: 1,000 robots under
//! 1 s): the document as `circle-synth` and most writers give it, read in one
//! pass with no JSON tree and no serde visitor per field.
//!
//! Takes: the sanitized arena text. Gives: `None` as soon as anything is not
//! of the plain shape (the serde paths then read it and give their exact
//! result), otherwise exactly what the serde fast path gives. Never: accepts
//! a document the serde paths reject, or gives a number another value: it
//! computes only numbers of at most 15 significant digits without an exponent,
//! which serde_json (with or without `float_roundtrip`) and this scanner both
//! compute as one correctly rounded operation on exact operands, and hands
//! every other number to serde_json.
//!
//! The plain shape: an object with the keys `format`, `version`, `image`,
//! `robots` (and optionally `truth`, `scenario`), each once; `robots` an array
//! of objects with exactly the keys `id` and `frames`; every frame an object
//! with the keys `t`, `face`, `hand` (each once, any order), each a number,
//! `null` or an array of at most three numbers. Strings without escapes or
//! control characters; nesting at most 64 deep.

use super::{Field, FrameSlot, Skipped};
use crate::input::Frame;
use serde_json::Value;

/// Powers of ten exactly representable as f64 (up to 1e22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// One robot as scanned: its id value, accepted frames and skipped ones.
pub(super) type ScannedRobot = (Value, Vec<Frame>, Vec<Skipped>);

/// What the scanner read of the document: the header values and every
/// robot's id value and validated frames.
pub(super) struct Scanned {
    pub format: Value,
    pub version: Value,
    pub image: Value,
    pub robots: Vec<ScannedRobot>,
}

struct Scan<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Scan<'a> {
    #[inline]
    fn ws(&mut self) {
        loop {
            // Runs of spaces (the indentation of pretty-printed JSON) eight
            // bytes at a time: the first byte that is not a space ends it.
            if let Some(chunk) = self.b.get(self.i..self.i + 8) {
                let mut w = [0u8; 8];
                w.copy_from_slice(chunk);
                let x = u64::from_le_bytes(w) ^ 0x2020_2020_2020_2020;
                let n = (x.trailing_zeros() / 8) as usize;
                self.i += n;
                if n == 8 {
                    continue;
                }
            }
            match self.b.get(self.i) {
                Some(b' ' | b'\n' | b'\r' | b'\t') => self.i += 1,
                _ => return,
            }
        }
    }

    /// The next non-whitespace byte (not consumed).
    #[inline]
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.b.get(self.i).copied()
    }

    /// After a member of a list or an object closed by `close`: a comma (false: more
    /// follow) or `close` (true: the end), consumed; anything else fails the document.
    #[inline]
    fn member_end(&mut self, close: u8) -> Option<bool> {
        match self.peek()? {
            b',' => {
                self.i += 1;
                Some(false)
            }
            c if c == close => {
                self.i += 1;
                Some(true)
            }
            _ => None,
        }
    }

    #[inline]
    fn eat(&mut self, c: u8) -> Option<()> {
        if self.peek()? == c {
            self.i += 1;
            Some(())
        } else {
            None
        }
    }

    /// A string without escapes or control characters (the text is UTF-8,
    /// and the quotes are ASCII, so the slice is valid UTF-8).
    #[inline]
    fn string(&mut self) -> Option<&'a [u8]> {
        self.eat(b'"')?;
        let start = self.i;
        loop {
            let c = *self.b.get(self.i)?;
            if c == b'"' {
                let s = &self.b[start..self.i];
                self.i += 1;
                return Some(s);
            }
            if c == b'\\' || c < 0x20 {
                return None;
            }
            self.i += 1;
        }
    }

    /// A number. `-?(0|[1-9][0-9]*)(\.[0-9]+)?` of at most 15 digits is
    /// computed here; any other (longer, or with an exponent) is handed to
    /// serde_json itself, as the serde paths read it. What follows is checked
    /// by the caller (a delimiter).
    #[inline]
    fn number(&mut self) -> Option<f64> {
        self.ws();
        let start = self.i;
        match self.short_number() {
            Some(x) => Some(x),
            None => {
                self.i = start;
                self.skip_number()?;
                let tok = std::str::from_utf8(&self.b[start..self.i]).ok()?;
                serde_json::from_str::<f64>(tok).ok()
            }
        }
    }

    #[inline]
    fn short_number(&mut self) -> Option<f64> {
        let neg = self.b.get(self.i) == Some(&b'-');
        if neg {
            self.i += 1;
        }
        let mut sig: u64 = 0;
        let mut digits = 0usize;
        let first = *self.b.get(self.i)?;
        if first == b'0' {
            self.i += 1;
            digits = 1;
        } else if first.is_ascii_digit() {
            while let Some(&c) = self.b.get(self.i) {
                if !c.is_ascii_digit() {
                    break;
                }
                sig = sig * 10 + (c - b'0') as u64;
                digits += 1;
                self.i += 1;
                if digits > 15 {
                    return None;
                }
            }
        } else {
            return None;
        }
        let mut frac = 0usize;
        if self.b.get(self.i) == Some(&b'.') {
            self.i += 1;
            while let Some(&c) = self.b.get(self.i) {
                if !c.is_ascii_digit() {
                    break;
                }
                sig = sig * 10 + (c - b'0') as u64;
                digits += 1;
                frac += 1;
                self.i += 1;
                if digits > 15 {
                    return None;
                }
            }
            if frac == 0 {
                return None;
            }
        }
        if matches!(self.b.get(self.i), Some(b'e' | b'E')) {
            return None;
        }
        // sig < 10^15 < 2^53: exact; the division is correctly rounded.
        let mut f = sig as f64;
        if frac > 0 {
            f /= POW10[frac];
        }
        Some(if neg { -f } else { f })
    }

    /// Skip one JSON value, strictly (anything unusual: `None`), returning
    /// its text.
    fn skip_value(&mut self, depth: usize) -> Option<&'a str> {
        if depth > 64 {
            return None;
        }
        let start = {
            self.ws();
            self.i
        };
        match self.peek()? {
            b'"' => {
                self.string()?;
            }
            b'{' => {
                self.i += 1;
                if self.peek()? == b'}' {
                    self.i += 1;
                } else {
                    loop {
                        self.string()?;
                        self.eat(b':')?;
                        self.skip_value(depth + 1)?;
                        if self.member_end(b'}')? {
                            break;
                        }
                    }
                }
            }
            b'[' => {
                self.i += 1;
                if self.peek()? == b']' {
                    self.i += 1;
                } else {
                    loop {
                        self.skip_value(depth + 1)?;
                        if self.member_end(b']')? {
                            break;
                        }
                    }
                }
            }
            b't' => self.literal(b"true")?,
            b'f' => self.literal(b"false")?,
            b'n' => self.literal(b"null")?,
            _ => self.skip_number()?,
        }
        // Only a delimiter may follow a value.
        match self.peek() {
            None | Some(b',' | b']' | b'}') => {}
            _ => return None,
        }
        std::str::from_utf8(&self.b[start..self.i]).ok()
    }

    /// A number of any length, by the JSON grammar only (its value is not
    /// needed): `-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?`.
    fn skip_number(&mut self) -> Option<()> {
        let digits = |s: &mut Self| -> usize {
            let from = s.i;
            while s.b.get(s.i).is_some_and(u8::is_ascii_digit) {
                s.i += 1;
            }
            s.i - from
        };
        if self.b.get(self.i) == Some(&b'-') {
            self.i += 1;
        }
        match self.b.get(self.i) {
            Some(b'0') => self.i += 1,
            Some(b'1'..=b'9') => {
                digits(self);
            }
            _ => return None,
        }
        if self.b.get(self.i) == Some(&b'.') {
            self.i += 1;
            if digits(self) == 0 {
                return None;
            }
        }
        if matches!(self.b.get(self.i), Some(b'e' | b'E')) {
            self.i += 1;
            if matches!(self.b.get(self.i), Some(b'+' | b'-')) {
                self.i += 1;
            }
            if digits(self) == 0 {
                return None;
            }
        }
        Some(())
    }

    fn literal(&mut self, w: &[u8]) -> Option<()> {
        if self.b[self.i..].starts_with(w) {
            self.i += w.len();
            Some(())
        } else {
            None
        }
    }

    /// A frame field: a number, null, or an array of at most three numbers.
    #[inline]
    fn field(&mut self) -> Option<Field> {
        let f = match self.peek()? {
            b'n' => {
                self.literal(b"null")?;
                Field::Null
            }
            b'[' => {
                self.i += 1;
                let mut xs = [0.0; 3];
                let mut n = 0usize;
                if self.peek()? == b']' {
                    self.i += 1;
                } else {
                    loop {
                        if n == 3 {
                            return None;
                        }
                        xs[n] = self.number()?;
                        n += 1;
                        if self.member_end(b']')? {
                            break;
                        }
                    }
                }
                Field::Nums(n as u8, xs)
            }
            _ => Field::Num(self.number()?),
        };
        Some(f)
    }

    /// One frame object into its slot.
    #[inline]
    fn frame(&mut self) -> Option<FrameSlot> {
        self.eat(b'{')?;
        let mut slot = FrameSlot {
            object: true,
            t: None,
            face: None,
            hand: None,
        };
        if self.peek()? == b'}' {
            self.i += 1;
            return Some(slot);
        }
        loop {
            let key = self.string()?;
            self.eat(b':')?;
            let place = match key {
                b"t" => &mut slot.t,
                b"face" => &mut slot.face,
                b"hand" => &mut slot.hand,
                _ => return None,
            };
            if place.is_some() {
                return None;
            }
            *place = Some(self.field()?);
            if self.member_end(b'}')? {
                return Some(slot);
            }
        }
    }

    /// A robot's `frames` array, validated as the serde fast path does.
    fn frames(&mut self, scratch: &mut Vec<Frame>) -> Option<(Vec<Frame>, Vec<Skipped>)> {
        self.eat(b'[')?;
        scratch.clear();
        let mut skipped = Vec::new();
        if self.peek()? == b']' {
            self.i += 1;
            return Some((Vec::new(), skipped));
        }
        let mut last_t = None;
        let mut index = 0;
        loop {
            let slot = self.frame()?;
            match slot.parse(last_t) {
                Ok(f) => {
                    last_t = Some(f.t);
                    scratch.push(f);
                }
                Err(reason) => skipped.push(Skipped {
                    index,
                    line: None,
                    reason,
                }),
            }
            index += 1;
            if self.member_end(b']')? {
                break;
            }
        }
        Some((scratch.as_slice().to_vec(), skipped))
    }

    fn robot(&mut self, scratch: &mut Vec<Frame>) -> Option<ScannedRobot> {
        self.eat(b'{')?;
        let mut id: Option<Value> = None;
        let mut frames = None;
        loop {
            let key = self.string()?;
            self.eat(b':')?;
            match key {
                b"id" if id.is_none() => {
                    id = Some(super::parse_strict(self.skip_value(0)?).ok()?);
                }
                b"frames" if frames.is_none() => frames = Some(self.frames(scratch)?),
                _ => return None,
            }
            if self.member_end(b'}')? {
                break;
            }
        }
        let (frames, skipped) = frames?;
        Some((id?, frames, skipped))
    }
}

/// Scan the plain arena; `None` if anything is not of the plain shape.
pub(super) fn scan(text: &str) -> Option<Scanned> {
    let mut s = Scan {
        b: text.as_bytes(),
        i: 0,
    };
    s.eat(b'{')?;
    let (mut format, mut version, mut image) = (None, None, None);
    let mut robots: Option<Vec<ScannedRobot>> = None;
    let (mut truth, mut scenario) = (false, false);
    let mut scratch = Vec::new();
    if s.peek()? == b'}' {
        return None;
    }
    loop {
        let key = s.string()?;
        s.eat(b':')?;
        let header = |s: &mut Scan, slot: &mut Option<Value>| -> Option<()> {
            if slot.is_some() {
                return None;
            }
            *slot = Some(super::parse_strict(s.skip_value(0)?).ok()?);
            Some(())
        };
        match key {
            b"format" => header(&mut s, &mut format)?,
            b"version" => header(&mut s, &mut version)?,
            b"image" => header(&mut s, &mut image)?,
            b"truth" | b"scenario" => {
                let seen = if key == b"truth" {
                    &mut truth
                } else {
                    &mut scenario
                };
                if *seen {
                    return None;
                }
                *seen = true;
                s.skip_value(0)?;
            }
            b"robots" if robots.is_none() => {
                s.eat(b'[')?;
                let mut rs = Vec::new();
                if s.peek()? == b']' {
                    s.i += 1;
                } else {
                    loop {
                        rs.push(s.robot(&mut scratch)?);
                        if s.member_end(b']')? {
                            break;
                        }
                    }
                }
                robots = Some(rs);
            }
            _ => return None,
        }
        if s.member_end(b'}')? {
            break;
        }
    }
    if s.peek().is_some() {
        return None;
    }
    Some(Scanned {
        format: format?,
        version: version?,
        image: image?,
        robots: robots?,
    })
}
