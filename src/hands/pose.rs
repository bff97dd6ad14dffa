//! Pose labels and the classifier interface shared by the landmark front end.
//!
//! Takes: nothing (vocabulary and a trait).
//! Gives: [`PoseLabel`], the classifier's output classes in a fixed order,
//! their mapping to grammar terminals, and [`PoseClassifier`], the interface
//! between feature rows and label probabilities (implemented by `classify`).
//! Must never: depend on a particular model runtime.

use crate::language::token::Terminal;
use serde::{Deserialize, Serialize};

/// One-hand pose classes, in the order of the model's output columns.
/// TEN and UNDO are two-hand combinations (two `Palm`, two `Fist`) made by `dwell`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum PoseLabel {
    None,
    Point,
    Two,
    Three,
    Four,
    Palm,
    ThumbUp,
    ThumbDown,
    Pinch,
    Ok,
    Ily,
    Fist,
}

impl PoseLabel {
    pub const COUNT: usize = 12;
    /// Every label, in output-column order.
    pub const ALL: [PoseLabel; 12] = [
        PoseLabel::None,
        PoseLabel::Point,
        PoseLabel::Two,
        PoseLabel::Three,
        PoseLabel::Four,
        PoseLabel::Palm,
        PoseLabel::ThumbUp,
        PoseLabel::ThumbDown,
        PoseLabel::Pinch,
        PoseLabel::Ok,
        PoseLabel::Ily,
        PoseLabel::Fist,
    ];

    /// The label's name as the model metadata and `gesturec classify` write it.
    pub fn name(self) -> &'static str {
        match self {
            PoseLabel::None => "none",
            PoseLabel::Point => "point",
            PoseLabel::Two => "two",
            PoseLabel::Three => "three",
            PoseLabel::Four => "four",
            PoseLabel::Palm => "palm",
            PoseLabel::ThumbUp => "thumb_up",
            PoseLabel::ThumbDown => "thumb_down",
            PoseLabel::Pinch => "pinch",
            PoseLabel::Ok => "ok",
            PoseLabel::Ily => "ily",
            PoseLabel::Fist => "fist",
        }
    }

    pub fn from_name(s: &str) -> Option<PoseLabel> {
        PoseLabel::ALL.iter().copied().find(|l| l.name() == s)
    }

    /// The column of this label in a probability row.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The one-hand terminal this pose stands for (None for `none`).
    pub fn terminal(self) -> Option<Terminal> {
        Some(match self {
            PoseLabel::None => return None,
            PoseLabel::Point => Terminal::Point,
            PoseLabel::Two => Terminal::Two,
            PoseLabel::Three => Terminal::Three,
            PoseLabel::Four => Terminal::Four,
            PoseLabel::Palm => Terminal::Palm,
            PoseLabel::ThumbUp => Terminal::Yes,
            PoseLabel::ThumbDown => Terminal::No,
            PoseLabel::Pinch => Terminal::Pinch,
            PoseLabel::Ok => Terminal::Branch,
            PoseLabel::Ily => Terminal::Loop,
            PoseLabel::Fist => Terminal::End,
        })
    }
}

/// Errors of a classifier (model loading or inference). The codes are in
/// [`ClassifyError::diagnostic`], not in the messages.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassifyError {
    /// The model file (or the runtime library) could not be read (E0600): exit 2.
    #[error("cannot load the pose model {path}: {reason}")]
    Read { path: String, reason: String },
    /// The model file was read but is not a usable pose model: E0603 (feature
    /// layout), E0604 (labels or shape), E0605 (not ONNX / refused by the runtime): exit 1.
    #[error("the pose model {path} is not usable: {reason}")]
    Model {
        code: &'static str,
        path: String,
        reason: String,
    },
    /// E0601.
    #[error("pose model inference failed: {0}")]
    Inference(String),
    /// E0602.
    #[error("feature rows have {got} values, the model expects {expected}")]
    Shape { got: usize, expected: usize },
}

impl ClassifyError {
    /// The stable code of this error.
    pub fn code(&self) -> &'static str {
        match self {
            ClassifyError::Read { .. } => "E0600",
            ClassifyError::Model { code, .. } => code,
            ClassifyError::Inference(_) => "E0601",
            ClassifyError::Shape { .. } => "E0602",
        }
    }

    /// The error as a coded diagnostic with a hint.
    pub fn diagnostic(&self) -> crate::Diagnostic {
        let d = crate::Diagnostic::unlocated(
            self.code(),
            crate::diagnostics::Severity::Error,
            self.to_string(),
        );
        match self {
            ClassifyError::Read { .. } => d.with_help("check the path given to --model (or ORT_DYLIB_PATH for native ONNX Runtime)"),
            ClassifyError::Model { .. } => d.with_help("train and export a model with training/train_mlp.py, or omit --model to use the built-in one"),
            _ => d,
        }
    }
}

impl From<ClassifyError> for crate::Error {
    fn from(e: ClassifyError) -> Self {
        match e {
            ClassifyError::Read { .. } => crate::Error::Io(e.diagnostic()),
            _ => crate::Error::Rejected(crate::Diagnostics::one(e.diagnostic())),
        }
    }
}

/// Maps feature rows to label probabilities.
pub trait PoseClassifier {
    /// Values per feature row.
    fn feature_len(&self) -> usize;
    /// `features` holds `n` rows of `feature_len()` values; returns `n` rows of
    /// [`PoseLabel::COUNT`] probabilities (each row sums to 1), in the same order.
    fn classify_batch(&mut self, features: &[f32], n: usize) -> Result<Vec<f32>, ClassifyError>;
}
