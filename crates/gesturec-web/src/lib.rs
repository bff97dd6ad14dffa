//! gesturec's browser views: the session report (`gesturec report`, a
//! self-contained HTML file with SVG plots). See `docs/monitor.md`.
//!
//! Takes: sessions and scenes through the `gesturec` library.
//! Gives: HTML and SVG text, and the subcommand (`cli`), flattened into the
//! `gesturec` binary; the live teaching monitor (`gesturec serve`, `serve`).
//! Must never: implement a compiler stage (every stage is the library's).

pub mod cli;
pub mod report;
pub mod serve;
pub mod svg;
