//! Input: the arena JSON document and per-robot JSON-lines streams.
//!
//! Takes: text in the `gesturec-circle` version 1 format (pixels, u to the right,
//! v down, image not mirrored; `face` = [u, v, size] or null, `hand` = [u, v] or
//! null, `t` in seconds on a time base shared by all robots). Gives: validated
//! frames per robot, in strictly increasing time, plus a list of every skipped
//! frame with its position and reason. Bare `NaN`/`Infinity` tokens (as written
//! by some JSON encoders) are accepted syntactically and make their frame bad.
//! Never: panics on any input, reorders frames, silently drops a frame, or
//! invents data for a missing field.

use serde::Serialize;
use serde_json::{json, Value};
use std::fmt;

mod scan;

/// One face detection: box centre and box size, all in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Face {
    pub u: f64,
    pub v: f64,
    pub size: f64,
}

/// One tracker frame of one robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub t: f64,
    pub face: Option<Face>,
    pub hand: Option<[f64; 2]>,
}

/// A frame that was rejected, with where it was and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// 0-based index of the frame in the robot's `frames` array (or of the
    /// non-blank line in a JSON-lines file).
    pub index: usize,
    /// 1-based line number, for JSON-lines input.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    pub reason: String,
}

/// All accepted frames of one robot and the ones that were skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotInput {
    pub id: String,
    pub frames: Vec<Frame>,
    pub skipped: Vec<Skipped>,
}

/// A whole arena: image size and every robot's stream.
#[derive(Debug, Clone, PartialEq)]
pub struct Arena {
    pub width: f64,
    pub height: f64,
    pub robots: Vec<RobotInput>,
}

/// Why a whole input was rejected (exit code 1). The message starts with its
/// stable code (`C01xx`, listed in docs/circle.md).
#[derive(Debug, Clone, PartialEq)]
pub struct InputError(pub String);

impl InputError {
    pub fn coded(code: &str, msg: impl fmt::Display) -> Self {
        InputError(format!("{code} {msg}"))
    }
}

/// A JSON value parsed strictly: a key repeated in one object is an error
/// (serde_json keeps the last one silently), reported with its line and column.
struct Strict(Value);

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut v = Vec::new();
        while let Some(Strict(x)) = seq.next_element()? {
            v.push(x);
        }
        Ok(Value::Array(v))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut m = serde_json::Map::new();
        while let Some(k) = map.next_key::<String>()? {
            if m.contains_key(&k) {
                return Err(serde::de::Error::custom(format!("duplicate key {k:?}")));
            }
            let Strict(v) = map.next_value()?;
            m.insert(k, v);
        }
        Ok(Value::Object(m))
    }
}

/// Parse JSON text strictly (duplicate keys rejected), with the error's
/// line and column in the message.
pub fn parse_strict(text: &str) -> Result<Value, serde_json::Error> {
    serde_json::from_str::<Strict>(text).map(|s| s.0)
}

