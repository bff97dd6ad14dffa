//! The live events: plain data (serde) shared by `gesturec live`, the web
//! monitor and embedders.
//!
//! Takes: nothing (a vocabulary module).
//! Gives: [`Event`] and the types inside it. Serialised, every event is one
//! JSON object with an `event` field naming its kind (`started`, `pose`,
//! `hand_lost`, `token`, `undo`, `unexpected`, `expect`, `program`,
//! `resolved`, `diagnostic`, `reset`, `finished`); `docs/live.md` documents
//! them and `docs/live.schema.json` is their JSON Schema.
//! Stability: [`EVENTS_VERSION`] is written in `started`. Within a version,
//! fields are only ever added (never renamed, removed or retyped); a reader
//! must ignore fields it does not know.
//! Must never: hold logic (that is `live::teach` and `live::Live`).

use crate::diagnostics::Diagnostic;
use crate::hands::landmarks::FrameKind;
use crate::ir;
use crate::language::ast::{self, Cond, Deictic};
use crate::language::token::{Span, Terminal, Token};
use serde::Serialize;

/// The version of the event format (in the `started` event).
pub const EVENTS_VERSION: u32 = 1;

/// One live event. Serialised with an `event` tag, e.g. `{"event":"token",...}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The first event of a stream: what is being read.
    Started(Started),
    /// What one hand shows now (at most ~10 per second per hand, and on every change).
    Pose(Pose),
    /// A hand's track ended (unseen for the tracking timeout); its pose state is gone.
    HandLost(HandLost),
    /// A gesture token was decided and added to the program.
    Token(TokenEvent),
    /// An UNDO (both fists) removed the token before it.
    Undo(UndoEvent),
    /// A token that cannot come next here: reported with what may come next, and
    /// dropped from the program (see `docs/live.md`, "Recovery").
    Unexpected(Unexpected),
    /// What may come next, after every change of the token list.
    Expect(Expect),
    /// The program so far, after every change of the token list.
    Program(ProgramEvent),
    /// With a scene: the check of the program (or of its complete statements so far).
    Resolved(Resolved),
    /// A problem not tied to one token event (reader warnings, an undo with nothing to undo).
    Diagnostic(DiagnosticEvent),
    /// The teaching was reset: no tokens, an empty program.
    Reset(ResetEvent),
    /// End of teaching (explicit, or the end of the input): the final state.
    Finished(Finished),
}

/// `started`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Started {
    /// [`EVENTS_VERSION`].
    pub version: u32,
    /// The input's name (a path, `-`, or what the embedder chose).
    pub input: String,
    /// `image` (MediaPipe image coordinates: no metric payloads) or `workspace`;
    /// `None` when tokens are pushed directly.
    pub frame_kind: Option<FrameKind>,
    /// Whether a scene was given (then `resolved` events follow).
    pub scene: bool,
}

/// Where a hand is in the dwell filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DwellState {
    /// No pose stable: waiting.
    Armed,
    /// A pose is stable and its dwell time runs (`progress` < 1).
    Holding,
    /// A stable palm or fist waits for a second hand (TEN / UNDO).
    Pending,
    /// The pose's token was given; the hand must leave the pose to give it again.
    Fired,
}

/// `pose`: one hand, one frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pose {
    /// The hand's track: a small id, the lowest free one (as `gesturec classify`'s `hand`).
    pub hand: u64,
    /// The frame index and time (seconds) of this observation.
    pub frame: u64,
    pub t: f64,
    /// The classifier's most likely label in this frame (`none` included), e.g. `palm`, `thumb_up`.
    pub label: String,
    /// Its probability in this frame.
    pub probability: f32,
    /// The terminal this label gives, if any (`none` gives none).
    pub terminal: Option<Terminal>,
    /// The dwell filter's state for this hand.
    pub dwell: DwellState,
    /// The label the dwell filter holds (Holding, Pending, Fired), else `None`.
    pub dwell_label: Option<String>,
    /// Held time over the dwell time, 0..1 (1 once decided).
    pub progress: f64,
}

/// `hand_lost`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandLost {
    pub hand: u64,
    pub t: f64,
}

/// When a token was decided (its latency reference).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Decided {
    pub frame: u64,
    pub t: f64,
}

/// `token`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TokenEvent {
    /// Its position in the program's token list (0-based) after it was added.
    pub index: usize,
    /// Terminal, payload and span (frames and times of the stable pose).
    pub token: Token,
    /// When it was decided (`None` for tokens pushed directly).
    pub decided: Option<Decided>,
}

/// `undo`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UndoEvent {
    /// The UNDO token itself (its span: the two fists).
    pub undo: Token,
    /// The token it removed (a dropped `unexpected` one included), `None` when
    /// there was nothing to undo (then a W0001 `diagnostic` follows).
    pub removed: Option<Token>,
    /// Whether the removed token had been dropped as unexpected.
    pub removed_was_unexpected: bool,
    pub decided: Option<Decided>,
}

