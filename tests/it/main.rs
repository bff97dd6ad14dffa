//! The library's integration tests, one binary (modules by stage). Data under
//! `tests/data/`; golden files are blessed with `UPDATE_GOLDEN=1` (`golden`).

mod golden;
mod mp_camera;

mod bad_inputs;
mod docs_codes;
mod golden_grammar;
mod grammar_props;
mod grammar_session_spans;
mod live;
mod parallel;
mod semantics_emit;
mod semantics_errors;
mod semantics_props;
mod semantics_simulate;
mod semantics_state;
mod semantics_tasks;
mod session_fast;
mod session_input;
mod session_stream;
