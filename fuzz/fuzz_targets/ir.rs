//! Fuzz target: any text as gesturec-ir gives a program or diagnostics (rendered
//! without panicking); an accepted program writes back to JSON that reads back,
//! and simulating it ends (the guards bound every run) without panicking.
#![no_main]

use gesturec::diagnostics::{render_all, Source};
use gesturec::simulate::{run, SimOptions};
use gesturec::world::scene::Scene;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match gesturec::ir::Program::from_json(text) {
        Ok(p) => {
            let again =
                gesturec::ir::Program::from_json(&p.to_json()).expect("written IR reads back");
            assert_eq!(again, p);
            let opts = SimOptions {
                max_iterations: 10,
                max_moves: 1000,
                max_nodes: 20_000,
            };
            let _ = run(&p, &Scene::empty_table(), &opts);
        }
        Err(ds) => {
            let _ = render_all(
                &ds,
                Source::Script {
                    name: "fuzz.json",
                    text,
                },
            );
        }
    }
});
