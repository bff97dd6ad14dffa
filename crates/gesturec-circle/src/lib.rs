//! Circling selection of robot groups (issues 6 and 16): each robot filters its
//! own camera's face and hand tracks (gated Kalman filters, noise estimated
//! from the face's jitter) and decides whether the user circled it (face inside the
//! hand-path polygon: the cone argument), reads the lateral command gesture, and
//! the group agrees through a shared store (in-memory or Redis) on who is
//! selected and which command wins the weighted vote.
//!
//! Takes: tracker output (arena JSON or per-robot JSON lines). Gives: per-robot
//! decisions with timestamped state transitions, plus a synthesizer and an
//! evaluation harness. Never: reads anything outside its inputs, panics on bad
//! input, or drops a bad frame without counting and reporting it.

pub mod arena;
pub mod cli;
pub mod command;
pub mod config;
pub mod eval;
pub mod input;
pub mod rng;
pub mod robot;
pub mod segment;
pub mod selection;
pub mod state;
pub mod store;
pub mod track;
