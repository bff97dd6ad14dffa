//! Property tests: any token stream that parses compiles and simulates without
//! panicking, whatever its payloads (NaN, infinities, rays pointing anywhere),
//! and every compiled program's IR validates and reads back the same.

use gesturec::language::token::{Deixis, Payload, Span, Terminal, Token};
use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;
use proptest::prelude::*;
use std::path::Path;

fn study() -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/study.json");
    Scene::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1.0..1.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(0.0),
    ]
}

const IDS: &[&str] = &[
    "red",
    "blue",
    "green",
    "cube_small",
    "cube_mid",
    "block_large",
    "plate_1",
    "plate_3",
    "box",
    "tray",
    "nope",
];

fn deixis() -> impl Strategy<Value = Payload> {
    prop_oneof![
        1 => Just(Payload::None),
        3 => (0..IDS.len()).prop_map(|i| Payload::Deixis { deixis: Deixis::Object { id: IDS[i].into() } }),
        3 => (0.0..0.7f64, -0.6..0.5f64).prop_map(|(x, y)| Payload::Deixis { deixis: Deixis::Table { x, y } }),
        3 => ((num(), num(), 0.0..1.0f64).prop_map(|(a, b, c)| [a, b, c]), [num(), num(), num()])
            .prop_map(|(o, d)| Payload::Deixis { deixis: Deixis::Ray { origin: o, direction: d } }),
    ]
}

fn token() -> impl Strategy<Value = Token> {
    let t = |x| Just(Token::new(x, Span::default()));
    prop_oneof![
        6 => deixis().prop_map(|p| Token::with_payload(Terminal::Point, p, Span::default())),
        2 => deixis().prop_map(|p| Token::with_payload(Terminal::Palm, p, Span::default())),
        1 => t(Terminal::Two),
        1 => t(Terminal::Three),
        1 => t(Terminal::Ten),
        2 => t(Terminal::Yes),
        1 => t(Terminal::No),
        2 => prop_oneof![Just(0.04), Just(f64::NAN), 0.0..0.2f64]
            .prop_map(|w| Token::with_payload(Terminal::Pinch, Payload::Width { metres: w }, Span::default())),
        2 => t(Terminal::Branch),
        2 => t(Terminal::Loop),
        3 => t(Terminal::End),
    ]
}

fn tok(t: Terminal) -> Token {
    Token::new(t, Span::default())
}

fn cond() -> impl Strategy<Value = Token> {
    prop_oneof![
        2 => Just(tok(Terminal::Yes)),
        1 => Just(tok(Terminal::No)),
        2 => prop_oneof![Just(0.04), Just(0.07), Just(f64::NAN), 0.0..0.2f64]
            .prop_map(|w| Token::with_payload(Terminal::Pinch, Payload::Width { metres: w }, Span::default())),
    ]
}

fn point() -> impl Strategy<Value = Token> {
    deixis().prop_map(|p| Token::with_payload(Terminal::Point, p, Span::default()))
}

/// Token streams that follow the grammar (so most parse), with random payloads.
fn program() -> impl Strategy<Value = Vec<Token>> {
    let mv = (point(), point()).prop_map(|(a, b)| vec![a, b]);
    let stmt = mv.prop_recursive(3, 24, 3, |inner| {
        let body = proptest::collection::vec(inner, 1..3).prop_map(|v| v.concat());
        prop_oneof![
            (deixis(), body.clone()).prop_map(|(p, b)| {
                let mut v = vec![
                    tok(Terminal::Loop),
                    Token::with_payload(Terminal::Palm, p, Span::default()),
                ];
                v.extend(b);
                v.push(tok(Terminal::End));
                v
            }),
            (proptest::collection::vec(cond(), 1..3), body.clone()).prop_map(|(c, b)| {
                let mut v = vec![tok(Terminal::Loop)];
                v.extend(c);
                v.extend(b);
                v.push(tok(Terminal::End));
                v
            }),
            (
                body.clone(),
                prop_oneof![
                    Just(Terminal::Two),
                    Just(Terminal::Three),
                    Just(Terminal::Palm)
                ]
            )
                .prop_map(|(b, d)| {
                    let mut v = vec![tok(Terminal::Loop)];
                    v.extend(b);
                    v.extend([tok(Terminal::End), tok(d), tok(Terminal::Yes)]);
                    v
                }),
            (proptest::collection::vec(cond(), 0..3), body).prop_map(|(c, b)| {
                let mut v = vec![tok(Terminal::Branch)];
                v.extend(c);
                v.extend(b);
                v.push(tok(Terminal::End));
                v
            }),
        ]
    });
    prop_oneof![
        4 => proptest::collection::vec(stmt, 0..4).prop_map(|v| v.concat()),
        1 => proptest::collection::vec(token(), 0..16),
    ]
}

#[test]
fn never_panics() {
    use std::cell::Cell;
    let (parsed, compiled, ran) = (Cell::new(0u32), Cell::new(0u32), Cell::new(0u32));
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 120,
        ..ProptestConfig::default()
    });
    let scene = study();
    runner
        .run(&program(), |tokens| {
            let Ok(program) = gesturec::parse_tokens(tokens) else {
                return Ok(());
            };
            parsed.set(parsed.get() + 1);
            let Ok((ir, _)) = gesturec::compile(&program, &scene) else {
                return Ok(());
            };
            compiled.set(compiled.get() + 1);
            let back = gesturec::ir::Program::from_json(&ir.to_json()).unwrap();
            prop_assert_eq!(&back, &ir);
            let _ = gesturec::emit::bt::emit(&ir, &Default::default());
            let _ = gesturec::emit::listing::emit(&ir);
            let opts = SimOptions {
                max_iterations: 20,
                max_moves: 2_000,
                ..SimOptions::default()
            };
            if let Ok(out) = simulate::run(&ir, &scene, &opts) {
                ran.set(ran.get() + 1);
                // the final scene is a valid scene with the same objects
                let again = Scene::from_json(&out.final_scene.to_json()).unwrap();
                prop_assert_eq!(again.objects.len(), scene.objects.len());
            }
            Ok(())
        })
        .unwrap();
    // the generator must reach every stage often enough to mean something
    eprintln!(
        "parsed {}, compiled {}, ran {}",
        parsed.get(),
        compiled.get(),
        ran.get()
    );
    assert!(
        parsed.get() >= 60 && compiled.get() >= 12 && ran.get() >= 6,
        "parsed {}, compiled {}, ran {}",
        parsed.get(),
        compiled.get(),
        ran.get()
    );
}
