//! Fuzz target: arbitrary bytes as one robot's JSON-lines stream
//! (`circle-robot --input`) never panic the line reader or the robot: every
//! non-blank line is a frame or a skipped frame at its own line, accepted
//! frames have finite, strictly increasing times, and the robot runs them in
//! the in-process store to the end of input.
#![no_main]

use gesturec_circle::config::Config;
use gesturec_circle::input::parse_jsonl;
use gesturec_circle::robot::run_robots;
use gesturec_circle::store::MemoryStore;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let input = parse_jsonl("r1", text);
    let lines = text.lines().filter(|l| !l.trim().is_empty()).count();
    assert_eq!(input.frames.len() + input.skipped.len(), lines);
    for s in &input.skipped {
        assert!(s.line.is_some_and(|l| l >= 1), "{s:?}");
    }
    for w in input.frames.windows(2) {
        assert!(w[0].t < w[1].t, "{:?}", w);
    }
    assert!(input.frames.iter().all(|f| f.t.is_finite()));
    let mut store = MemoryStore::new();
    let _ = run_robots(std::slice::from_ref(&input), &Config::default(), &mut store);
});
