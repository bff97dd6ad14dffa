//! Fuzz the parser with arbitrary token sequences (any front end's output).
//! Run: `cargo +nightly fuzz run parse_tokens`.
#![no_main]
use gesturec::language::token::{Span, Terminal, Token};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let toks = data.iter().enumerate().map(|(i, b)| {
        let t = Terminal::ALL[usize::from(*b) % Terminal::ALL.len()];
        Token::new(
            t,
            Span::Session {
                frame_start: i as u64,
                frame_end: i as u64,
                t_start: i as f64,
                t_end: i as f64,
            },
        )
    });
    let _ = gesturec::parse_tokens(toks);
});
