//! Fuzz target: a token stream (`gesturec compile --emit tokens` output, the
//! `.gest` form of any front end's tokens) with arbitrary bytes: lexing and
//! parsing never panic, diagnostics render, and tokens printed back lex again.
#![no_main]

use gesturec::diagnostics::{render_all, Source};
use gesturec::language::token::tokens_to_gest;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match gesturec::language::lexer::lex(text) {
        Ok(tokens) => {
            let printed = tokens_to_gest(&tokens, true);
            let again = gesturec::language::lexer::lex(&printed).expect("printed tokens lex");
            assert_eq!(again.len(), tokens.len());
            let _ = gesturec::parse_tokens(tokens);
        }
        Err(ds) => {
            let _ = render_all(
                &ds,
                Source::Script {
                    name: "fuzz.gest",
                    text,
                },
            );
        }
    }
});