/// Text from bytes: invalid UTF-8 is reported with its line and column.
pub fn utf8_text(bytes: Vec<u8>) -> Result<String, InputError> {
    if let Some(problem) = gesturec_fsio::utf16_problem(&bytes) {
        return Err(InputError::coded(
            "C0111",
            format!("{problem}: {}", gesturec_fsio::UTF16_HELP),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let upto = e.utf8_error().valid_up_to();
        let b = e.as_bytes();
        let line = 1 + b[..upto].iter().filter(|&&c| c == b'\n').count();
        let col = 1 + upto
            - b[..upto]
                .iter()
                .rposition(|&c| c == b'\n')
                .map_or(0, |p| p + 1);
        InputError::coded(
            "C0111",
            format!("invalid UTF-8 at line {line} column {col} (byte {upto})"),
        )
    })
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

pub const FORMAT: &str = "gesturec-circle";
pub const VERSION: u64 = 1;

/// Replace bare `NaN`, `Infinity` and `-Infinity` tokens outside strings by
/// `null`, so that one bad number spoils only its own frame.
pub fn sanitize_non_finite(text: &str) -> std::borrow::Cow<'_, str> {
    if !(text.contains("NaN") || text.contains("Infinity")) {
        return std::borrow::Cow::Borrowed(text);
    }
    std::borrow::Cow::Owned(sanitize_tokens(text))
}

fn sanitize_tokens(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let mut in_str = false;
    let mut start = 0;
    while i < b.len() {
        let c = b[i];
        if in_str {
            if c == b'\\' {
                i += 2;
                continue;
            }
            if c == b'"' {
                in_str = false;
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_str = true;
            i += 1;
            continue;
        }
        let rest = &b[i..];
        let tok: Option<usize> = if rest.starts_with(b"-Infinity") {
            Some(9)
        } else if rest.starts_with(b"Infinity") {
            Some(8)
        } else if rest.starts_with(b"NaN") {
            Some(3)
        } else {
            None
        };
        if let Some(n) = tok {
            // Only when the token is not part of an identifier.
            let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
            let next_ok =
                i + n >= b.len() || !(b[i + n].is_ascii_alphanumeric() || b[i + n] == b'_');
            if prev_ok && next_ok {
                out.push_str(&text[start..i]);
                out.push_str("null");
                i += n;
                start = i;
                continue;
            }
        }
        i += 1;
    }
    out.push_str(&text[start..]);
    out
}

fn finite(v: &Value, what: &str) -> Result<f64, String> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(format!("{what} is not finite")),
        None if v.is_null() => Err(format!("{what} is null or NaN/Infinity")),
        None => Err(format!("{what} is not a number")),
    }
}

/// Parse one frame object, checking it against the previous accepted time.
pub fn parse_frame(v: &Value, last_t: Option<f64>) -> Result<Frame, String> {
    let obj = v
        .as_object()
        .ok_or_else(|| "frame is not an object".to_string())?;
    parse_parts(obj.get("t"), obj.get("face"), obj.get("hand"), last_t)
}

/// A frame's three fields (each absent or a value), checked.
fn parse_parts(
    t: Option<&Value>,
    face: Option<&Value>,
    hand: Option<&Value>,
    last_t: Option<f64>,
) -> Result<Frame, String> {
    let t = finite(t.ok_or_else(|| "missing field `t`".to_string())?, "`t`")?;
    if let Some(lt) = last_t {
        if t < lt {
            return Err(format!("time goes backwards ({t} after {lt})"));
        }
        if t == lt {
            return Err(format!("repeated time {t}"));
        }
    }
    let face_v = face.ok_or_else(|| "missing field `face`".to_string())?;
    let face = if face_v.is_null() {
        None
    } else {
        let a = face_v
            .as_array()
            .ok_or_else(|| "`face` is neither null nor an array".to_string())?;
        if a.len() != 3 {
            return Err(format!(
                "`face` has {} elements, expected [u, v, size]",
                a.len()
            ));
        }
        let u = finite(&a[0], "face u")?;
        let vv = finite(&a[1], "face v")?;
        let s = finite(&a[2], "face size")?;
        if s <= 0.0 {
            return Err(format!("face size {s} is not positive"));
        }
        Some(Face { u, v: vv, size: s })
    };
    let hand_v = hand.ok_or_else(|| "missing field `hand`".to_string())?;
    let hand = if hand_v.is_null() {
        None
    } else {
        let a = hand_v
            .as_array()
            .ok_or_else(|| "`hand` is neither null nor an array".to_string())?;
        if a.len() != 2 {
            return Err(format!("`hand` has {} elements, expected [u, v]", a.len()));
        }
        Some([finite(&a[0], "hand u")?, finite(&a[1], "hand v")?])
    };
    Ok(Frame { t, face, hand })
}

