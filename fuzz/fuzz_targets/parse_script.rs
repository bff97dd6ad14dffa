//! Fuzz the `.gest` lexer and parser: any text must give a program or
//! diagnostics, never a panic; rendering the diagnostics must not panic either.
//! Run: `cargo +nightly fuzz run parse_script` (from the repository root).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        match gesturec::parse_script(text) {
            Ok(p) => {
                let again = gesturec::parse_script(&p.to_gest()).expect("printed programs parse");
                assert_eq!(again.pretty(), p.pretty());
            }
            Err(ds) => {
                let _ = gesturec::diagnostics::render_all(
                    &ds,
                    gesturec::diagnostics::Source::Script {
                        name: "fuzz.gest",
                        text,
                    },
                );
            }
        }
    }
});
