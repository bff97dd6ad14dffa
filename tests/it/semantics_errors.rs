//! Every semantic error and warning path: its code, the text its primary span
//! covers, and the rendered diagnostic (golden files in tests/data/golden/semantics/,
//! bless with UPDATE_GOLDEN=1). Also the runtime errors of the simulator.

use gesturec::diagnostics::{render_all, Diagnostics, Source};
use gesturec::language::ast;
use gesturec::language::token::{Span, Terminal, Token};
use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;
use std::path::Path;

fn study() -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/study.json");
    Scene::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn golden(name: &str, src: &str, ds: &Diagnostics) {
    let text = render_all(
        ds,
        Source::Script {
            name: &format!("{name}.gest"),
            text: src,
        },
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("tests/data/golden/semantics/{name}.txt"));
    crate::golden::assert_golden(&path, &text);
}

fn covered(src: &str, span: Option<Span>) -> &str {
    match span {
        Some(Span::Script { start, end }) => &src[start..end],
        other => panic!("not a script span: {other:?}"),
    }
}

/// Compiling `src` on `scene` fails; the first error has `code` and its span covers `text`.
fn error(name: &str, scene: &Scene, src: &str, code: &str, text: &str) {
    let program =
        gesturec::parse_script(src).unwrap_or_else(|e| panic!("{name}: does not parse: {e}"));
    let ds = gesturec::compile(&program, scene).expect_err(name);
    let d = ds.iter().find(|d| d.is_error()).unwrap();
    assert_eq!(d.code, code, "{name}: {ds}");
    assert_eq!(covered(src, d.span()), text, "{name}");
    assert!(d.help.is_some(), "{name}: no help");
    golden(name, src, &ds);
}

/// Compiling succeeds with a warning `code` whose span covers `text`.
fn warning(name: &str, scene: &Scene, src: &str, code: &str, text: &str) {
    let program = gesturec::parse_script(src).unwrap();
    let (_, ws) = gesturec::compile(&program, scene).unwrap_or_else(|e| panic!("{name}: {e}"));
    let d = ws
        .iter()
        .find(|d| d.code == code)
        .unwrap_or_else(|| panic!("{name}: no {code} in {ws}"));
    assert_eq!(covered(src, d.span()), text, "{name}");
    golden(name, src, &ws);
}

/// Fails at run time with `code` whose span covers `text` (the IR is taken
/// even when the checker rejects the program for it: it must fail).
fn runtime(name: &str, scene: &Scene, src: &str, opts: &SimOptions, code: &str, text: &str) {
    let program = gesturec::parse_script(src).unwrap();
    let (ir, ds) = gesturec::semantics::check(&program, scene, &Default::default());
    let ir = ir.unwrap_or_else(|| panic!("{name}: {ds}"));
    let ds = simulate::run(&ir, scene, opts).expect_err(name);
    assert_eq!(ds.0[0].code, code, "{name}: {ds}");
    assert_eq!(covered(src, ds.0[0].span()), text, "{name}");
    golden(name, src, &ds);
}

#[test]
fn pointing_errors() {
    let s = study();
    error(
        "e0401_ray_misses",
        &s,
        "point (0.9, 0.9, 0.5) -> (0, 0, -1) point (0.5, 0.0)",
        "E0401",
        "point (0.9, 0.9, 0.5) -> (0, 0, -1)",
    );
    error(
        "e0402_unknown_id",
        &s,
        "point @cube_smal point (0.5, 0.0)",
        "E0402",
        "point @cube_smal",
    );
    error(
        "e0403_bare_pick",
        &s,
        "point point (0.5, 0.0)",
        "E0403",
        "point",
    );
    error(
        "e0403_bare_place",
        &s,
        "point @red\npoint",
        "E0403",
        "point",
    );
    error(
        "e0403_bare_palm",
        &s,
        "loop palm\n  point @red point (0.5, 0.0)\nend",
        "E0403",
        "palm",
    );
    error(
        "e0404_nothing_at_table_point",
        &s,
        "point (0.70, 0.50) point (0.5, 0.0)",
        "E0404",
        "point (0.70, 0.50)",
    );
    error(
        "e0405_target_never_reaches_table",
        &s,
        "point @red point (0.5, 0.0, 0.3) -> (0, 0.1, 1)",
        "E0405",
        "point (0.5, 0.0, 0.3) -> (0, 0.1, 1)",
    );
    error(
        "e0414_place_on_itself",
        &s,
        "point @red point @red",
        "E0414",
        "point @red",
    );
    let d = {
        let p = gesturec::parse_script("point @cube_smal point (0.5, 0.0)").unwrap();
        gesturec::compile(&p, &s).unwrap_err()
    };
    assert_eq!(d.0[0].help.as_deref(), Some("did you mean `@cube_small`?"));
    let d = {
        let p =
            gesturec::parse_script("point (0.9, 0.9, 0.5) -> (0, 0, -1) point (0.5, 0.0)").unwrap();
        gesturec::compile(&p, &s).unwrap_err()
    };
    // the closest object to the ray x = 0.9, y = 0.9 is blue (0.25, 0.36), 0.02 wide each side
    assert!(d.0[0].message.contains("`blue`"), "{}", d.0[0].message);
}