/// Validate a sequence of frame values into a robot stream.
pub fn frames_from_values<'a, I>(id: &str, values: I) -> RobotInput
where
    I: IntoIterator<Item = (usize, Option<usize>, Result<&'a Value, String>)>,
{
    let mut frames = Vec::new();
    let mut skipped = Vec::new();
    let mut last_t = None;
    for (index, line, v) in values {
        let r = v.and_then(|v| parse_frame(v, last_t));
        match r {
            Ok(f) => {
                last_t = Some(f.t);
                frames.push(f);
            }
            Err(reason) => skipped.push(Skipped {
                index,
                line,
                reason,
            }),
        }
    }
    RobotInput {
        id: id.to_string(),
        frames,
        skipped,
    }
}

/// One field of a frame as read by the fast path: the common shapes (a
/// number, null, an array of up to three numbers) without a JSON tree, and
/// anything else as a strict JSON value (checked by the general rules).
enum Field {
    Num(f64),
    Null,
    Nums(u8, [f64; 3]),
    Other(Value),
}

fn num_value(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

impl Field {
    fn to_value(&self) -> Value {
        match self {
            Field::Num(x) => num_value(*x),
            Field::Null => Value::Null,
            Field::Nums(n, xs) => {
                Value::Array(xs[..*n as usize].iter().map(|x| num_value(*x)).collect())
            }
            Field::Other(v) => v.clone(),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Field {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Field;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_bool<E>(self, v: bool) -> Result<Field, E> {
                Ok(Field::Other(Value::Bool(v)))
            }
            // As `Strict`: integers become f64 exactly as `Value::as_f64` would.
            fn visit_i64<E>(self, v: i64) -> Result<Field, E> {
                Ok(Field::Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Field, E> {
                Ok(Field::Num(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Field, E> {
                Ok(Field::Num(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Field, E> {
                Ok(Field::Other(Value::String(v.to_string())))
            }
            fn visit_unit<E>(self) -> Result<Field, E> {
                Ok(Field::Null)
            }
            fn visit_none<E>(self) -> Result<Field, E> {
                Ok(Field::Null)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Field, A::Error> {
                let mut xs = [0.0; 3];
                let mut n = 0usize;
                loop {
                    if n == 3 {
                        break;
                    }
                    match seq.next_element::<Strict>()? {
                        None => return Ok(Field::Nums(n as u8, xs)),
                        Some(Strict(v)) => match v {
                            Value::Number(ref x) if x.as_f64().is_some() => {
                                xs[n] = x.as_f64().unwrap_or(0.0);
                                n += 1;
                            }
                            other => {
                                // Not all numbers: keep the whole array as JSON.
                                let mut a: Vec<Value> =
                                    xs[..n].iter().map(|x| num_value(*x)).collect();
                                a.push(other);
                                while let Some(Strict(x)) = seq.next_element()? {
                                    a.push(x);
                                }
                                return Ok(Field::Other(Value::Array(a)));
                            }
                        },
                    }
                }
                // A fourth element or more: the general rules report the length.
                let mut a: Vec<Value> = xs.iter().map(|x| num_value(*x)).collect();
                while let Some(Strict(x)) = seq.next_element()? {
                    a.push(x);
                }
                Ok(Field::Other(Value::Array(a)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Field, A::Error> {
                StrictVisitor.visit_map(map).map(Field::Other)
            }
        }
        d.deserialize_any(V)
    }
}

/// One frame as read by the fast path: its three fields, or not an object.
/// Deserializing it never fails on a bad frame (that frame is skipped later,
/// as in the general path); only a repeated key is an error.
struct FrameSlot {
    object: bool,
    t: Option<Field>,
    face: Option<Field>,
    hand: Option<Field>,
}

enum FrameKey {
    T,
    Face,
    Hand,
    Other(String),
}

impl<'de> serde::Deserialize<'de> for FrameKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = FrameKey;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a key")
            }
            fn visit_str<E>(self, v: &str) -> Result<FrameKey, E> {
                Ok(match v {
                    "t" => FrameKey::T,
                    "face" => FrameKey::Face,
                    "hand" => FrameKey::Hand,
                    o => FrameKey::Other(o.to_string()),
                })
            }
        }
        d.deserialize_str(V)
    }
}

impl<'de> serde::Deserialize<'de> for FrameSlot {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FrameSlot;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a frame")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<FrameSlot, A::Error> {
                let mut f = FrameSlot {
                    object: true,
                    t: None,
                    face: None,
                    hand: None,
                };
                let mut others: Vec<String> = Vec::new();
                let dup = |k: &str| serde::de::Error::custom(format!("duplicate key {k:?}"));
                while let Some(k) = map.next_key::<FrameKey>()? {
                    match k {
                        FrameKey::T if f.t.is_some() => return Err(dup("t")),
                        FrameKey::Face if f.face.is_some() => return Err(dup("face")),
                        FrameKey::Hand if f.hand.is_some() => return Err(dup("hand")),
                        FrameKey::T => f.t = Some(map.next_value::<Field>()?),
                        FrameKey::Face => f.face = Some(map.next_value::<Field>()?),
                        FrameKey::Hand => f.hand = Some(map.next_value::<Field>()?),
                        FrameKey::Other(o) => {
                            if others.contains(&o) {
                                return Err(dup(&o));
                            }
                            map.next_value::<Strict>()?;
                            others.push(o);
                        }
                    }
                }
                Ok(f)
            }
            // Anything else is a frame that is not an object.
            fn visit_bool<E>(self, _: bool) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_i64<E>(self, _: i64) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_u64<E>(self, _: u64) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_f64<E>(self, _: f64) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_str<E>(self, _: &str) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_unit<E>(self) -> Result<FrameSlot, E> {
                Ok(FrameSlot::not_object())
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<FrameSlot, A::Error> {
                while seq.next_element::<Strict>()?.is_some() {}
                Ok(FrameSlot::not_object())
            }
        }
        d.deserialize_any(V)
    }
}

impl FrameSlot {
    fn not_object() -> Self {
        FrameSlot {
            object: false,
            t: None,
            face: None,
            hand: None,
        }
    }
    fn parse(&self, last_t: Option<f64>) -> Result<Frame, String> {
        if !self.object {
            return Err("frame is not an object".into());
        }
        // The well-formed frame, checked here as `parse_parts` checks it.
        let face = match &self.face {
            Some(Field::Null) => Some(None),
            Some(Field::Nums(3, [u, v, s])) if *s > 0.0 => Some(Some(Face {
                u: *u,
                v: *v,
                size: *s,
            })),
            _ => None,
        };
        let hand = match &self.hand {
            Some(Field::Null) => Some(None),
            Some(Field::Nums(2, [u, v, _])) => Some(Some([*u, *v])),
            _ => None,
        };
        if let (Some(Field::Num(t)), Some(face), Some(hand)) = (&self.t, face, hand) {
            let t = *t;
            if t.is_finite()
                && last_t.is_none_or(|lt| t > lt)
                && face_finite(face)
                && hand_finite(hand)
            {
                return Ok(Frame { t, face, hand });
            }
        }
        // Anything else: the general rules and their exact messages.
        let val = |f: &Option<Field>| f.as_ref().map(Field::to_value);
        let (t, face, hand) = (val(&self.t), val(&self.face), val(&self.hand));
        parse_parts(t.as_ref(), face.as_ref(), hand.as_ref(), last_t)
    }
}

fn face_finite(f: Option<Face>) -> bool {
    f.is_none_or(|f| f.u.is_finite() && f.v.is_finite() && f.size.is_finite())
}

fn hand_finite(h: Option<[f64; 2]>) -> bool {
    h.is_none_or(|h| h[0].is_finite() && h[1].is_finite())
}

/// A robot's frames, validated while they are read (no per-frame tree).
struct FastFrames {
    frames: Vec<Frame>,
    skipped: Vec<Skipped>,
}

impl<'de> serde::Deserialize<'de> for FastFrames {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FastFrames;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of frames")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<FastFrames, A::Error> {
                let mut out = FastFrames {
                    frames: Vec::with_capacity(seq.size_hint().unwrap_or(0)),
                    skipped: Vec::new(),
                };
                let mut last_t = None;
                let mut index = 0;
                while let Some(slot) = seq.next_element::<FrameSlot>()? {
                    match slot.parse(last_t) {
                        Ok(f) => {
                            last_t = Some(f.t);
                            out.frames.push(f);
                        }
                        Err(reason) => out.skipped.push(Skipped {
                            index,
                            line: None,
                            reason,
                        }),
                    }
                    index += 1;
                }
                Ok(out)
            }
        }
        d.deserialize_seq(V)
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FastRobot {
    id: Strict,
    frames: FastFrames,
}

/// The well-formed arena, read without building a JSON tree of every frame.
/// Any doubt (a missing or odd field, an unknown key, a repeated key, a syntax
/// error) sends the text to the general path, which gives the exact message.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FastArena {
    format: Strict,
    version: Strict,
    image: Strict,
    robots: Vec<FastRobot>,
    #[serde(default)]
    truth: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    scenario: Option<serde::de::IgnoredAny>,
}

fn check_header(
    format: Option<&Value>,
    version: Option<&Value>,
    image: Option<&Value>,
) -> Result<(f64, f64), InputError> {
    match format.and_then(Value::as_str) {
        Some(FORMAT) => {}
        Some(other) => {
            return Err(InputError::coded(
                "C0103",
                format!("unknown format {other:?}, expected {FORMAT:?}"),
            ))
        }
        None => {
            return Err(InputError::coded(
                "C0103",
                format!("missing `format` (expected {FORMAT:?})"),
            ))
        }
    }
    match version.and_then(Value::as_u64) {
        Some(VERSION) => {}
        Some(v) => {
            return Err(InputError::coded(
                "C0104",
                format!("unsupported version {v}, expected {VERSION}"),
            ))
        }
        None => {
            return Err(InputError::coded(
                "C0104",
                "missing or non-integer `version`",
            ))
        }
    }
    match image {
        None => Err(InputError::coded(
            "C0105",
            "missing `image` {width, height}",
        )),
        Some(img) => {
            let w = img.get("width").and_then(Value::as_f64);
            let h = img.get("height").and_then(Value::as_f64);
            match (w, h) {
                (Some(w), Some(h)) if w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite() => {
                    Ok((w, h))
                }
                _ => Err(InputError::coded(
                    "C0105",
                    "`image` needs positive `width` and `height`",
                )),
            }
        }
    }
}

fn check_robot_id<'a>(
    ri: usize,
    id: Option<&'a Value>,
    seen: &mut std::collections::HashSet<String>,
) -> Result<&'a str, InputError> {
    let id = id
        .and_then(Value::as_str)
        .ok_or_else(|| InputError::coded("C0107", format!("robots[{ri}] has no string `id`")))?;
    validate_id(id).map_err(|e| InputError::coded("C0107", format!("robots[{ri}]: {e}")))?;
    if !seen.insert(id.to_string()) {
        return Err(InputError::coded(
            "C0108",
            format!("robots[{ri}]: duplicate id {id:?}"),
        ));
    }
    Ok(id)
}

fn parse_arena_fast(text: &str) -> Option<Result<Arena, InputError>> {
    let a: FastArena = serde_json::from_str(text).ok()?;
    let _ = (&a.truth, &a.scenario);
    let robots = a
        .robots
        .into_iter()
        .map(|r| (r.id.0, r.frames.frames, r.frames.skipped));
    Some(assemble(&a.format.0, &a.version.0, &a.image.0, robots))
}

/// The arena from what a fast path read: header checks and robot ids as the
/// general path checks them.
fn assemble(
    format: &Value,
    version: &Value,
    image: &Value,
    robots_in: impl ExactSizeIterator<Item = (Value, Vec<Frame>, Vec<Skipped>)>,
) -> Result<Arena, InputError> {
    let (width, height) = check_header(Some(format), Some(version), Some(image))?;
    let mut seen = std::collections::HashSet::new();
    let mut robots = Vec::with_capacity(robots_in.len());
    for (ri, (id, frames, skipped)) in robots_in.enumerate() {
        let id = check_robot_id(ri, Some(&id), &mut seen)?.to_string();
        robots.push(RobotInput {
            id,
            frames,
            skipped,
        });
    }
    Ok(Arena {
        width,
        height,
        robots,
    })
}

/// The byte scanner's reading of a plain arena (`None`: not of the plain
/// shape, the serde paths decide). For tests: `parse_arena` tries it first.
pub fn parse_arena_scan(text: &str) -> Option<Result<Arena, InputError>> {
    let sc = scan::scan(text)?;
    Some(assemble(
        &sc.format,
        &sc.version,
        &sc.image,
        sc.robots.into_iter(),
    ))
}

/// Parse through the serde paths only (typed reader, then the JSON tree),
/// without the byte scanner: for tests and comparisons.
pub fn parse_arena_serde(text: &str) -> Result<Arena, InputError> {
    let clean = sanitize_non_finite(text);
    if let Some(r) = parse_arena_fast(&clean) {
        return r;
    }
    parse_arena_tree(&clean)
}

/// Parse a whole arena document.
pub fn parse_arena(text: &str) -> Result<Arena, InputError> {
    // A document the scanner reads has no bare NaN/Infinity token (no `N` or
    // `I` outside its strings, which have no escapes), so sanitizing would
    // leave it as it is: the scanner reads the text itself first.
    if let Some(r) = parse_arena_scan(text) {
        return r;
    }
    let clean = sanitize_non_finite(text);
    if matches!(clean, std::borrow::Cow::Owned(_)) {
        if let Some(r) = parse_arena_scan(&clean) {
            return r;
        }
    }
    if let Some(r) = parse_arena_fast(&clean) {
        return r;
    }
    parse_arena_tree(&clean)
}

/// Parse a whole arena document through the general path only (a JSON tree
/// of every frame): what `parse_arena` must always agree with. For tests and
/// comparisons; `parse_arena` is the same and faster.
pub fn parse_arena_general(text: &str) -> Result<Arena, InputError> {
    parse_arena_tree(&sanitize_non_finite(text))
}

fn parse_arena_tree(clean: &str) -> Result<Arena, InputError> {
    let doc: Value = parse_strict(clean).map_err(|e| {
        if e.to_string().starts_with("duplicate key") {
            InputError::coded("C0110", format!("arena has a {e}"))
        } else {
            InputError::coded("C0101", format!("arena is not valid JSON: {e}"))
        }
    })?;
    let obj = doc
        .as_object()
        .ok_or_else(|| InputError::coded("C0102", "arena is not a JSON object"))?;
    let (width, height) = check_header(obj.get("format"), obj.get("version"), obj.get("image"))?;
    let robots_v = obj
        .get("robots")
        .and_then(Value::as_array)
        .ok_or_else(|| InputError::coded("C0106", "missing `robots` array"))?;
    let mut robots: Vec<RobotInput> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (ri, r) in robots_v.iter().enumerate() {
        let id = check_robot_id(ri, r.get("id"), &mut seen)?;
        let frames = r.get("frames").and_then(Value::as_array).ok_or_else(|| {
            InputError::coded("C0109", format!("robot {id:?} has no `frames` array"))
        })?;
        robots.push(frames_from_values(
            id,
            frames.iter().enumerate().map(|(i, v)| (i, None, Ok(v))),
        ));
    }
    Ok(Arena {
        width,
        height,
        robots,
    })
}

/// Robot ids become part of store keys: keep them printable and short.
pub fn validate_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > 64 {
        return Err(format!("robot id {id:?} must be 1 to 64 characters"));
    }
    if !id
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
    {
        return Err(format!(
            "robot id {id:?} may only use letters, digits, '-', '_' and '.'"
        ));
    }
    Ok(())
}

/// Parse one robot's JSON-lines stream (one frame object per line; blank lines
/// are ignored; a line that is not JSON is a skipped frame).
pub fn parse_jsonl(id: &str, text: &str) -> RobotInput {
    let mut parsed: Vec<(usize, Option<usize>, Result<Value, String>)> = Vec::new();
    let mut index = 0;
    for (ln, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v = parse_strict(&sanitize_non_finite(line))
            .map_err(|e| format!("line is not valid JSON: {e}"));
        parsed.push((index, Some(ln + 1), v));
        index += 1;
    }
    frames_from_values(
        id,
        parsed
            .iter()
            .map(|(i, l, v)| (*i, *l, v.as_ref().map_err(|e| e.clone()))),
    )
}

fn r2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// A frame as the JSON object of the input format (coordinates rounded to
/// 0.01 px, time to 0.1 ms).
pub fn frame_to_json(f: &Frame) -> Value {
    json!({
        "t": (f.t * 10000.0).round() / 10000.0,
        "face": f.face.map(|x| json!([r2(x.u), r2(x.v), r2(x.size)])),
        "hand": f.hand.map(|h| json!([r2(h[0]), r2(h[1])])),
    })
}

/// Serialize an arena (plus optional extra top-level fields such as ground
/// truth) in the input format.
pub fn arena_to_json(a: &Arena, extra: Option<Value>) -> Value {
    let robots: Vec<Value> = a
        .robots
        .iter()
        .map(|r| json!({"id": r.id, "frames": r.frames.iter().map(frame_to_json).collect::<Vec<_>>()}))
        .collect();
    let mut doc = json!({
        "format": FORMAT,
        "version": VERSION,
        "image": {"width": a.width, "height": a.height},
        "robots": robots,
    });
    if let (Some(Value::Object(m)), Some(d)) = (extra, doc.as_object_mut()) {
        for (k, v) in m {
            d.insert(k, v);
        }
    }
    doc
}

/// One robot's frames as JSON lines.
pub fn robot_to_jsonl(r: &RobotInput) -> String {
    let mut s = String::new();
    for f in &r.frames {
        s.push_str(&frame_to_json(f).to_string());
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_contract_example() {
        let a = parse_arena(
            r#"{"format": "gesturec-circle", "version": 1, "image": {"width": 640, "height": 480},
               "robots": [{"id": "r1", "frames": [{"t": 0.000, "face": [321.0, 118.5, 42.0], "hand": [300.2, 190.0]},
                                               {"t": 0.033, "face": null, "hand": null}]}]}"#,
        )
        .unwrap();
        assert_eq!(a.robots.len(), 1);
        assert_eq!(a.robots[0].frames.len(), 2);
        assert_eq!(
            a.robots[0].frames[0].face,
            Some(Face {
                u: 321.0,
                v: 118.5,
                size: 42.0
            })
        );
        assert_eq!(a.robots[0].frames[1].hand, None);
    }

    #[test]
    fn bad_frames_are_skipped_with_position() {
        let a = parse_arena(
            r#"{"format": "gesturec-circle", "version": 1, "image": {"width": 640, "height": 480},
               "robots": [{"id": "r1", "frames": [
                 {"t": 0.0, "face": [1, 2, 3], "hand": null},
                 {"t": 0.1, "face": [NaN, 2, 3], "hand": null},
                 {"t": -0.05, "face": null, "hand": null},
                 {"t": 0.2, "hand": null},
                 {"t": 0.3, "face": null, "hand": [1, -Infinity]},
                 {"t": 0.4, "face": [1, 2, 0], "hand": null},
                 {"t": 0.5, "face": [1, 2], "hand": null},
                 "x",
                 {"t": 0.6, "face": null, "hand": [5, 6]}]}]}"#,
        )
        .unwrap();
        let r = &a.robots[0];
        assert_eq!(r.frames.len(), 2);
        let idx: Vec<usize> = r.skipped.iter().map(|s| s.index).collect();
        assert_eq!(idx, vec![1, 2, 3, 4, 5, 6, 7]);
        assert!(r.skipped[1].reason.contains("backwards"));
        assert!(r.skipped[2].reason.contains("missing field `face`"));
    }

    #[test]
    fn rejects_wrong_documents() {
        assert!(parse_arena("not json").is_err());
        assert!(parse_arena(r#"{"format": "x", "version": 1}"#).is_err());
        assert!(parse_arena(r#"{"format": "gesturec-circle", "version": 2}"#).is_err());
        let dup = r#"{"format": "gesturec-circle", "version": 1, "image": {"width": 1, "height": 1},
                     "robots": [{"id": "a", "frames": []}, {"id": "a", "frames": []}]}"#;
        assert!(parse_arena(dup).unwrap_err().0.contains("duplicate"));
        let badid = r#"{"format": "gesturec-circle", "version": 1, "image": {"width": 1, "height": 1},
                     "robots": [{"id": "a:b", "frames": []}]}"#;
        assert!(parse_arena(badid).is_err());
    }

    #[test]
    fn sanitize_keeps_strings() {
        assert_eq!(
            sanitize_non_finite(r#"["NaN", NaN, -Infinity, NaNo]"#),
            r#"["NaN", null, null, NaNo]"#
        );
    }

    #[test]
    fn jsonl_lines_and_roundtrip() {
        let r = parse_jsonl(
            "r1",
            "{\"t\":0,\"face\":null,\"hand\":null}\n\nnope\n{\"t\":1,\"face\":[1,2,3],\"hand\":[4,5]}\n",
        );
        assert_eq!(r.frames.len(), 2);
        assert_eq!(r.skipped.len(), 1);
        assert_eq!(r.skipped[0].line, Some(3));
        let back = parse_jsonl("r1", &robot_to_jsonl(&r));
        assert_eq!(back.frames, r.frames);
    }
}
