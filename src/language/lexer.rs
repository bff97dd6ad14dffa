//! The `.gest` lexer: script text to gesture tokens.
//!
//! Takes: the text of a `.gest` script (see `docs/language.md`).
//! Gives: a `Vec<Token>` with byte spans (a keyword and its payload make one
//! token), or every lexical error found, each located with a code and a hint.
//! Must never: apply UNDO or check structure (that is `parser`), or panic on
//! any input.

use crate::diagnostics::{CappedSink, Diagnostic, Diagnostics};
use crate::language::token::{Deixis, Payload, Span, Terminal, Token};
use logos::Logos;

#[derive(Logos, Debug, PartialEq, Clone, Copy)]
#[logos(skip r"[ \t\r\n\f\u{FEFF}]+")]
#[logos(skip r"#[^\n]*")]
enum Lex {
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Word,
    #[regex(r"@[A-Za-z0-9_][A-Za-z0-9_.\-]*")]
    ObjRef,
    #[regex(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")]
    Number,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token(",")]
    Comma,
    #[token("->")]
    Arrow,
}

struct Raw<'s> {
    kind: Result<Lex, ()>,
    text: &'s str,
    start: usize,
    end: usize,
}

fn span(start: usize, end: usize) -> Span {
    Span::Script { start, end }
}

const KEYWORDS: [&str; 18] = [
    "point",
    "two",
    "three",
    "four",
    "palm",
    "ten",
    "yes",
    "no",
    "pinch",
    "branch",
    "loop",
    "end",
    "undo",
    "thumb_up",
    "thumb_down",
    "ok",
    "ily",
    "fist",
];

fn suggest(word: &str) -> String {
    let lower = word.to_ascii_lowercase();
    if Terminal::from_keyword(&lower).is_some() {
        return format!("gesture words are lower case: write `{lower}`");
    }
    let best = KEYWORDS
        .iter()
        .filter_map(|k| crate::util::edit_distance_within(&lower, k, 2).map(|d| (d, *k)))
        .min();
    match best {
        Some((_, k)) => format!("did you mean `{k}`?"),
        _ => format!("gesture words are: {}", KEYWORDS.join(", ")),
    }
}

/// Lexes a `.gest` script into tokens.
///
/// ```
/// use gesturec::language::token::{Terminal, Payload, Deixis};
/// let toks = gesturec::language::lexer::lex("point @box  pinch 0.04 # comment\nfist")?;
/// assert_eq!(toks.len(), 3);
/// assert_eq!(toks[0].payload, Payload::Deixis { deixis: Deixis::Object { id: "box".into() } });
/// assert_eq!(toks[1].payload, Payload::Width { metres: 0.04 });
/// assert_eq!(toks[2].terminal, Terminal::End);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn lex(src: &str) -> Result<Vec<Token>, Diagnostics> {
    let raws: Vec<Raw> = Lex::lexer(src)
        .spanned()
        .map(|(kind, r)| Raw {
            kind,
            text: &src[r.clone()],
            start: r.start,
            end: r.end,
        })
        .collect();
    let mut out = Vec::with_capacity(raws.len());
    // At most MAX_PER_CODE diagnostics per code are kept (the rest counted).
    let mut errs = CappedSink::default();
    let mut i = 0;
    while i < raws.len() {
        let r = &raws[i];
        match r.kind {
            Err(()) => {
                errs.push_with("E0001", || {
                    Diagnostic::error(
                        "E0001",
                        format!("unexpected character `{}`", r.text.escape_debug()),
                        span(r.start, r.end),
                        "not part of any gesture word",
                    )
                    .with_help("a script is gesture words (point, loop, end, ...), payloads such as @box, (0.4, 0.1), 0.04, and # comments")
                });
                i += 1;
            }
            Ok(Lex::Word) => {
                let Some(term) = Terminal::from_keyword(r.text) else {
                    errs.push_with("E0002", || {
                        Diagnostic::error(
                            "E0002",
                            format!("unknown gesture word `{}`", r.text),
                            span(r.start, r.end),
                            "not a gesture",
                        )
                        .with_help(suggest(r.text))
                    });
                    i = skip_payload(&raws, i + 1);
                    continue;
                };
                i += 1;
                let (payload, end, next) = match lex_payload(term, &raws, i, r.end) {
                    Ok(v) => v,
                    Err(d) => {
                        errs.push(d);
                        i = skip_payload(&raws, i);
                        continue;
                    }
                };
                out.push(Token::with_payload(term, payload, span(r.start, end)));
                i = next;
            }
            Ok(_) => {
                errs.push_with("E0003", || {
                    Diagnostic::error(
                        "E0003",
                        format!("`{}` does not follow a gesture that takes a payload", r.text),
                        span(r.start, r.end),
                        "stray payload",
                    )
                    .with_help("payloads follow `point` (@ID, (x, y), or (x, y, z) -> (dx, dy, dz)), `palm` (@ID or (x, y)) and `pinch` (a width in metres)")
                });
                i = skip_payload(&raws, i + 1);
            }
        }
    }
    if errs.is_empty() {
        Ok(out)
    } else {
        Err(errs.finish())
    }
}

