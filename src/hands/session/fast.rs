//! The fast path for the common shape of a gesturec-session frame line:
//! `{"t":…,"hands":[{"handedness":"…","score":…,"landmarks":[[x,y,z]×21]}…]}`
//! (keys in any order, `meta` not allowed here). Anything else — unknown keys,
//! escapes, wrong counts, non-finite numbers, odd whitespace is fine — makes it
//! return `false`, and the full serde_json path diagnoses the line. Both paths
//! accept exactly the same valid lines with the same values.
//!
//! Must never: accept a line the full reader would reject, or give other values
//! ([`differs_from_serde`] is the oracle that says so: the differential property test in
//! `tests/it/session_fast.rs` and the `session_fast` fuzz target call it).

use crate::hands::landmarks::{handedness_label, HandObs};
use serde_json::Value;

#[derive(Default, Debug)]
pub struct FastFrame {
    pub t: f64,
    pub hands: Vec<HandObs>,
}

/// A cursor over one line's bytes (also used by `mediapipe_fast`'s scanner).
pub(super) struct P<'a> {
    pub(super) s: &'a [u8],
    pub(super) i: usize,
}

impl<'a> P<'a> {
    #[inline]
    pub(super) fn ws(&mut self) {
        while let Some(b) = self.s.get(self.i) {
            if matches!(b, b' ' | b'\t' | b'\n' | b'\r') {
                self.i += 1;
            } else {
                break;
            }
        }
    }
    #[inline(always)]
    pub(super) fn eat(&mut self, c: u8) -> bool {
        // The common case first: the byte follows with no whitespace before it.
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            return true;
        }
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    #[inline]
    pub(super) fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    /// A string without escapes or control characters.
    pub(super) fn string(&mut self) -> Option<&'a [u8]> {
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
    pub(super) fn null(&mut self) -> bool {
        self.ws();
        if self.s.get(self.i..self.i + 4) == Some(b"null") {
            self.i += 4;
            true
        } else {
            false
        }
    }
    /// An object member's key and its `:`.
    #[inline(always)]
    pub(super) fn key(&mut self) -> Option<&'a [u8]> {
        let k = self.string()?;
        self.eat(b':').then_some(k)
    }
    /// The start of a list that may be null: `Some(true)` when a first element follows
    /// the `[`, `Some(false)` for `null` or `[]`, `None` for anything else.
    #[inline]
    pub(super) fn list_open(&mut self) -> Option<bool> {
        if self.null() {
            return Some(false);
        }
        if !self.eat(b'[') {
            return None;
        }
        Some(!self.eat(b']'))
    }
    /// After a value in a list or an object: `Some(true)` at `,` (another one follows),
    /// `Some(false)` at `close` (the end), `None` at anything else.
    #[inline(always)]
    pub(super) fn next_or_close(&mut self, close: u8) -> Option<bool> {
        if self.eat(b',') {
            return Some(true);
        }
        self.eat(close).then_some(false)
    }
    /// After an object's member: marks `bit` in `seen` (`None` for a key given twice), then
    /// as [`P::next_or_close`] with `}`.
    #[inline(always)]
    pub(super) fn member_end(&mut self, seen: &mut u8, bit: u8) -> Option<bool> {
        if *seen & bit != 0 {
            return None;
        }
        *seen |= bit;
        self.next_or_close(b'}')
    }
    /// A JSON number (strict grammar), finite.
    #[inline(always)]
    pub(super) fn number(&mut self) -> Option<f64> {
        let (n, d) = self.number_parts()?;
        Some(n / d)
    }

    /// A JSON number checked and passed over without its value, when that value is surely
    /// finite (no exponent, and fewer than 309 integer digits, so below f64's largest);
    /// `None` (nothing consumed) when it is not a number. A number with an exponent is
    /// converted to know whether it is finite, as [`P::number`] does.
    #[inline]
    pub(super) fn skip_number(&mut self) -> Option<()> {
        self.ws();
        let s = self.s;
        let start = self.i;
        let mut i = start + usize::from(s.get(start) == Some(&b'-'));
        let int_start = i;
        match s.get(i) {
            Some(b'0') => i += 1,
            Some(b'1'..=b'9') => i = skip_digits(s, i + 1),
            _ => return None,
        }
        let int_digits = i - int_start;
        if s.get(i) == Some(&b'.') {
            let fs = i + 1;
            i = skip_digits(s, fs);
            if i == fs {
                return None;
            }
        }
        if matches!(s.get(i), Some(b'e' | b'E')) || int_digits > 308 {
            self.i = start;
            return self.general_number().map(|_| ());
        }
        self.i = i;
        Some(())
    }

    /// A number as `(numerator, divisor)` whose one IEEE division is what [`P::number`]
    /// gives, so a caller can do the divisions of many numbers together (they then run
    /// two at a time, and the parsing does not wait for each one).
    #[inline(always)]
    fn number_parts(&mut self) -> Option<(f64, f64)> {
        self.ws();
        if let Some(v) = self.short_number() {
            return Some(v);
        }
        Some((self.general_number()?, 1.0))
    }

    /// The common short form `-?D{1,8}(.D{1,8})?` with at most 15 digits in all, read 8
    /// bytes at a time; None (nothing consumed) for anything else, which
    /// [`P::general_number`] then reads. For the numbers it takes it gives exactly what
    /// `general_number` gives: the digits make an exact integer below 2^53 and the value is
    /// that integer divided by an exact power of ten, one rounding (Clinger's fast path).
    #[inline(always)]
    fn short_number(&mut self) -> Option<(f64, f64)> {
        let s = self.s;
        let mut i = self.i;
        // The sign without a branch: it is as likely as not in landmark coordinates.
        let neg = s.get(i) == Some(&b'-');
        i += usize::from(neg);
        // The commonest shape of all, `D.DDDDD` (one integer digit, five decimals, as
        // `%.5f` writes a coordinate below 10), checked on the whole 8-byte word
        // ([`d_ddddd`]) without finding the digits' length first: where the next number
        // starts is then known before this one is converted, so the parsing of successive
        // numbers overlaps. Gives what the branch below gives for it (the same integer over the same power of ten).
        if let Some(b) = s.get(i..i + 8) {
            let v = u64::from_le_bytes(b.try_into().ok()?);
            if let Some(mant) = d_ddddd(v) {
                self.i = i + 7;
                let m = mant as i64 as f64;
                let m = f64::from_bits(m.to_bits() | (u64::from(neg) << 63));
                return Some((m, P10[5]));
            }
        }
        // One integer digit and a point (every landmark coordinate below 10): no need to
        // read 8 bytes for it. The fraction below still needs 8 bytes after the point, so
        // this takes no line that the 8-byte reading would not take.
        let (int, n_int) = match (s.get(i), s.get(i + 1)) {
            (Some(d @ b'0'..=b'9'), Some(b'.')) => (u64::from(d - b'0'), 1),
            _ => digits8(s, i)?,
        };
        if n_int == 0 || n_int == 8 || (n_int > 1 && s[i] == b'0') {
            return None;
        }
        i += n_int;
        let mut mant = int;
        let mut n_frac = 0;
        if s.get(i) == Some(&b'.') {
            let (frac, n) = digits8(s, i + 1)?;
            if n == 0 || n == 8 || n_int + n > 15 {
                return None;
            }
            mant = mant * POW10[n] + frac;
            n_frac = n;
            i += 1 + n;
        }
        if matches!(s.get(i), Some(b'e' | b'E')) {
            return None;
        }
        self.i = i;
        // mant < 10^15 < 2^63: the signed conversion is exact (and cheaper than the unsigned).
        // Rounding to nearest is symmetric, so (-m) / p is -(m / p), -0 included; the sign
        // bit is set without a branch (m is never negative).
        let m = mant as i64 as f64;
        let m = f64::from_bits(m.to_bits() | (u64::from(neg) << 63));
        Some((m, P10[n_frac]))
    }

    /// Any JSON number (strict grammar), finite. The grammar is checked here; the value is
    /// `fast_float2`'s correctly rounded reading of exactly those bytes (what serde_json's
    /// `float_roundtrip` and `str::parse` give).
    #[inline(never)]
    fn general_number(&mut self) -> Option<f64> {
        let s = self.s;
        let start = self.i;
        let mut i = start + usize::from(s.get(start) == Some(&b'-'));
        match s.get(i) {
            Some(b'0') => i += 1,
            Some(b'1'..=b'9') => i = skip_digits(s, i + 1),
            _ => return None,
        }
        if s.get(i) == Some(&b'.') {
            let fs = i + 1;
            i = skip_digits(s, fs);
            if i == fs {
                return None;
            }
        }
        if matches!(s.get(i), Some(b'e' | b'E')) {
            i += 1;
            if matches!(s.get(i), Some(b'+' | b'-')) {
                i += 1;
            }
            let es = i;
            i = skip_digits(s, es);
            if i == es {
                return None;
            }
        }
        self.i = i;
        let v: f64 = fast_float2::parse(&s[start..i]).ok()?;
        v.is_finite().then_some(v)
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
                let key = self.key()?;
                let bit = match key {
                    b"handedness" => {
                        if !self.null() {
                            // The two common labels without a UTF-8 check.
                            let raw = self.string()?;
                            handedness = Some(match raw {
                                b"Right" => handedness_label("Right"),
                                b"Left" => handedness_label("Left"),
                                _ => handedness_label(std::str::from_utf8(raw).ok()?),
                            });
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
                        // Numerators and divisors first, the 63 divisions after.
                        let mut num = [0.0f64; 63];
                        let mut den = [1.0f64; 63];
                        if !self.eat(b'[') {
                            return None;
                        }
                        for j in 0..21 {
                            if j > 0 && !self.eat(b',') {
                                return None;
                            }
                            // The common triple in one step; any other shape number by number.
                            if let Some((v, next)) = triple_d5(self.s, self.i) {
                                for (c, (n, d)) in v.into_iter().enumerate() {
                                    (num[3 * j + c], den[3 * j + c]) = (n, d);
                                }
                                self.i = next;
                                continue;
                            }
                            if !self.eat(b'[') {
                                return None;
                            }
                            for c in 0..3 {
                                if c > 0 && !self.eat(b',') {
                                    return None;
                                }
                                (num[3 * j + c], den[3 * j + c]) = self.number_parts()?;
                            }
                            if !self.eat(b']') {
                                return None;
                            }
                        }
                        if !self.eat(b']') {
                            return None;
                        }
                        let mut a = [[0.0f64; 3]; 21];
                        for ((v, n), d) in a.as_flattened_mut().iter_mut().zip(&num).zip(&den) {
                            *v = n / d;
                        }
                        lms = Some(a);
                        4
                    }
                    _ => return None,
                };
                if !self.member_end(&mut seen, bit)? {
                    break;
                }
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

/// Exact powers of ten as f64 (all below 2^53 up to 1e22, so exact).
const P10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

const POW10: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// The 8 bytes `v` (first byte lowest) as `D.DDDDD` followed by a byte that is neither a
/// digit nor an exponent: the six digits' value (the number times 10^5), else None. All
/// the checks at once on the word: a byte is a digit when it XOR `'0'` is below 10 (no
/// borrows between bytes; the carries of adding 0x76 only ever flag a byte that is a
/// digit, so they can refuse a number, which the byte-wise path then reads, but never
/// accept one).
#[inline(always)]
fn d_ddddd(v: u64) -> Option<u64> {
    let (shape, mant) = d5_word(v);
    let next = (v >> 56) as u8;
    if !shape || next.is_ascii_digit() || next == b'e' || next == b'E' {
        return None;
    }
    Some(mant)
}

/// The word checks of [`d_ddddd`] and [`d5_then`], without branches: whether bytes 0..=6 of
/// `v` are `D.DDDDD`, and the six digits' value (meaningful only when they are).
#[inline(always)]
fn d5_word(v: u64) -> (bool, u64) {
    let y = v ^ 0x3030_3030_3030_3030;
    let big = (y | y.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
    // Digits in bytes 0 and 2..=6, the point in byte 1.
    let shape = (big & 0x0080_8080_8080_0080 == 0) & ((v >> 8) as u8 == b'.');
    // Bytes [0, 0, d0, d2, d3, d4, d5, d6]: the six digits with two leading zeros.
    let w = ((y & 0x00FF_FFFF_FFFF_0000) << 8) | ((y & 0xFF) << 16);
    (shape, swar8(w))
}

/// `[A,B,C]` at `s[i]` where each of A, B and C is `-?D.DDDDD` (one integer digit, five
/// decimals, as `%.5f` writes a coordinate below 10) and no whitespace comes between: the
/// three numbers as `(numerator, divisor)` pairs whose quotients are what
/// [`P::number`] reads for them, and the index after the `]`. None (the caller then reads the
/// triple number by number) for any other shape, or when fewer than 28 bytes are left.
/// Every check of the triple is combined into one branch, and where each number starts
/// depends only on the signs before it, so the three conversions overlap. The sign goes in
/// the divisor: `m / -d` is `-(m / d)` bit for bit, `-0` included (IEEE division's sign is
/// the XOR of its operands' signs).
#[inline(always)]
fn triple_d5(s: &[u8], i: usize) -> Option<([(f64, f64); 3], usize)> {
    let w: &[u8; 28] = s.get(i..i.checked_add(28)?)?.try_into().ok()?;
    let word = |k: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&w[k..k + 8]);
        u64::from_le_bytes(b)
    };
    const DIV: [f64; 2] = [1e5, -1e5];
    let n0 = usize::from(w[1] == b'-');
    let a0 = 1 + n0;
    let n1 = usize::from(w[a0 + 8] == b'-');
    let a1 = a0 + 8 + n1;
    let n2 = usize::from(w[a1 + 8] == b'-');
    let a2 = a1 + 8 + n2;
    let (ok0, m0) = d5_then(word(a0), b',');
    let (ok1, m1) = d5_then(word(a1), b',');
    let (ok2, m2) = d5_then(word(a2), b']');
    if !(ok0 & ok1 & ok2 & (w[0] == b'[')) {
        return None;
    }
    // The mantissas are below 10^6: the signed conversion is exact.
    Some((
        [
            (m0 as i64 as f64, DIV[n0]),
            (m1 as i64 as f64, DIV[n1]),
            (m2 as i64 as f64, DIV[n2]),
        ],
        i + a2 + 8,
    ))
}

/// The 8 bytes `v` (first byte lowest) as `D.DDDDD` followed by the byte `sep`: whether they
/// are, and the six digits' value (meaningful only when they are). Branch-free.
#[inline(always)]
fn d5_then(v: u64, sep: u8) -> (bool, u64) {
    let (shape, mant) = d5_word(v);
    (shape & ((v >> 56) as u8 == sep), mant)
}

/// 8 digit values 0–9 (first digit in the lowest byte) to their value, Lemire's SWAR method.
#[inline(always)]
fn swar8(d: u64) -> u64 {
    let d = d.wrapping_mul(10).wrapping_add(d >> 8);
    ((d & 0x0000_00FF_0000_00FF)
        .wrapping_mul(100 + (1_000_000 << 32))
        .wrapping_add(((d >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32))))
        >> 32
}

/// The run of ASCII digits starting at `s[i]` among the next 8 bytes: its value and length
/// (8 when all 8 bytes are digits). None when fewer than 8 bytes are left.
#[inline(always)]
fn digits8(s: &[u8], i: usize) -> Option<(u64, usize)> {
    let b: [u8; 8] = s.get(i..i.checked_add(8)?)?.try_into().ok()?;
    let v = u64::from_le_bytes(b);
    // Per byte: x = b - '0'. A byte is a digit when x < 10. Borrows and carries only
    // propagate from a non-digit byte towards later bytes, so the first non-digit is found
    // exactly.
    let x = v.wrapping_sub(0x3030_3030_3030_3030);
    let t = x.wrapping_add(0x7676_7676_7676_7676);
    let nondigit = (x | t) & 0x8080_8080_8080_8080;
    let n = (nondigit.trailing_zeros() / 8) as usize;
    if n == 0 {
        return Some((0, 0));
    }
    // Keep the n digits, moved to the top: the missing ones become leading zeros.
    let d = if n == 8 { x } else { x << (8 * (8 - n)) };
    Some((swar8(d), n))
}

/// The index of the first byte at or after `i` that is not an ASCII digit (8 bytes at a
/// time while 8 are left).
#[inline(always)]
fn skip_digits(s: &[u8], mut i: usize) -> usize {
    while let Some(b) = s.get(i..i + 8) {
        let v = u64::from_le_bytes(b.try_into().unwrap_or_default());
        // As in `digits8`: the lowest byte that is not a digit, exactly.
        let x = v.wrapping_sub(0x3030_3030_3030_3030);
        let nondigit = (x | x.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
        if nondigit != 0 {
            return i + (nondigit.trailing_zeros() / 8) as usize;
        }
        i += 8;
    }
    while let Some(b'0'..=b'9') = s.get(i) {
        i += 1;
    }
    i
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
        let key = p.key()?;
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
                        if !p.next_or_close(b']')? {
                            break;
                        }
                    }
                }
                2
            }
            _ => return None,
        };
        if !p.member_end(&mut seen, bit)? {
            break;
        }
    }
    p.ws();
    if p.i != line.len() || seen != 3 {
        return None;
    }
    Some(())
}

