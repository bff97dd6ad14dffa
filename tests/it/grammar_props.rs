//! Property tests for the language: random ASTs print as `.gest` and parse
//! back to the same AST; arbitrary text and token sequences never panic;
//! very deep nesting is rejected with a diagnostic, not a stack overflow.

use gesturec::language::ast::{
    Arm, Cond, CondKind, Count, Deictic, ForEach, IfChain, Move, Program, Repeat, Stmt, While,
};
use gesturec::language::token::{Deixis, Span, Terminal, Token};
use proptest::prelude::*;

fn coord() -> impl Strategy<Value = f64> {
    // Values with a short decimal form, like what people type, plus arbitrary finite floats.
    prop_oneof![
        (-2000i32..2000).prop_map(|v| f64::from(v) / 1000.0),
        -10.0f64..10.0
    ]
}

fn deixis() -> impl Strategy<Value = Deixis> {
    prop_oneof![
        "[a-z][a-z0-9_]{0,6}".prop_map(|id| Deixis::Object { id }),
        (coord(), coord()).prop_map(|(x, y)| Deixis::Table { x, y }),
        (coord(), coord(), coord(), coord(), coord(), 0.1f64..1.0).prop_map(
            |(a, b, c, d, e, f)| Deixis::Ray {
                origin: [a, b, c],
                direction: [d, e, -f],
            }
        ),
    ]
}

fn deictic(allow_table_ray: bool) -> impl Strategy<Value = Deictic> {
    let d = if allow_table_ray {
        deixis().boxed()
    } else {
        prop_oneof![
            "[a-z][a-z0-9_]{0,6}".prop_map(|id| Deixis::Object { id }),
            (coord(), coord()).prop_map(|(x, y)| Deixis::Table { x, y })
        ]
        .boxed()
    };
    proptest::option::weighted(0.9, d).prop_map(|deixis| Deictic {
        deixis,
        span: Span::default(),
    })
}

fn cond() -> impl Strategy<Value = Cond> {
    prop_oneof![
        Just(CondKind::Present),
        Just(CondKind::Absent),
        (1u32..200).prop_map(|w| CondKind::Width {
            metres: f64::from(w) / 1000.0
        }),
    ]
    .prop_map(|kind| Cond {
        kind,
        span: Span::default(),
    })
}

fn count() -> impl Strategy<Value = Count> {
    (0u32..6, proptest::option::of(1u8..=5))
        .prop_filter("a count needs a ten or a digit", |(t, d)| {
            *t > 0 || d.is_some()
        })
        .prop_map(|(tens, digit)| Count {
            tens,
            digit,
            span: Span::default(),
        })
}

fn mv() -> impl Strategy<Value = Stmt> {
    (deictic(true), deictic(true)).prop_map(|(pick, place)| {
        Stmt::Move(Move {
            pick,
            place,
            span: Span::default(),
        })
    })
}

fn stmt() -> impl Strategy<Value = Stmt> {
    mv().prop_recursive(5, 48, 4, |inner| {
        let body = proptest::collection::vec(inner, 1..4);
        prop_oneof![
            (deictic(false), body.clone()).prop_map(|(group, body)| Stmt::ForEach(ForEach {
                group,
                body,
                opener: Span::default(),
                span: Span::default()
            })),
            (proptest::collection::vec(cond(), 1..3), body.clone()).prop_map(|(conds, body)| {
                Stmt::While(While {
                    conds,
                    body,
                    opener: Span::default(),
                    span: Span::default(),
                })
            }),
            (body.clone(), count()).prop_map(|(body, count)| Stmt::Repeat(Repeat {
                body,
                count,
                opener: Span::default(),
                span: Span::default()
            })),
            (
                proptest::collection::vec(
                    (proptest::collection::vec(cond(), 1..3), body.clone()),
                    1..3
                ),
                proptest::option::of(body)
            )
                .prop_map(|(arms, els)| {
                    let mut arms: Vec<Arm> = arms
                        .into_iter()
                        .map(|(conds, body)| Arm {
                            conds,
                            body,
                            opener: Span::default(),
                            span: Span::default(),
                        })
                        .collect();
                    if let Some(body) = els {
                        arms.push(Arm {
                            conds: vec![],
                            body,
                            opener: Span::default(),
                            span: Span::default(),
                        });
                    }
                    Stmt::If(IfChain {
                        arms,
                        span: Span::default(),
                    })
                }),
        ]
    })
}