/// Skips the rest of a malformed or stray payload: up to the next word
/// (so one mistake gives one diagnostic, not one per number).
fn skip_payload(raws: &[Raw], mut i: usize) -> usize {
    while i < raws.len() && !matches!(raws[i].kind, Ok(Lex::Word)) {
        i += 1;
    }
    i
}

/// Parses the payload after keyword `term`, starting at raw index `i`.
/// Returns the payload, the end byte of the token, and the next raw index.
fn lex_payload(
    term: Terminal,
    raws: &[Raw],
    i: usize,
    kw_end: usize,
) -> Result<(Payload, usize, usize), Diagnostic> {
    let next = raws.get(i);
    match term {
        Terminal::Point | Terminal::Palm => match next.map(|r| r.kind) {
            Some(Ok(Lex::ObjRef)) => {
                let r = &raws[i];
                let id = r.text[1..].to_string();
                Ok((
                    Payload::Deixis {
                        deixis: Deixis::Object { id },
                    },
                    r.end,
                    i + 1,
                ))
            }
            Some(Ok(Lex::LParen)) => {
                let (nums, end, j) = tuple(raws, i)?;
                match nums.len() {
                    2 => Ok((
                        Payload::Deixis {
                            deixis: Deixis::Table {
                                x: nums[0],
                                y: nums[1],
                            },
                        },
                        end,
                        j,
                    )),
                    3 if term == Terminal::Point => {
                        if !matches!(raws.get(j).map(|r| r.kind), Some(Ok(Lex::Arrow))) {
                            return Err(Diagnostic::error(
                                "E0004",
                                "a 3-D point needs a direction",
                                span(raws[i].start, end),
                                "origin of a ray without a direction",
                            )
                            .with_help("write a raw ray as `point (x, y, z) -> (dx, dy, dz)`, or a table point as `point (x, y)`"));
                        }
                        let (dir, end2, k) = tuple(raws, j + 1)?;
                        if dir.len() != 3 {
                            return Err(Diagnostic::error(
                                "E0004",
                                format!("a ray direction has 3 numbers, found {}", dir.len()),
                                span(raws[j + 1].start, end2),
                                "direction",
                            )
                            .with_help("write `(dx, dy, dz)`"));
                        }
                        if dir.iter().all(|v| *v == 0.0) {
                            return Err(Diagnostic::error(
                                "E0004",
                                "a ray direction must not be zero",
                                span(raws[j + 1].start, end2),
                                "zero direction",
                            )
                            .with_help("give the direction the finger points in, e.g. (0, 0, -1) for straight down"));
                        }
                        Ok((
                            Payload::Deixis {
                                deixis: Deixis::Ray {
                                    origin: [nums[0], nums[1], nums[2]],
                                    direction: [dir[0], dir[1], dir[2]],
                                },
                            },
                            end2,
                            k,
                        ))
                    }
                    n => Err(Diagnostic::error(
                        "E0004",
                        format!(
                            "`{}` takes a table point (x, y){}, found {n} number{}",
                            term.keyword(),
                            if term == Terminal::Point {
                                " or a ray (x, y, z) -> (dx, dy, dz)"
                            } else {
                                ""
                            },
                            if n == 1 { "" } else { "s" }
                        ),
                        span(raws[i].start, end),
                        "malformed payload",
                    )
                    .with_help("a table point is written `(0.40, 0.10)` in metres")),
                }
            }
            Some(Ok(Lex::Number)) => Err(Diagnostic::error(
                "E0004",
                format!(
                    "`{}` takes a point in parentheses, not a bare number",
                    term.keyword()
                ),
                span(raws[i].start, raws[i].end),
                "bare number",
            )
            .with_help("write `(x, y)` in metres, or `@ID` for a scene object")),
            _ => Ok((Payload::None, kw_end, i)),
        },
        Terminal::Pinch => match next {
            Some(r) if r.kind == Ok(Lex::Number) => {
                let w = number(r)?;
                Ok((Payload::Width { metres: w }, r.end, i + 1))
            }
            _ => Err(Diagnostic::error(
                "E0005",
                "`pinch` needs a width in metres",
                span(raws[i.saturating_sub(1)].start, kw_end),
                "no width given",
            )
            .with_help("write the opening between thumb and index, e.g. `pinch 0.04` for 4 cm")),
        },
        _ => match next.map(|r| r.kind) {
            Some(Ok(Lex::ObjRef | Lex::LParen | Lex::Number | Lex::Arrow)) => {
                let r = &raws[i];
                Err(Diagnostic::error(
                    "E0003",
                    format!("`{}` takes no payload", term.keyword()),
                    span(r.start, r.end),
                    "unexpected payload",
                )
                .with_help("only `point`, `palm` and `pinch` carry payloads; remove it or put the right gesture before it"))
            }
            _ => Ok((Payload::None, kw_end, i)),
        },
    }
}

