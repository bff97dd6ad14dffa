//! Tests only: see `tests/browser/` and docs/monitor.md.
