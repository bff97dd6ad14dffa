//! Hand landmarks: the shared vocabulary of the landmark front end.
//!
//! Takes: nothing (types and constants only).
//! Gives: MediaPipe landmark indices, [`Landmarks`] (21 points), the
//! coordinate frame a session is in ([`FrameKind`]), one observed hand
//! ([`HandObs`]) and one frame of a session ([`Frame`]), as every session
//! reader produces them and every later stage (normalise, classify, dwell)
//! consumes them.
//! Must never: parse files (that is `session`) or compute features (that is `normalise`).

use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// 21 landmarks, MediaPipe order, `[x, y, z]` in the frame's units.
pub type Landmarks = [[f64; 3]; 21];

pub const WRIST: usize = 0;
pub const THUMB_CMC: usize = 1;
pub const THUMB_MCP: usize = 2;
pub const THUMB_IP: usize = 3;
pub const THUMB_TIP: usize = 4;
pub const INDEX_MCP: usize = 5;
pub const INDEX_PIP: usize = 6;
pub const INDEX_DIP: usize = 7;
pub const INDEX_TIP: usize = 8;
pub const MIDDLE_MCP: usize = 9;
pub const MIDDLE_PIP: usize = 10;
pub const MIDDLE_DIP: usize = 11;
pub const MIDDLE_TIP: usize = 12;
pub const RING_MCP: usize = 13;
pub const RING_PIP: usize = 14;
pub const RING_DIP: usize = 15;
pub const RING_TIP: usize = 16;
pub const PINKY_MCP: usize = 17;
pub const PINKY_PIP: usize = 18;
pub const PINKY_DIP: usize = 19;
pub const PINKY_TIP: usize = 20;

/// The coordinate frame of a session's landmarks (after any extrinsic was applied).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameKind {
    /// Metres, z up, table plane at z = 0 (calibrated): rays and palm points are metric.
    Workspace,
    /// MediaPipe image-normalised x, y in [0, 1] (y down) and relative z:
    /// shape only; no metric payloads can be measured.
    Image,
}

impl FrameKind {
    /// The world's up direction in this frame (workspace: +z; image: -y).
    pub fn up(self) -> [f64; 3] {
        match self {
            FrameKind::Workspace => [0.0, 0.0, 1.0],
            FrameKind::Image => [0.0, -1.0, 0.0],
        }
    }
}

/// A handedness label as read: `Left` and `Right` without an allocation.
pub fn handedness_label(s: &str) -> Cow<'static, str> {
    match s {
        "Left" => Cow::Borrowed("Left"),
        "Right" => Cow::Borrowed("Right"),
        other => Cow::Owned(other.to_string()),
    }
}

/// One hand seen in one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandObs {
    /// As reported by the tracker; unreliable, never used for classification.
    pub handedness: Option<Cow<'static, str>>,
    pub score: Option<f64>,
    pub landmarks: Landmarks,
}

/// One frame of a session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// 0-based index of this frame among the session's frames (skipped ones included).
    pub index: u64,
    /// Seconds since the session's start.
    pub t: f64,
    pub kind: FrameKind,
    pub hands: Vec<HandObs>,
    /// Each hand's index in the input line when it differs from its place in `hands`
    /// (a duplicate was dropped); empty when they are the same.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub input_index: Vec<usize>,
}

impl Frame {
    /// The index in the input line of hand `k` of `hands`.
    pub fn input_index(&self, k: usize) -> usize {
        self.input_index.get(k).copied().unwrap_or(k)
    }
}