#[test]
fn reach_group_and_condition_errors() {
    let s = study();
    error(
        "e0406_place_out_of_reach",
        &s,
        "point @red point (1.2, 0.0)",
        "E0406",
        "point (1.2, 0.0)",
    );
    let far = Scene::from_json(
        r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.5},
        "objects":[{"id":"far","center":[0.7,0.0,0.02],"size":[0.04,0.04,0.04]}]}"#,
    )
    .unwrap();
    error(
        "e0406_pick_out_of_reach",
        &far,
        "point @far point (0.3, 0.0)",
        "E0406",
        "point @far",
    );
    error(
        "e0407_palm_far_from_groups",
        &s,
        "loop palm (0.80, 0.70)\n  point @red point (0.5, 0.0)\nend",
        "E0407",
        "palm (0.80, 0.70)",
    );
    let empty = Scene::from_json(r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.85},"objects":[]}"#).unwrap();
    error(
        "e0408_no_objects",
        &empty,
        "loop palm (0.4, 0.1)\n  point (0.4, 0.1) point (0.5, 0.0)\nend",
        "E0408",
        "palm (0.4, 0.1)",
    );
    error(
        "e0411_implausible_pinch",
        &s,
        "branch pinch 0.5\n  point @red point (0.5, 0.0)\nend",
        "E0411",
        "pinch 0.5",
    );
    error(
        "e0411_tiny_pinch",
        &s,
        "loop pinch 0.001\n  point @red point (0.5, 0.0)\nend",
        "E0411",
        "pinch 0.001",
    );
}

#[test]
fn errors_only_reachable_from_other_front_ends() {
    let s = study();
    // a pinch token whose width was not measured (NaN)
    let sp = |a, b| Span::Script { start: a, end: b };
    let toks = vec![
        Token::new(Terminal::Branch, sp(0, 6)),
        Token::new(Terminal::Pinch, sp(7, 12)),
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Object { id: "red".into() },
            },
            sp(13, 23),
        ),
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Table { x: 0.5, y: 0.0 },
            },
            sp(24, 40),
        ),
        Token::new(Terminal::End, sp(41, 44)),
    ];
    let p = gesturec::parse_tokens(toks).unwrap();
    let ds = gesturec::compile(&p, &s).unwrap_err();
    assert_eq!(ds.0[0].code, "E0410");
    assert_eq!(ds.0[0].span(), Some(sp(7, 12)));
    // a repeat count of 0 (the grammar cannot produce it; an AST built by a tool can)
    let mut p = gesturec::parse_script("loop point @red point (0.5, 0.0) end two yes").unwrap();
    if let ast::Stmt::Repeat(r) = &mut p.body[0] {
        r.count.digit = Some(0);
    }
    let ds = gesturec::compile(&p, &s).unwrap_err();
    assert_eq!(ds.0[0].code, "E0409");
    assert_eq!(ds.0[0].span(), Some(sp(37, 44)));
    // a ray with no direction (the lexer rejects it in scripts; a session can measure it)
    let toks = vec![
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Ray {
                    origin: [0.2, 0.3, 0.4],
                    direction: [0.0, 0.0, 0.0],
                },
            },
            sp(0, 9),
        ),
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Table { x: 0.5, y: 0.0 },
            },
            sp(10, 20),
        ),
    ];
    let ds = gesturec::compile(&gesturec::parse_tokens(toks).unwrap(), &s).unwrap_err();
    assert_eq!(ds.0[0].code, "E0412");
    assert_eq!(ds.0[0].span(), Some(sp(0, 9)));
    // session spans are kept
    let ses = Span::Session {
        frame_start: 10,
        frame_end: 30,
        t_start: 0.33,
        t_end: 1.0,
    };
    let toks = vec![
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Object { id: "nope".into() },
            },
            ses,
        ),
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Table { x: 0.5, y: 0.0 },
            },
            ses,
        ),
    ];
    let ds = gesturec::compile(&gesturec::parse_tokens(toks).unwrap(), &s).unwrap_err();
    assert_eq!(ds.0[0].span(), Some(ses));
    let text = render_all(&ds, Source::Session { name: "s.jsonl" });
    assert!(text.contains("frames 10-30"), "{text}");
}

