//! The lab's integration tests, one binary: the hand model, the synthesizer and the
//! pipeline on synthesized sessions.

mod hands_model;
mod hands_normalise;
mod hands_synth;
mod pipeline_dev;
mod real_hands;
mod session_e2e;