// ---------------------------------------------------------------------------
// The differential oracle (tests and the `session_fast` fuzz target).

/// One hand as the reference reads it: handedness, score, landmarks.
pub type RefHand = (Option<String>, Option<f64>, Vec<[f64; 3]>);

/// What serde_json (the reader's full path) makes of a line of the common shape, or None.
pub fn reference(line: &str) -> Option<(f64, Vec<RefHand>)> {
    let v: Value = crate::io::json_value(line.as_bytes()).ok()?;
    let o = v.as_object()?;
    if o.len() != 2 {
        return None;
    }
    let t = o.get("t")?.as_f64().filter(|t| t.is_finite())?;
    let mut hands = Vec::new();
    for h in o.get("hands")?.as_array()? {
        let h = h.as_object()?;
        if h.keys()
            .any(|k| !["handedness", "score", "landmarks"].contains(&k.as_str()))
        {
            return None;
        }
        let handedness = match h.get("handedness") {
            None | Some(Value::Null) => None,
            Some(Value::String(s)) => Some(s.clone()),
            Some(_) => return None,
        };
        let score = match h.get("score") {
            None | Some(Value::Null) | Some(Value::String(_)) => None,
            Some(Value::Number(n)) => Some(n.as_f64().filter(|x| x.is_finite())?),
            Some(_) => return None,
        };
        let lms = h.get("landmarks")?.as_array()?;
        if lms.len() != 21 {
            return None;
        }
        let mut pts = Vec::new();
        for p in lms {
            let p = p.as_array()?;
            if p.len() != 3 {
                return None;
            }
            let mut q = [0.0; 3];
            for (d, x) in q.iter_mut().zip(p) {
                *d = x.as_f64().filter(|x| x.is_finite())?;
            }
            pts.push(q);
        }
        hands.push((handedness, score, pts));
    }
    Some((t, hands))
}

