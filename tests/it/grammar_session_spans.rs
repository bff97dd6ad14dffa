//! Tokens from a landmark session carry frame/time spans; diagnostics name them.

use gesturec::diagnostics::{render_all, Source};
use gesturec::language::token::{Span, Terminal, Token};

fn tok(t: Terminal, i: u64) -> Token {
    Token::new(
        t,
        Span::Session {
            frame_start: i * 30,
            frame_end: i * 30 + 20,
            t_start: i as f64,
            t_end: i as f64 + 0.66,
        },
    )
}

#[test]
fn session_errors_name_frames_and_times() {
    let toks = vec![
        tok(Terminal::Loop, 1),
        tok(Terminal::Point, 2),
        tok(Terminal::Point, 3),
    ];
    let err = gesturec::parse_tokens(toks).unwrap_err();
    assert_eq!(err.0[0].code, "E0102");
    let text = render_all(&err, Source::Session { name: "s.jsonl" });
    assert!(text.contains("frames 30-50 (t 1.00-1.66 s)"), "{text}");
    assert!(text.contains("never closed"), "{text}");
}

#[test]
fn session_spans_merge_over_a_statement() {
    let toks = vec![tok(Terminal::Point, 1), tok(Terminal::Point, 2)];
    let p = gesturec::parse_tokens(toks).unwrap();
    assert_eq!(
        p.body[0].span(),
        Span::Session {
            frame_start: 30,
            frame_end: 80,
            t_start: 1.0,
            t_end: 2.66
        }
    );
}

#[test]
fn undo_removes_the_previous_token_for_every_front_end() {
    let toks = vec![
        tok(Terminal::Point, 1),
        tok(Terminal::Two, 2),
        tok(Terminal::Undo, 3),
        tok(Terminal::Point, 4),
    ];
    let p = gesturec::parse_tokens(toks).unwrap();
    assert_eq!(p.body.len(), 1);
    let warn = gesturec::language::parser::parse(vec![
        tok(Terminal::Undo, 0),
        tok(Terminal::Point, 1),
        tok(Terminal::Point, 2),
    ]);
    assert!(warn.program.is_some());
    assert_eq!(warn.diagnostics.0[0].code, "W0001");
}
