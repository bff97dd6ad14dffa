//! Fuzz target: any text as a gesturec-scene file gives a scene or located
//! diagnostics (rendered without panicking); an accepted scene writes back to
//! JSON that reads back, and a palm gesture can be compiled against it.
#![no_main]

use gesturec::diagnostics::{render_all, Source};
use gesturec::world::scene::Scene;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Scene::from_json(text) {
        Ok(scene) => {
            let again = Scene::from_json(&scene.to_json()).expect("a written scene reads back");
            assert_eq!(again.objects.len(), scene.objects.len());
            if let Ok(p) = gesturec::parse_script("loop palm (0.4, 0.1) point (0.3, 0.2) end") {
                let _ = gesturec::compile(&p, &scene);
            }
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