/// Programs whose `.gest` form is unambiguous: two if-chains are never adjacent
/// unless the first ends with an else (adjacent branches always form one chain).
fn program() -> impl Strategy<Value = Program> {
    proptest::collection::vec(stmt(), 0..5).prop_map(|body| Program {
        body: normalise(body),
    })
}

fn normalise(body: Vec<Stmt>) -> Vec<Stmt> {
    let mut out: Vec<Stmt> = Vec::new();
    for s in body {
        let s = match s {
            Stmt::ForEach(mut f) => {
                f.body = normalise(f.body);
                Stmt::ForEach(f)
            }
            Stmt::While(mut w) => {
                w.body = normalise(w.body);
                Stmt::While(w)
            }
            Stmt::Repeat(mut r) => {
                r.body = normalise(r.body);
                Stmt::Repeat(r)
            }
            Stmt::If(mut c) => {
                for a in &mut c.arms {
                    a.body = normalise(std::mem::take(&mut a.body));
                }
                Stmt::If(c)
            }
            m => m,
        };
        if let (Some(Stmt::If(prev)), Stmt::If(_)) = (out.last(), &s) {
            if prev.arms.last().is_some_and(|a| !a.conds.is_empty()) {
                // Separate the chains with a move so they stay two chains.
                out.push(Stmt::Move(Move {
                    pick: Deictic {
                        deixis: Some(Deixis::Object { id: "sep".into() }),
                        span: Span::default(),
                    },
                    place: Deictic {
                        deixis: Some(Deixis::Object { id: "sep".into() }),
                        span: Span::default(),
                    },
                    span: Span::default(),
                }));
            }
        }
        out.push(s);
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn printed_programs_parse_back_to_the_same_ast(p in program()) {
        let text = p.to_gest();
        let back = gesturec::parse_script(&text).map_err(|d| TestCaseError::fail(format!("{d}\n{text}")))?;
        prop_assert_eq!(back.pretty(), p.pretty());
        // Spans aside, the trees are equal: compare the JSON without spans.
        prop_assert_eq!(strip(serde_json::to_value(&back).unwrap()), strip(serde_json::to_value(&p).unwrap()));
    }

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
        let _ = gesturec::parse_script(&s);
    }

    #[test]
    fn arbitrary_token_sequences_never_panic(ts in proptest::collection::vec(0usize..13, 0..200)) {
        let toks = ts.into_iter().map(|i| Token::new(Terminal::ALL[i], Span::default()));
        let _ = gesturec::parse_tokens(toks);
    }
}

fn strip(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(
            m.into_iter()
                .filter(|(k, _)| k != "span" && k != "opener")
                .map(|(k, v)| (k, strip(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(strip).collect()),
        x => x,
    }
}

#[test]
fn ten_thousand_deep_nesting_is_rejected_not_overflowed() {
    let n = 10_000;
    let mut s = String::new();
    for _ in 0..n {
        s.push_str("loop yes ");
    }
    s.push_str("point @a point @b ");
    for _ in 0..n {
        s.push_str("end ");
    }
    let err = gesturec::parse_script(&s).unwrap_err();
    assert_eq!(err.0[0].code, "E0104");
    // The same depth of repeat loops and branches, and unclosed openers.
    let t: String = "branch no ".repeat(n) + "point @a point @b";
    assert_eq!(gesturec::parse_script(&t).unwrap_err().0[0].code, "E0104");
}

#[test]
fn the_deepest_allowed_nesting_parses_prints_and_drops() {
    let n = gesturec::language::parser::MAX_DEPTH;
    let s = "loop no ".repeat(n) + "point @a point @b " + &"end ".repeat(n);
    let p = gesturec::parse_script(&s).expect("MAX_DEPTH is allowed");
    let again = gesturec::parse_script(&p.to_gest()).unwrap();
    assert_eq!(again.pretty(), p.pretty());
    drop(p);
}

#[test]
fn a_hundred_thousand_flat_tokens_parse() {
    let s = "point @a point (0.5, 0.2) ".repeat(50_000);
    let p = gesturec::parse_script(&s).unwrap();
    assert_eq!(p.body.len(), 50_000);
}
