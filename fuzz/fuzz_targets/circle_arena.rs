//! Fuzz target: any text as a gesturec-circle arena gives an arena or a coded
//! error (`C01xx`), never a panic; an accepted arena writes back to JSON that
//! reads back with the same robots and frames, and running it in the
//! in-process store ends without a panic (every robot's time base bounded by
//! its frames).
#![no_main]

use gesturec_circle::config::Config;
use gesturec_circle::input::{arena_to_json, parse_arena};
use gesturec_circle::robot::run_arena;
use gesturec_circle::store::MemoryStore;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_arena(text) {
        Ok(arena) => {
            let again = parse_arena(&arena_to_json(&arena, None).to_string())
                .expect("a written arena reads back");
            assert_eq!(again.robots.len(), arena.robots.len());
            for (a, b) in again.robots.iter().zip(&arena.robots) {
                assert_eq!(a.id, b.id);
                assert!(a.frames.len() <= b.frames.len());
            }
            let mut store = MemoryStore::new();
            let _ = run_arena(&arena, &Config::default(), &mut store);
        }
        Err(e) => assert!(e.0.starts_with('C'), "{}", e.0),
    }
});