/// Where the fast path and serde_json disagree on `line`: `Some(what)` when the fast path
/// takes a line that serde_json does not read as a frame of the common shape, or reads with
/// other values (bit for bit); `None` when they agree (or the fast path declines the line,
/// which the full reader then reads). Used by the differential property test and the
/// `session_fast` fuzz target; never on the hot path.
pub fn differs_from_serde(line: &[u8]) -> Option<String> {
    let mut ff = FastFrame::default();
    if !parse_frame(line, &mut ff) {
        return None;
    }
    let text = String::from_utf8_lossy(line);
    let Some((t, hands)) = std::str::from_utf8(line).ok().and_then(reference) else {
        return Some(format!(
            "the fast path took a line serde_json does not read as a frame: {text}"
        ));
    };
    if ff.t.to_bits() != t.to_bits() {
        return Some(format!("t {} against {t} in {text}", ff.t));
    }
    if ff.hands.len() != hands.len() {
        return Some(format!(
            "{} hands against {} in {text}",
            ff.hands.len(),
            hands.len()
        ));
    }
    for (a, (hd, sc, pts)) in ff.hands.iter().zip(&hands) {
        if a.handedness.as_deref() != hd.as_deref() {
            return Some(format!(
                "handedness {:?} against {hd:?} in {text}",
                a.handedness
            ));
        }
        if a.score.map(f64::to_bits) != sc.map(f64::to_bits) {
            return Some(format!("score {:?} against {sc:?} in {text}", a.score));
        }
        for (p, q) in a.landmarks.iter().zip(pts) {
            for d in 0..3 {
                if p[d].to_bits() != q[d].to_bits() {
                    return Some(format!("{} against {} in {text}", p[d], q[d]));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tests' stream of test inputs (xorshift64; a fixed seed, so a failure reproduces).
    fn xorshift(mut seed: u64) -> impl FnMut() -> u64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        }
    }

    /// The 8-bytes-at-a-time reading gives what the digit-by-digit one gives, bit for bit,
    /// and consumes the same bytes.
    /// Any number text against serde_json (`float_roundtrip`, the general path's parser): the
    /// same grammar (what it refuses is refused, or stops short of the end) and the same
    /// value bit for bit, for the long and odd forms the short path leaves to it; and
    /// [`P::skip_number`] passes over exactly the numbers it reads.
    #[test]
    fn general_numbers_are_serde_jsons() {
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15u64);
        let alphabet = b"0123456789012345678901234567890123456789.-+eE";
        let mut agreed = 0;
        for k in 0..300_000u64 {
            let text = match k % 4 {
                // Python's repr of MediaPipe's values: 17 digits, exponents for small ones.
                0 => format!("{:?}", f64::from_bits(next()) % 1.0),
                1 => format!("{:e}", (next() >> 11) as f64 / 9.0e15 - 0.5),
                2 => format!("{}", f64::from_bits(next())),
                _ => {
                    let n = 1 + (next() % 30) as usize;
                    (0..n)
                        .map(|_| alphabet[(next() % alphabet.len() as u64) as usize] as char)
                        .collect()
                }
            };
            let mut p = P {
                s: text.as_bytes(),
                i: 0,
            };
            let mine = p.general_number().filter(|_| p.i == text.len());
            let serde = serde_json::from_str::<f64>(&text)
                .ok()
                .filter(|v| v.is_finite());
            assert_eq!(mine.map(f64::to_bits), serde.map(f64::to_bits), "{text}");
            // Passing over a number takes what reading it takes, up to the same byte.
            let mut q = P {
                s: text.as_bytes(),
                i: 0,
            };
            let skipped = q.skip_number().filter(|_| q.i == text.len());
            assert_eq!(skipped.is_some(), mine.is_some(), "{text}");
            agreed += usize::from(mine.is_some());
        }
        assert!(agreed > 150_000, "{agreed}");
    }

    #[test]
    fn short_numbers_equal_the_general_path() {
        let mut next = xorshift(0x2545f4914f6cdd1du64);
        let mut taken = 0;
        for k in 0..200_000u64 {
            let r = next();
            let int_digits = 1 + (r % 9) as usize;
            let frac_digits = ((r >> 8) % 10) as usize;
            let mut s = String::new();
            if r & (1 << 20) != 0 {
                s.push('-');
            }
            for d in 0..int_digits {
                let c = (next() % 10) as u8;
                s.push(
                    (b'0'
                        + if d == 0 && k % 3 != 0 && int_digits > 1 {
                            c.max(1)
                        } else {
                            c
                        }) as char,
                );
            }
            if frac_digits > 0 {
                s.push('.');
                for _ in 0..frac_digits {
                    s.push((b'0' + (next() % 10) as u8) as char);
                }
            }
            let tail = [",1.0]]}", "]", "e5,", "E-3]]", "x", ""][(next() % 6) as usize];
            s.push_str(tail);
            let b = s.as_bytes();
            let mut a = P { s: b, i: 0 };
            let mut g = P { s: b, i: 0 };
            let fast = a.short_number().map(|(n, d)| n / d);
            let general = g.general_number();
            if let Some(v) = fast {
                taken += 1;
                assert_eq!(Some(v.to_bits()), general.map(f64::to_bits), "{s}");
                assert_eq!(a.i, g.i, "{s}");
            } else {
                assert_eq!(a.i, 0, "nothing consumed: {s}");
            }
            let mut c = P { s: b, i: 0 };
            assert_eq!(
                c.number().map(f64::to_bits),
                general.map(f64::to_bits),
                "{s}"
            );
        }
        assert!(taken > 20_000, "{taken}");
    }

    /// `d_ddddd` against the byte-by-byte definition, on words made of digits, the point,
    /// the bytes next to `'0'` and `'9'`, exponents and high bytes (which make the word
    /// arithmetic borrow or carry), every position.
    #[test]
    fn d_ddddd_is_the_byte_wise_shape() {
        let alphabet = b"0123456789./:eE-,] \xff\x80\x2f\x3a\xf0";
        let bytewise = |b: &[u8; 8]| -> Option<u64> {
            let dig = |k: usize| b[k].is_ascii_digit();
            let ok = dig(0)
                && b[1] == b'.'
                && (2..7).all(dig)
                && !b[7].is_ascii_digit()
                && b[7] != b'e'
                && b[7] != b'E';
            ok.then(|| {
                [0, 2, 3, 4, 5, 6]
                    .iter()
                    .fold(0u64, |a, &k| a * 10 + u64::from(b[k] - b'0'))
            })
        };
        let mut next = xorshift(0x9E37_79B9_7F4A_7C15u64);
        let mut accepted = 0;
        for n in 0..400_000u32 {
            let mut b = [0u8; 8];
            for (k, x) in b.iter_mut().enumerate() {
                let state = next();
                // Mostly the valid shape, so that both answers are exercised.
                let valid = match k {
                    1 => b'.',
                    7 => b',',
                    _ => b'0' + (state % 10) as u8,
                };
                *x = if (state >> 20).is_multiple_of(4) || n.is_multiple_of(3) {
                    alphabet[((state >> 32) % alphabet.len() as u64) as usize]
                } else {
                    valid
                };
            }
            let want = bytewise(&b);
            accepted += usize::from(want.is_some());
            assert_eq!(d_ddddd(u64::from_le_bytes(b)), want, "{:?}", b);
        }
        assert!(accepted > 10_000, "only {accepted} valid words drawn");
    }

    /// The triple reading against the number-by-number one on the same bytes: when it takes
    /// a triple, the numbers read number by number are its quotients bit for bit and end at
    /// the same byte; it takes every well-formed `%.5f` triple with 28 bytes left; and it
    /// declines anything else (spaces, other digit counts, exponents, a wrong bracket, a
    /// byte next to `'0'` or `'9'`, a double sign), at every position.
    #[test]
    fn triples_read_as_numbers_are_read() {
        let mut next = xorshift(0x853c_49e6_748f_ea9bu64);
        let by_numbers = |b: &[u8]| -> Option<([f64; 3], usize)> {
            let mut p = P { s: b, i: 0 };
            if !p.eat(b'[') {
                return None;
            }
            let mut v = [0.0; 3];
            for (c, x) in v.iter_mut().enumerate() {
                if c > 0 && !p.eat(b',') {
                    return None;
                }
                *x = p.number()?;
            }
            p.eat(b']').then_some((v, p.i))
        };
        let odd = b"0123456789-.,[] e+/:\xff";
        let (mut taken, mut wellformed) = (0, 0);
        for n in 0..300_000u32 {
            let mut t = String::from("[");
            for c in 0..3 {
                if c > 0 {
                    t.push(',');
                }
                let x = (next() % 2_000_000) as f64 / 1e5 - 10.0;
                t.push_str(&format!("{:.5}", x.clamp(-9.99999, 9.99999)));
            }
            t.push_str("],[0.5");
            let mut b = t.into_bytes();
            let clean = n % 3 == 0;
            if !clean {
                // One to three bytes changed, inserted or removed.
                for _ in 0..1 + next() % 3 {
                    let k = (next() % b.len() as u64) as usize;
                    let c = odd[(next() % odd.len() as u64) as usize];
                    match next() % 3 {
                        0 => b[k] = c,
                        1 => b.insert(k, c),
                        _ => {
                            b.remove(k);
                        }
                    }
                }
            }
            // Padding after the triple so that 28 bytes are always there.
            b.extend_from_slice(b"]]}]}");
            let want = by_numbers(&b);
            match triple_d5(&b, 0) {
                Some((pairs, end)) => {
                    taken += 1;
                    let (v, e) =
                        want.unwrap_or_else(|| panic!("{:?}", String::from_utf8_lossy(&b)));
                    for (x, (num, den)) in v.iter().zip(pairs) {
                        assert_eq!(
                            x.to_bits(),
                            (num / den).to_bits(),
                            "{:?}",
                            String::from_utf8_lossy(&b)
                        );
                    }
                    assert_eq!(e, end);
                }
                None => assert!(!clean, "declined {:?}", String::from_utf8_lossy(&b)),
            }
            wellformed += usize::from(clean);
        }
        assert!(taken > wellformed, "{taken} taken, {wellformed} clean");
        // Too few bytes left: declined, the number-by-number reading takes it.
        assert!(triple_d5(b"[0.10000,0.20000,-0.30000]", 0).is_none());
        assert!(triple_d5(b"[0.10000,0.20000,-0.30000]]}", 0).is_some());
        // Minus zero keeps its sign.
        let (p, _) = triple_d5(b"[-0.00000,0.00000,-0.00000]]}", 0).expect("a triple");
        assert_eq!(
            p.map(|(n, d)| (n / d).to_bits()),
            [(-0.0f64).to_bits(), 0.0f64.to_bits(), (-0.0f64).to_bits()]
        );
    }

    #[test]
    fn digits8_finds_the_first_non_digit() {
        for (s, v, n) in [
            (&b"12345678"[..], 12345678u64, 8usize),
            (b"1234567,", 1234567, 7),
            (b"0.123456", 0, 1),
            (b"9]]}]}\n ", 9, 1),
            (b",1234567", 0, 0),
            (b"00000012", 12, 8),
            (b"9/9:9999", 9, 1),
        ] {
            assert_eq!(digits8(s, 0), Some((v, n)), "{:?}", std::str::from_utf8(s));
        }
        assert_eq!(digits8(b"1234567", 0), None);
    }
}
