//! Tactile nudges (issue 5). Work in progress: see crates/gesturec-tactile.