fn number(r: &Raw) -> Result<f64, Diagnostic> {
    match r.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(Diagnostic::error(
            "E0004",
            format!("`{}` is not a finite number", r.text),
            span(r.start, r.end),
            "bad number",
        )
        .with_help("numbers are metres, such as 0.04 or -1.5e-2")),
    }
}

/// Parses `( num , num [, num] )` starting at the `(` at index `i`.
fn tuple(raws: &[Raw], i: usize) -> Result<(Vec<f64>, usize, usize), Diagnostic> {
    let open = match raws.get(i) {
        Some(r) if r.kind == Ok(Lex::LParen) => r,
        Some(r) => {
            return Err(
                Diagnostic::error("E0004", "expected `(`", span(r.start, r.end), "here")
                    .with_help("write `(dx, dy, dz)`"),
            )
        }
        None => {
            let end = raws.last().map_or(0, |r| r.end);
            return Err(Diagnostic::error(
                "E0004",
                "the script ends where `(` was expected",
                span(end, end),
                "here",
            )
            .with_help("write `(dx, dy, dz)`"));
        }
    };
    let mut nums = Vec::new();
    let mut j = i + 1;
    loop {
        match raws.get(j) {
            Some(r) if r.kind == Ok(Lex::Number) => {
                nums.push(number(r)?);
                j += 1;
            }
            Some(r) => {
                return Err(Diagnostic::error(
                    "E0004",
                    format!("expected a number, found `{}`", r.text),
                    span(r.start, r.end),
                    "expected a number",
                )
                .with_label(span(open.start, open.end), "in this point")
                .with_help("points are written `(x, y)` or `(x, y, z)` with numbers in metres"))
            }
            None => {
                return Err(Diagnostic::error(
                    "E0004",
                    "unclosed `(`: the script ends inside a point",
                    span(open.start, open.end),
                    "opened here",
                )
                .with_help("close the point with `)`"))
            }
        }
        match raws.get(j) {
            Some(r) if r.kind == Ok(Lex::Comma) => j += 1,
            Some(r) if r.kind == Ok(Lex::RParen) => return Ok((nums, r.end, j + 1)),
            Some(r) => {
                return Err(Diagnostic::error(
                    "E0004",
                    format!("expected `,` or `)`, found `{}`", r.text),
                    span(r.start, r.end),
                    "here",
                )
                .with_label(span(open.start, open.end), "in this point")
                .with_help("separate coordinates with commas and close with `)`"))
            }
            None => {
                return Err(Diagnostic::error(
                    "E0004",
                    "unclosed `(`: the script ends inside a point",
                    span(open.start, open.end),
                    "opened here",
                )
                .with_help("close the point with `)`"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_is_blank_and_spans_stay_byte_offsets() {
        let toks = lex("\u{FEFF}point @a\nfist").expect("a leading BOM lexes");
        assert_eq!(toks.len(), 2);
        assert_eq!(toks[0].terminal, Terminal::Point);
        // The span is into the text as given (the mark is 3 bytes).
        assert_eq!(toks[0].span, span(3, 11));
    }

    #[test]
    fn past_the_cap_errors_are_counted_not_built() {
        let text = "frobnicate ".repeat(5_000) + &"y".repeat(100_000);
        let ds = lex(&text).unwrap_err();
        let e0002 = ds.iter().filter(|d| d.code == "E0002").count();
        assert_eq!(e0002, crate::diagnostics::MAX_PER_CODE);
        assert!(ds
            .iter()
            .any(|d| d.code == "W0900" && d.message.contains("5001 in all")));
    }
}
