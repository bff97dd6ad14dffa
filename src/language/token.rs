//! Gesture tokens: the one token type shared by every front end.
//!
//! Takes: nothing (this is a vocabulary module).
//! Gives: [`Terminal`] (the hand pose's grammatical role), [`Payload`] (what
//! the pose measured: a pointing ray, a palm point, a pinch width), [`Span`]
//! (a byte range in a `.gest` script, or a frame range with times in a landmark
//! session) and [`Token`], plus the `.gest` text form of a token stream.
//! Must never: interpret payloads against a scene (that is `semantics`), or
//! depend on which front end produced a token.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The grammar's terminal symbols. Each is one hand pose (or a two-hand pose).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Terminal {
    /// Index finger extended: deixis (object, then target) or the digit 1.
    Point,
    /// The digit 2.
    Two,
    /// The digit 3.
    Three,
    /// The digit 4.
    Four,
    /// Flat open hand: group selection after `loop`, or the digit 5.
    Palm,
    /// Both hands flat at once: ten, in a count.
    Ten,
    /// Thumb up: condition "present"; closes a count.
    Yes,
    /// Thumb down: condition "absent".
    No,
    /// Thumb and index apart: condition "size within the interval".
    Pinch,
    /// The OK sign: opens a branch.
    Branch,
    /// Thumb, index and pinky out: opens a loop.
    Loop,
    /// Fist: closes the innermost loop or branch.
    End,
    /// Both fists at once: removes the previous token before parsing.
    Undo,
}

impl Terminal {
    /// Every terminal, in a fixed order.
    pub const ALL: [Terminal; 13] = [
        Terminal::Point,
        Terminal::Two,
        Terminal::Three,
        Terminal::Four,
        Terminal::Palm,
        Terminal::Ten,
        Terminal::Yes,
        Terminal::No,
        Terminal::Pinch,
        Terminal::Branch,
        Terminal::Loop,
        Terminal::End,
        Terminal::Undo,
    ];

    /// The `.gest` keyword of this terminal.
    pub fn keyword(self) -> &'static str {
        match self {
            Terminal::Point => "point",
            Terminal::Two => "two",
            Terminal::Three => "three",
            Terminal::Four => "four",
            Terminal::Palm => "palm",
            Terminal::Ten => "ten",
            Terminal::Yes => "yes",
            Terminal::No => "no",
            Terminal::Pinch => "pinch",
            Terminal::Branch => "branch",
            Terminal::Loop => "loop",
            Terminal::End => "end",
            Terminal::Undo => "undo",
        }
    }

    /// The name of the gesture a person makes, for messages.
    pub fn gesture_name(self) -> &'static str {
        match self {
            Terminal::Point => "point",
            Terminal::Two => "two",
            Terminal::Three => "three",
            Terminal::Four => "four",
            Terminal::Palm => "palm",
            Terminal::Ten => "ten (both palms)",
            Terminal::Yes => "thumb-up",
            Terminal::No => "thumb-down",
            Terminal::Pinch => "pinch",
            Terminal::Branch => "branch (ok sign)",
            Terminal::Loop => "loop (ily sign)",
            Terminal::End => "end (fist)",
            Terminal::Undo => "undo (both fists)",
        }
    }

    /// Looks a `.gest` keyword or alias up.
    pub fn from_keyword(word: &str) -> Option<Terminal> {
        Some(match word {
            "point" => Terminal::Point,
            "two" => Terminal::Two,
            "three" => Terminal::Three,
            "four" => Terminal::Four,
            "palm" => Terminal::Palm,
            "ten" => Terminal::Ten,
            "yes" | "thumb_up" => Terminal::Yes,
            "no" | "thumb_down" => Terminal::No,
            "pinch" => Terminal::Pinch,
            "branch" | "ok" => Terminal::Branch,
            "loop" | "ily" => Terminal::Loop,
            "end" | "fist" => Terminal::End,
            "undo" => Terminal::Undo,
            _ => return None,
        })
    }
}

impl fmt::Display for Terminal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// What a pointing hand or a palm designates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Deixis {
    /// A perfect hit on the scene object with this id (script form `@ID`).
    Object { id: String },
    /// A point on the table plane (script form `(x, y)`), metres.
    Table { x: f64, y: f64 },
    /// A raw ray in workspace metres (script form `(x, y, z) -> (dx, dy, dz)`):
    /// what a pointing hand gives, landmark 5 through landmark 7.
    Ray {
        origin: [f64; 3],
        direction: [f64; 3],
    },
}