#[test]
fn all_errors_are_reported_not_just_the_first() {
    let src = "point @nope point (0.5, 0.0)\npoint @red point (1.5, 0.0)";
    let ds = gesturec::compile(&gesturec::parse_script(src).unwrap(), &study()).unwrap_err();
    let codes: Vec<&str> = ds.iter().map(|d| d.code).collect();
    assert_eq!(codes, ["E0402", "E0406"]);
}

#[test]
fn warnings() {
    let s = study();
    // 1 cm beside red's edge (red spans x 0.18..0.22)
    warning(
        "w0401_near_miss",
        &s,
        "point (0.23, 0.30, 0.4) -> (0, 0, -1) point (0.5, 0.0)",
        "W0401",
        "point (0.23, 0.30, 0.4) -> (0, 0, -1)",
    );
    warning(
        "w0402_while_cannot_change",
        &s,
        "loop yes\n  point (0.20, 0.30) point (0.20, 0.30)\nend",
        "W0402",
        "loop",
    );
    warning(
        "w0402_while_width_of_element",
        &s,
        "loop palm (0.25, 0.32)\n  loop pinch 0.04\n    point @cube_small point (0.40, 0.10)\n  end\nend",
        "W0402",
        "loop",
    );
    warning(
        "w0403_pick_under_a_pile",
        &s,
        "point @plate_1 point (0.6, 0.2)",
        "W0403",
        "point @plate_1",
    );
    warning(
        "w0404_contradiction",
        &s,
        "branch yes no\n  point @red point (0.6, 0.2)\nend",
        "W0404",
        "yes",
    );
    // a while loop that moves its subject away gets no warning
    let p = gesturec::parse_script("loop yes point (0.55, -0.15) point (0.6, 0.2) end").unwrap();
    assert!(gesturec::compile(&p, &s).unwrap().1.is_empty());
}

#[test]
fn runtime_errors() {
    let s = study();
    let d = SimOptions::default();
    runtime(
        "e0501_nothing_left",
        &s,
        "point @red point (0.6, 0.3)\npoint @red point (0.6, 0.2)",
        &d,
        "E0501",
        "point @red",
    );
    runtime(
        "e0502_while_guard",
        &s,
        "loop yes\n  point (0.20, 0.30) point (0.20, 0.30)\nend",
        &d,
        "E0502",
        "loop yes\n  point (0.20, 0.30) point (0.20, 0.30)\nend",
    );
    let two = SimOptions {
        max_iterations: 2,
        ..SimOptions::default()
    };
    runtime(
        "e0502_unstack_guard_2",
        &s,
        "loop yes\n  point (0.55, -0.15) point (0.6, 0.2)\nend",
        &two,
        "E0502",
        "loop yes\n  point (0.55, -0.15) point (0.6, 0.2)\nend",
    );
    runtime(
        "e0503_covered",
        &s,
        "loop palm (0.25, 0.32)\n  point @red point @green\nend",
        &d,
        "E0503",
        "point @red",
    );
    let low = Scene::from_json(r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.5},
        "objects":[{"id":"a","center":[0.3,0.1,0.05],"size":[0.1,0.1,0.1]},{"id":"b","center":[0.3,-0.1,0.05],"size":[0.1,0.1,0.1]}]}"#).unwrap();
    runtime(
        "e0504_stack_out_of_reach",
        &low,
        "point @a point (0.49, 0.0)\npoint @b point (0.49, 0.0)",
        &d,
        "E0504",
        "point (0.49, 0.0)",
    );
    // the group's first element is red: "put the element on red" puts red on itself
    runtime(
        "e0508_place_on_itself",
        &s,
        "loop palm (0.25, 0.32)\n  point @blue point @red\nend",
        &d,
        "E0508",
        "point @red",
    );
    // The checker walks the same programs over the world as they leave it: each
    // of these must fail, so it rejects them with its own codes.
    error(
        "e0404_taken_by_an_earlier_step",
        &s,
        "point @red point (0.6, 0.3)\npoint @red point (0.6, 0.2)",
        "E0404",
        "point @red",
    );
    error(
        "e0415_covered_at_its_step",
        &s,
        "loop palm (0.25, 0.32)\n  point @red point @green\nend",
        "E0415",
        "point @red",
    );
    error(
        "e0406_stack_grows_out_of_reach",
        &low,
        "point @a point (0.49, 0.0)\npoint @b point (0.49, 0.0)",
        "E0406",
        "point (0.49, 0.0)",
    );
    error(
        "e0414_element_placed_on_itself",
        &s,
        "loop palm (0.25, 0.32)\n  point @blue point @red\nend",
        "E0414",
        "point @red",
    );
    // the while loops reach the guard: not a pick or place failure, they compile
    assert!(gesturec::compile(
        &gesturec::parse_script("loop yes\n  point (0.20, 0.30) point (0.20, 0.30)\nend").unwrap(),
        &s
    )
    .is_ok());
}
