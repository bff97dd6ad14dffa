//! The fast path for the common shape of a gesturec-session frame line:
//! `{"t":…,"hands":[{"handedness":"…","score":…,"landmarks":[[x,y,z]×21]}…]}`
//! (keys in any order, `meta` not allowed here). Anything else — unknown keys,
//! escapes, wrong counts, non-finite numbers, odd whitespace is fine — makes it
//! return `false`, and the full serde_json path diagnoses the line. Both paths
//! accept exactly the same valid lines with the same values.
//!
//! Must never: accept a line the full reader would reject, or give other values.

use crate::hands::landmarks::HandObs;

#[derive(Default, Debug)]
pub struct FastFrame {
    pub t: f64,
    pub hands: Vec<HandObs>,
}

struct P<'a> {
    s: &'a [u8],
    i: usize,
}

impl<'a> P<'a> {
    #[inline]
    fn ws(&mut self) {
        while let Some(b) = self.s.get(self.i) {
            if matches!(b, b' ' | b'\t' | b'\n' | b'\r') {
                self.i += 1;
            } else {
                break;
            }
        }
    }
    #[inline]
    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    #[inline]
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    /// A string without escapes or control characters.
    fn string(&mut self) -> Option<&'a [u8]> {
        if !self.eat(b'"') {
            return None;
        }
        let start = self.i;
        loop {
            let b = *self.s.get(self.i)?;
            if b == b'"' {
                let out = &self.s[start..self.i];
                self.i += 1;
                return Some(out);
            }
            if b == b'\\' || b < 0x20 {
                return None;
            }
            self.i += 1;
        }
    }
    fn null(&mut self) -> bool {
        self.ws();
        if self.s.get(self.i..self.i + 4) == Some(b"null") {
            self.i += 4;
            true
        } else {
            false
        }
    }
    /// A JSON number (strict grammar), finite.
    fn number(&mut self) -> Option<f64> {
        self.ws();
        let s = self.s;
        let start = self.i;
        let mut i = self.i;
        let neg = s.get(i) == Some(&b'-');
        if neg {
            i += 1;
        }
        let mut mant: u64 = 0;
        let mut ndig = 0u32;
        let mut exp: i32 = 0;
        match s.get(i) {
            Some(b'0') => {
                i += 1;
            }
            Some(b'1'..=b'9') => {
                while let Some(&d @ b'0'..=b'9') = s.get(i) {
                    if ndig < 19 {
                        mant = mant * 10 + u64::from(d - b'0');
                        if mant != 0 {
                            ndig += 1;
                        }
                    } else {
                        exp += 1;
                    }
                    i += 1;
                }
            }
            _ => return None,
        }
        if s.get(i) == Some(&b'.') {
            i += 1;
            let fs = i;
            while let Some(&d @ b'0'..=b'9') = s.get(i) {
                if ndig < 19 {
                    mant = mant * 10 + u64::from(d - b'0');
                    if mant != 0 {
                        ndig += 1;
                    }
                    exp -= 1;
                }
                i += 1;
            }
            if i == fs {
                return None;
            }
        }
        let mut has_e = false;
        if matches!(s.get(i), Some(b'e' | b'E')) {
            has_e = true;
            i += 1;
            if matches!(s.get(i), Some(b'+' | b'-')) {
                i += 1;
            }
            let es = i;
            while let Some(b'0'..=b'9') = s.get(i) {
                i += 1;
            }
            if i == es {
                return None;
            }
        }
        self.i = i;
        let v = if !has_e && ndig < 19 && mant <= (1u64 << 53) && (-22..=22).contains(&exp) {
            // Clinger's fast path: exact mantissa, exact power of ten, one rounding.
            const P10: [f64; 23] = [
                1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14,
                1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
            ];
            let m = mant as f64;
            let v = if exp >= 0 {
                m * P10[exp as usize]
            } else {
                m / P10[(-exp) as usize]
            };
            if neg {
                -v
            } else {
                v
            }
        } else {
            std::str::from_utf8(&s[start..i])
                .ok()?
                .parse::<f64>()
                .ok()?
        };
        if v.is_finite() {
            Some(v)
        } else {
            None
        }
    }

    fn hand(&mut self, out: &mut Vec<HandObs>) -> Option<()> {
        if !self.eat(b'{') {
            return None;
        }
        let mut handedness = None;
        let mut score = None;
        let mut lms: Option<crate::hands::landmarks::Landmarks> = None;
        let mut seen = 0u8;
        if !self.eat(b'}') {
            loop {
                let key = self.string()?;
                if !self.eat(b':') {
                    return None;
                }
                let bit = match key {
                    b"handedness" => {
                        if !self.null() {
                            handedness =
                                Some(std::str::from_utf8(self.string()?).ok()?.to_string());
                        }
                        1
                    }
                    b"score" => {
                        if self.peek() == Some(b'"') {
                            self.string()?;
                        } else if !self.null() {
                            score = Some(self.number()?);
                        }
                        2
                    }
                    b"landmarks" => {
                        let mut a = [[0.0f64; 3]; 21];
                        if !self.eat(b'[') {
                            return None;
                        }
                        for (j, p) in a.iter_mut().enumerate() {
                            if j > 0 && !self.eat(b',') {
                                return None;
                            }
                            if !self.eat(b'[') {
                                return None;
                            }
                            p[0] = self.number()?;
                            if !self.eat(b',') {
                                return None;
                            }
                            p[1] = self.number()?;
                            if !self.eat(b',') {
                                return None;
                            }
                            p[2] = self.number()?;
                            if !self.eat(b']') {
                                return None;
                            }
                        }
                        if !self.eat(b']') {
                            return None;
                        }
                        lms = Some(a);
                        4
                    }
                    _ => return None,
                };
                if seen & bit != 0 {
                    return None;
                }
                seen |= bit;
                if self.eat(b',') {
                    continue;
                }
                if self.eat(b'}') {
                    break;
                }
                return None;
            }
        }
        out.push(HandObs {
            handedness,
            score,
            landmarks: lms?,
        });
        Some(())
    }
}

/// Parses `line` into `out`; false when the line is not of the common shape.
pub fn parse_frame(line: &[u8], out: &mut FastFrame) -> bool {
    out.hands.clear();
    parse_inner(line, out).is_some()
}

fn parse_inner(line: &[u8], out: &mut FastFrame) -> Option<()> {
    let mut p = P { s: line, i: 0 };
    if !p.eat(b'{') {
        return None;
    }
    let mut seen = 0u8;
    loop {
        let key = p.string()?;
        if !p.eat(b':') {
            return None;
        }
        let bit = match key {
            b"t" => {
                out.t = p.number()?;
                1
            }
            b"hands" => {
                if !p.eat(b'[') {
                    return None;
                }
                if !p.eat(b']') {
                    loop {
                        p.hand(&mut out.hands)?;
                        if p.eat(b',') {
                            continue;
                        }
                        if p.eat(b']') {
                            break;
                        }
                        return None;
                    }
                }
                2
            }
            _ => return None,
        };
        if seen & bit != 0 {
            return None;
        }
        seen |= bit;
        if p.eat(b',') {
            continue;
        }
        if p.eat(b'}') {
            break;
        }
        return None;
    }
    p.ws();
    if p.i != line.len() || seen != 3 {
        return None;
    }
    Some(())
}
