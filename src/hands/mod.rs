//! The landmark front end: hand landmark sessions to gesture tokens.
//!
//! Takes: landmark streams (gesturec-session JSONL or MediaPipe HandLandmarker
//! lines) on any `BufRead`.
//! Gives: frames ([`session`]), feature rows ([`normalise`]), pose probabilities
//! ([`classify`], the ONNX MLP, run by the built-in engine [`mlp`] or `ort`), hand tracks
//! ([`track`]), gesture tokens with payloads ([`dwell`]), the whole stream ([`pipeline`],
//! and across threads [`parallel`]), and what `check-session` compares ([`check`]).
//! Must never: hold a whole session in memory, decide by handedness labels, or
//! depend on the synthesizer (that is `gesturec-lab`, which depends on this).

pub mod check;
pub mod classify;
pub mod dwell;
pub mod landmarks;
pub mod mlp;
pub mod normalise;
pub mod parallel;
pub mod pipeline;
pub mod pose;
pub mod session;
pub mod track;