/// `unexpected`: the token could not come next.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Unexpected {
    pub token: Token,
    pub decided: Option<Decided>,
    /// The parser's diagnostic (E0101, E0103 or E0104), located at the token.
    pub diagnostic: Diagnostic,
    /// What could have come instead (the same as the last `expect`).
    pub expected: Expect,
    /// Always `true` in this version: the token is not part of the program
    /// (an UNDO right after it removes it; see `docs/live.md`).
    pub dropped: bool,
}

/// One thing that may come next, in a person's words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Choice {
    /// A stable name of the grammar position: `place`, `group`, `condition`,
    /// `statement`, `first_statement`, `end`, `count`, `count_close`.
    pub role: String,
    /// E.g. "the place to put it (POINT)".
    pub text: String,
    /// The terminals that fill it.
    pub terminals: Vec<Terminal>,
}

/// `expect`: what may come next after the current tokens.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Expect {
    /// How many tokens the program has.
    pub after: usize,
    /// Every terminal that may come next (UNDO always may and is not listed).
    pub terminals: Vec<Terminal>,
    /// The same, grouped by grammar position.
    pub choices: Vec<Choice>,
    /// Whether the program is complete as it is (teaching may end here).
    pub complete: bool,
    /// One sentence, e.g. "END, or another statement (POINT, LOOP, BRANCH)".
    pub text: String,
}

/// `program`: the program so far.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProgramEvent {
    /// How many tokens the program has.
    pub tokens: usize,
    /// Whether the tokens parse as a whole program.
    pub complete: bool,
    /// The parsed AST (`language::ast`, as `gesturec compile --emit ast --format json`),
    /// present exactly when `complete`.
    pub ast: Option<ast::Program>,
    /// The program so far as a tree, open parts marked `complete: false`
    /// (always present; equal in content to `ast` when complete, with each
    /// `branch` shown as its own arm).
    pub outline: Vec<Node>,
    /// The outline as indented text, `…` for what is missing.
    pub text: String,
}

/// What kind of loop an open `loop` turned out to be.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopForm {
    /// Not known yet (only `loop` so far).
    Open,
    /// `loop palm …`: for each object of a group.
    ForEach,
    /// `loop cond+ …`: while the conditions hold.
    While,
    /// `loop stmt+ end count`: repeat n times.
    Repeat,
}

/// A count being given after a repeat loop's `end`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CountSoFar {
    pub tens: u32,
    pub digit: Option<u8>,
    /// Closed by YES.
    pub closed: bool,
}

/// One node of the outline.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Node {
    /// `point point`: pick, then place (`place` is `None` until the second point).
    Move {
        pick: Deictic,
        place: Option<Deictic>,
        complete: bool,
        span: Span,
    },
    /// A loop of any form.
    Loop {
        form: LoopForm,
        group: Option<Deictic>,
        conds: Vec<Cond>,
        body: Vec<Node>,
        /// Whether its `end` was given.
        ended: bool,
        count: Option<CountSoFar>,
        complete: bool,
        span: Span,
    },
    /// One `branch cond* stmt+ end` arm (consecutive arms form an if / else-if chain).
    Branch {
        conds: Vec<Cond>,
        body: Vec<Node>,
        complete: bool,
        span: Span,
    },
}

/// `resolved`: the check against the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Resolved {
    /// Whether this is the whole program (`true`) or its complete top-level statements so far.
    pub complete: bool,
    /// How many tokens were checked (the first `checked_tokens` of the program).
    pub checked_tokens: usize,
    /// Whether the check found no errors.
    pub ok: bool,
    /// The checked program (gesturec-ir, `docs/ir.md`) when `complete` and `ok`.
    pub ir: Option<ir::Program>,
    /// Its listing, with the IR.
    pub listing: Option<String>,
    /// Errors and warnings, located at the gestures (frames and times).
    pub diagnostics: Vec<Diagnostic>,
}

/// `diagnostic`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DiagnosticEvent {
    pub diagnostic: Diagnostic,
}

/// `reset`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResetEvent {
    /// How many tokens were discarded.
    pub discarded: usize,
}

/// `finished`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finished {
    /// How many tokens the program has.
    pub tokens: usize,
    pub complete: bool,
    /// Tokens dropped as unexpected and not undone.
    pub dropped: usize,
    /// Frames read and skipped (0 when tokens were pushed directly).
    pub frames: u64,
    pub frames_skipped: u64,
    /// The final program's text form (`.gest`), when complete.
    pub gest: Option<String>,
}

impl Event {
    /// The event's kind, as in its `event` field.
    pub fn kind(&self) -> &'static str {
        match self {
            Event::Started(_) => "started",
            Event::Pose(_) => "pose",
            Event::HandLost(_) => "hand_lost",
            Event::Token(_) => "token",
            Event::Undo(_) => "undo",
            Event::Unexpected(_) => "unexpected",
            Event::Expect(_) => "expect",
            Event::Program(_) => "program",
            Event::Resolved(_) => "resolved",
            Event::Diagnostic(_) => "diagnostic",
            Event::Reset(_) => "reset",
            Event::Finished(_) => "finished",
        }
    }

    /// One JSON line (no newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self)
            .unwrap_or_else(|e| format!("{{\"event\":\"error\",\"message\":\"{e}\"}}"))
    }
}
