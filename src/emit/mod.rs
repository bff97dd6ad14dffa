//! Emitters: the robot-program IR as text for robots and for people.
//!
//! Takes: an [`crate::ir::Program`] (spans annotated with lines when the
//! script text was known).
//! Gives: BehaviorTree.CPP v4 XML ([`bt`], documented in `docs/bt.md`) and a
//! readable listing with the resolved objects and positions ([`listing`]).
//! Must never: resolve or check anything (the IR is final), or emit XML that
//! is not well-formed.

pub mod bt;
pub mod listing;

/// `0.4` → `0.400`: positions in emitted text, millimetre precision.
pub(crate) fn m(v: f64) -> String {
    let s = format!("{v:.3}");
    if s == "-0.000" {
        "0.000".into()
    } else {
        s
    }
}