impl fmt::Display for Deixis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Deixis::Object { id } => write!(f, "@{id}"),
            Deixis::Table { x, y } => write!(f, "({x}, {y})"),
            Deixis::Ray {
                origin: o,
                direction: d,
            } => {
                write!(
                    f,
                    "({}, {}, {}) -> ({}, {}, {})",
                    o[0], o[1], o[2], d[0], d[1], d[2]
                )
            }
        }
    }
}

/// What a token measured, besides its terminal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Payload {
    /// Nothing measured (a bare `point` or `palm`, or a pose without payload).
    #[default]
    None,
    /// For POINT and PALM: what the hand designates.
    Deixis { deixis: Deixis },
    /// For PINCH: the opening between thumb tip and index tip, metres.
    Width { metres: f64 },
}

impl Payload {
    /// The deixis of a POINT or PALM, if any.
    pub fn deixis(&self) -> Option<&Deixis> {
        match self {
            Payload::Deixis { deixis } => Some(deixis),
            _ => None,
        }
    }
}

/// Where a token (or an AST node made of tokens) came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Span {
    /// A byte range `start..end` in a `.gest` script.
    Script { start: usize, end: usize },
    /// A frame range (inclusive) with times in seconds in a landmark session.
    Session {
        frame_start: u64,
        frame_end: u64,
        t_start: f64,
        t_end: f64,
    },
}

impl Default for Span {
    fn default() -> Self {
        Span::Script { start: 0, end: 0 }
    }
}

impl Span {
    /// The smallest span covering both. Spans of different kinds keep `self`.
    pub fn to(self, other: Span) -> Span {
        match (self, other) {
            (Span::Script { start: a, end: b }, Span::Script { start: c, end: d }) => {
                Span::Script {
                    start: a.min(c),
                    end: b.max(d),
                }
            }
            (
                Span::Session {
                    frame_start: f0,
                    frame_end: f1,
                    t_start: t0,
                    t_end: t1,
                },
                Span::Session {
                    frame_start: g0,
                    frame_end: g1,
                    t_start: s0,
                    t_end: s1,
                },
            ) => Span::Session {
                frame_start: f0.min(g0),
                frame_end: f1.max(g1),
                t_start: t0.min(s0),
                t_end: t1.max(s1),
            },
            (a, _) => a,
        }
    }

    /// A short human form: `bytes 3..9` or `frames 120-164 (t 4.00-5.47 s)`.
    /// Scripts are better rendered with line and column by `diagnostics`.
    pub fn describe(&self) -> String {
        match self {
            Span::Script { start, end } => format!("bytes {start}..{end}"),
            Span::Session {
                frame_start,
                frame_end,
                t_start,
                t_end,
            } => {
                format!("frames {frame_start}-{frame_end} (t {t_start:.2}-{t_end:.2} s)")
            }
        }
    }
}

/// A terminal plus its payload plus where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Token {
    pub terminal: Terminal,
    #[serde(default, skip_serializing_if = "is_none_payload")]
    pub payload: Payload,
    pub span: Span,
}

fn is_none_payload(p: &Payload) -> bool {
    matches!(p, Payload::None)
}

impl Token {
    /// A token without payload.
    pub fn new(terminal: Terminal, span: Span) -> Token {
        Token {
            terminal,
            payload: Payload::None,
            span,
        }
    }

    /// A token with a payload.
    pub fn with_payload(terminal: Terminal, payload: Payload, span: Span) -> Token {
        Token {
            terminal,
            payload,
            span,
        }
    }

    /// The token in `.gest` syntax, e.g. `point @box` or `pinch 0.04`.
    pub fn to_gest(&self) -> String {
        match &self.payload {
            Payload::None => self.terminal.keyword().to_string(),
            Payload::Deixis { deixis } => format!("{} {}", self.terminal.keyword(), deixis),
            Payload::Width { metres } => format!("{} {}", self.terminal.keyword(), metres),
        }
    }
}

/// Writes a token stream as `.gest` text that parses back to the same tokens,
/// one token per line; with `times`, session spans are added as comments.
///
/// ```
/// use gesturec::language::token::{Token, Terminal, Span, tokens_to_gest};
/// let toks = vec![Token::new(Terminal::Loop, Span::default()), Token::new(Terminal::End, Span::default())];
/// assert_eq!(tokens_to_gest(&toks, false), "loop\nend\n");
/// ```
pub fn tokens_to_gest(tokens: &[Token], times: bool) -> String {
    let mut out = String::new();
    for t in tokens {
        out.push_str(&t.to_gest());
        if times {
            if let Span::Session {
                frame_start,
                frame_end,
                t_start,
                t_end,
            } = t.span
            {
                out.push_str(&format!(
                    "    # t {t_start:.3}-{t_end:.3} s, frames {frame_start}-{frame_end}"
                ));
            }
        }
        out.push('\n');
    }
    out
}
