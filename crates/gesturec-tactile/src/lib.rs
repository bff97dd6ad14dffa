//! Tactile nudges: a multi-agent interpretation of force impulses
//! ("nudges") on a robot's end effector that reshape its running periodic
//! trajectory, after Voyles & Khosla, "Tactile gestures for human/robot
//! interaction". See docs/tactile.md.
//!
//! Stages: [`forces`] (input) → [`recognise`] + [`features`] (gesture
//! recognisers) → [`agents`] (interpretation agents: [`fuzzy`] models
//! feeding a [`neuron`]; [`contact`]; [`confusion`]) on a [`blackboard`] →
//! [`trajectory`] changes; [`engine`] runs them, [`operator`] simulates a
//! person nudging, [`eval`] measures, [`cli`] is the command line. Below
//! them: [`nudge`] (the sample, nudge and contact-filter types the stages
//! hand each other), [`diag`] (coded, located rejections and strict JSON)
//! and [`files`] (capped reads, same-file refusal, atomic outputs).
//!
//! Takes: a running trajectory and a force stream. Gives: events (nudges,
//! shape and parameter changes, the final trajectory). Must never: panic on
//! outside input, or need anything outside this crate to build, run or test.

pub mod agents;
pub mod blackboard;
pub mod cli;
pub mod confusion;
pub mod contact;
pub mod diag;
pub mod engine;
pub mod eval;
pub mod features;
pub mod files;
pub mod forces;
pub mod fuzzy;
pub mod neuron;
pub mod nudge;
pub mod operator;
pub mod recognise;
pub mod trajectory;
