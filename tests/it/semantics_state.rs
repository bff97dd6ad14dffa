//! The state walk (docs/semantics.md, "The world as the program leaves it"):
//! natural programs that point where an object *will* be now compile and
//! simulate to the right final scene; must-fail checks are errors and may-fail
//! ones W0406; the listing names the object actually taken. Golden reports
//! (script, diagnostics, listing, final positions) in tests/data/golden/state/,
//! bless with UPDATE_GOLDEN=1. And the property: on random programs over random
//! scenes the checker accepts exactly when the simulator runs the program on
//! that scene without a pick or place error, or it warns.

use gesturec::diagnostics::{render_all, Diagnostics, Source};
use gesturec::emit::listing;
use gesturec::simulate::{self, SimOptions};
use gesturec::world::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

fn study() -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/study.json");
    Scene::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn render(name: &str, src: &str, ds: &Diagnostics) -> String {
    if ds.is_empty() {
        return "(none)\n".into();
    }
    render_all(
        ds,
        Source::Script {
            name: &format!("{name}.gest"),
            text: src,
        },
    )
}

/// Where every object that moved ends up.
fn moved(before: &Scene, after: &Scene) -> String {
    let mut out = String::new();
    for (a, b) in before.objects.iter().zip(&after.objects) {
        if a.center != b.center {
            let _ = writeln!(
                out,
                "{} ({:.3}, {:.3}, {:.3}) -> ({:.3}, {:.3}, {:.3})",
                a.id, a.center[0], a.center[1], a.center[2], b.center[0], b.center[1], b.center[2]
            );
        }
    }
    if out.is_empty() {
        out.push_str("(nothing moved)\n");
    }
    out
}

fn golden(name: &str, text: &str) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/golden/state/{name}.txt"));
    crate::golden::assert_golden(&path, text);
}

/// Compiles (it must), simulates on the same scene, writes the golden report;
/// returns the final scene and the warnings' codes.
fn accepted(name: &str, scene: &Scene, src: &str) -> (Scene, Vec<&'static str>) {
    let program = gesturec::parse_script(src).unwrap();
    let (mut ir, ws) = gesturec::compile(&program, scene)
        .unwrap_or_else(|e| panic!("{name}: {}", render(name, src, &e)));
    ir.annotate_lines(src);
    let out = simulate::run(&ir, scene, &SimOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {}", render(name, src, &e)));
    let text = format!(
        "# script\n{src}\n# diagnostics\n{}# listing\n{}# simulated: {} moves\n{}",
        render(name, src, &ws),
        listing::emit(&ir),
        out.trace.len(),
        moved(scene, &out.final_scene)
    );
    golden(name, &text);
    (out.final_scene, ws.iter().map(|d| d.code).collect())
}

/// Compiling fails; the first error has `code` and its span covers `text`.
fn rejected(name: &str, scene: &Scene, src: &str, code: &str, text: &str) {
    let program = gesturec::parse_script(src).unwrap();
    let ds = gesturec::compile(&program, scene).expect_err(name);
    let d = ds.iter().find(|d| d.is_error()).unwrap();
    assert_eq!(d.code, code, "{name}: {ds}");
    match d.span() {
        Some(gesturec::language::token::Span::Script { start, end }) => {
            assert_eq!(&src[start..end], text, "{name}")
        }
        other => panic!("{other:?}"),
    }
    golden(
        name,
        &format!("# script\n{src}\n# diagnostics\n{}", render(name, src, &ds)),
    );
}

fn at(s: &Scene, id: &str) -> [f64; 3] {
    s.object(id).unwrap().center
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
}

#[test]
fn natural_programs_compile_and_end_in_the_right_scene() {
    let s = study();
    // Move red to a free spot, then take it from there onto the tray (top z 0.01): z 0.03.
    let (end, ws) = accepted(
        "move_then_take_from_there",
        &s,
        "point @red point (0.30, 0.45)\npoint (0.30, 0.45) point @tray",
    );
    assert!(ws.is_empty(), "{ws:?}");
    assert!(
        near(at(&end, "red"), [0.05, -0.55, 0.03]),
        "{:?}",
        at(&end, "red")
    );
    // The same with a pointing ray at the spot where red will be (it meets the table there).
    let (end, ws) = accepted(
        "ray_where_it_will_be",
        &s,
        "point @red point (0.30, 0.45)\npoint (0.30, 0.45, 0.40) -> (0, 0, -1) point (0.60, 0.30)",
    );
    assert!(ws.is_empty(), "{ws:?}");
    assert!(near(at(&end, "red"), [0.60, 0.30, 0.02]));
    // A repeated round trip: out and back three times, red ends where it began.
    let (end, ws) = accepted("round_trip", &s, "loop\n  point @red point (0.30, 0.45)\n  point (0.30, 0.45) point (0.20, 0.30)\nend three yes");
    assert!(ws.is_empty(), "{ws:?}");
    assert!(near(at(&end, "red"), [0.20, 0.30, 0.02]));
    // A pick after a branch that puts something there: on the taught scene the
    // branch runs (blue is there); without it nothing would be there: W0406.
    let (end, ws) = accepted(
        "pick_after_a_branch",
        &s,
        "branch yes\n  point @blue point (0.30, 0.45)\nend\npoint (0.30, 0.45) point @tray",
    );
    assert_eq!(ws, ["W0406"]);
    assert!(near(at(&end, "blue"), [0.05, -0.55, 0.03]));
    // A cube set down corner to corner against the plate pile (0.55, -0.15):
    // beside the pile, on the table, and free to be taken again (issue 12).
    let (end, ws) = accepted(
        "corner_to_corner",
        &s,
        "point @red point (0.50, -0.20)\npoint (0.50, -0.20) point @tray",
    );
    assert!(ws.is_empty(), "{ws:?}");
    assert!(near(at(&end, "red"), [0.05, -0.55, 0.03]));
    // Unstacking the pile by hand, three times from the same place.
    let (end, _) = accepted("unstack_by_hand", &s, "point (0.55, -0.15) point (0.60, 0.20)\npoint (0.55, -0.15) point (0.60, 0.20)\npoint (0.55, -0.15) point (0.60, 0.20)");
    assert!(
        near(at(&end, "plate_1"), [0.60, 0.20, 0.05]),
        "{:?}",
        at(&end, "plate_1")
    );
}

#[test]
fn the_listing_names_what_the_robot_takes() {
    let s = study();
    let (_, ws) = accepted(
        "pile_listing",
        &s,
        "point @plate_1 point (0.60, 0.20)\npoint @plate_1 point (0.60, 0.20)",
    );
    assert_eq!(ws, ["W0403", "W0403"]);
    let (ir, _) = gesturec::compile(
        &gesturec::parse_script(
            "point @plate_1 point (0.60, 0.20)\npoint @plate_1 point (0.60, 0.20)",
        )
        .unwrap(),
        &s,
    )
    .unwrap();
    let text = listing::emit(&ir);
    assert!(
        text.contains("pick plate_3, the top of the pile at plate_1"),
        "{text}"
    );
    assert!(
        text.contains("pick plate_2, the top of the pile at plate_1"),
        "{text}"
    );
    let xml = gesturec::emit::bt::emit(&ir, &Default::default());
    assert!(
        xml.contains("expected=\"plate_3\"") && xml.contains("expected=\"plate_2\""),
        "{xml}"
    );
}

#[test]
fn must_fail_is_an_error_may_fail_a_warning() {
    let s = study();
    // a pick where nothing ever is stays E0404 (also inside a loop)
    rejected(
        "nothing_ever_in_a_loop",
        &s,
        "loop\n  point (0.70, 0.50) point (0.5, 0.0)\nend two yes",
        "E0404",
        "point (0.70, 0.50)",
    );
    // red moved away: the second pick at red's place finds nothing on the only path
    rejected(
        "taken_earlier",
        &s,
        "point @red point (0.60, 0.30)\npoint @red point @tray",
        "E0404",
        "point @red",
    );
    // both arms of the chain take blue away: the pick after it fails on every path
    rejected(
        "both_arms_take_it",
        &s,
        "branch yes\n  point @blue point (0.60, 0.30)\nend\nbranch\n  point @blue point (0.60, -0.30)\nend\npoint @blue point @tray",
        "E0404",
        "point @blue",
    );
    // a for-each putting each cube on green: green itself ends covered (E0415)
    rejected(
        "covered_element",
        &s,
        "loop palm (0.25, 0.32)\n  point @red point @green\nend",
        "E0415",
        "point @red",
    );
    // one arm takes blue away, the other does not: the pick after it may fail
    let (_, ws) = accepted(
        "one_arm_takes_it",
        &s,
        "branch pinch 0.04\n  point @blue point (0.60, 0.30)\nend\npoint (0.60, 0.30) point @tray",
    );
    assert_eq!(ws, ["W0406"]);
}

#[test]
fn a_lone_branch_without_a_condition_warns() {
    let s = study();
    let (end, ws) = accepted(
        "lone_branch",
        &s,
        "branch\n  point @red point (0.60, 0.30)\nend",
    );
    assert_eq!(ws, ["W0407"]);
    assert!(near(at(&end, "red"), [0.60, 0.30, 0.02]));
    // as the else of a chain it is quiet
    let p = gesturec::parse_script("branch no\n  point @red point (0.6, 0.3)\nend\nbranch\n  point @blue point (0.6, 0.3)\nend").unwrap();
    assert!(!gesturec::compile(&p, &s)
        .unwrap()
        .1
        .iter()
        .any(|d| d.code == "W0407"));
}

// ---- the property ----------------------------------------------------------

use gesturec::language::token::{Deixis, Payload, Span, Terminal, Token};
use proptest::prelude::*;

/// A random scene: 3 to 7 boxes near the robot, some stacked into piles.
fn scene() -> impl Strategy<Value = Scene> {
    proptest::collection::vec((0..4usize, 0.02..0.07f64, 0.01..0.05f64, 0.0..1.6f64, any::<bool>()), 3..8).prop_map(|boxes| {
        let spots = [[0.30, 0.20], [0.45, -0.10], [0.20, -0.35], [0.55, 0.30]];
        let mut heights = [0.0f64; 4];
        let objs: Vec<String> = boxes
            .iter()
            .enumerate()
            .map(|(i, &(spot, w, h, yaw, stack))| {
                let spot = if stack { spot } else { i % 4 };
                let z = heights[spot] + h / 2.0;
                heights[spot] += h;
                format!(r#"{{"id":"o{i}","center":[{},{},{z}],"size":[{w},{},{h}],"yaw":{yaw}}}"#, spots[spot][0], spots[spot][1], w * 1.2)
            })
            .collect();
        Scene::from_json(&format!(r#"{{"format":"gesturec-scene","version":1,"robot":{{"base":[0,0,0],"reach":0.7}},"objects":[{}]}}"#, objs.join(","))).unwrap()
    })
}

fn tok(t: Terminal) -> Token {
    Token::new(t, Span::default())
}

fn point(d: Deixis) -> Token {
    Token::with_payload(
        Terminal::Point,
        Payload::Deixis { deixis: d },
        Span::default(),
    )
}

/// A pick or target: an object, a table point at one of the spots (or a free
/// one, or one out of reach), a ray straight down at a spot.
fn deixis() -> impl Strategy<Value = Deixis> {
    let spots = [
        [0.30, 0.20],
        [0.45, -0.10],
        [0.20, -0.35],
        [0.55, 0.30],
        [0.10, 0.50],
        [0.69, 0.0],
    ];
    prop_oneof![
        3 => (0..3usize).prop_map(|i| Deixis::Object { id: format!("o{i}") }),
        3 => (0..spots.len()).prop_map(move |i| Deixis::Table { x: spots[i][0], y: spots[i][1] }),
        1 => (0..spots.len()).prop_map(move |i| Deixis::Ray { origin: [spots[i][0], spots[i][1], 0.5], direction: [0.0, 0.0, -1.0] }),
    ]
}

fn program() -> impl Strategy<Value = Vec<Token>> {
    let mv = (deixis(), deixis()).prop_map(|(a, b)| vec![point(a), point(b)]);
    let cond = prop_oneof![
        Just(tok(Terminal::Yes)),
        Just(tok(Terminal::No)),
        (0.02..0.07f64).prop_map(|w| Token::with_payload(
            Terminal::Pinch,
            Payload::Width { metres: w },
            Span::default()
        ))
    ];
    let stmt = mv.prop_recursive(3, 16, 3, move |inner| {
        let body = proptest::collection::vec(inner, 1..3).prop_map(|v| v.concat());
        prop_oneof![
            (
                body.clone(),
                prop_oneof![Just(Terminal::Two), Just(Terminal::Three)]
            )
                .prop_map(|(b, d)| {
                    let mut v = vec![tok(Terminal::Loop)];
                    v.extend(b);
                    v.extend([tok(Terminal::End), tok(d), tok(Terminal::Yes)]);
                    v
                }),
            (
                proptest::collection::vec(cond.clone(), 0..2),
                body.clone(),
                any::<bool>()
            )
                .prop_map(|(c, b, twice)| {
                    let mut v = vec![tok(Terminal::Branch)];
                    v.extend(c);
                    v.extend(b.clone());
                    v.push(tok(Terminal::End));
                    if twice {
                        v.push(tok(Terminal::Branch));
                        v.extend(b);
                        v.push(tok(Terminal::End));
                    }
                    v
                }),
            (cond.clone(), body.clone()).prop_map(|(c, b)| {
                let mut v = vec![tok(Terminal::Loop), c];
                v.extend(b);
                v.push(tok(Terminal::End));
                v
            }),
            ((0..3usize), body).prop_map(|(i, b)| {
                let mut v = vec![
                    tok(Terminal::Loop),
                    Token::with_payload(
                        Terminal::Palm,
                        Payload::Deixis {
                            deixis: Deixis::Object {
                                id: format!("o{i}"),
                            },
                        },
                        Span::default(),
                    ),
                ];
                v.extend(b);
                v.push(tok(Terminal::End));
                v
            }),
        ]
    });
    proptest::collection::vec(stmt, 1..4).prop_map(|v| v.concat())
}

const PICK_PLACE: &[&str] = &["E0501", "E0503", "E0504", "E0508"];
const WALK: &[&str] = &["E0401", "E0404", "E0406", "E0414", "E0415"];

#[test]
fn the_checker_accepts_exactly_what_the_simulator_runs() {
    use std::cell::Cell;
    let (checked, rejected, warned, ran) = (
        Cell::new(0u32),
        Cell::new(0u32),
        Cell::new(0u32),
        Cell::new(0u32),
    );
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 300,
        ..ProptestConfig::default()
    });
    runner
        .run(&(scene(), program()), |(scene, tokens)| {
            let Ok(program) = gesturec::parse_tokens(tokens) else {
                return Ok(());
            };
            let (ir, ds) = gesturec::semantics::check(&program, &scene, &Default::default());
            // only programs whose every deixis resolved (no static errors)
            let Some(ir) = ir else { return Ok(()) };
            checked.set(checked.get() + 1);
            let errors: Vec<&str> = ds.iter().filter(|d| d.is_error()).map(|d| d.code).collect();
            prop_assert!(
                errors.iter().all(|c| WALK.contains(c)),
                "unexpected errors {errors:?}: {ds}"
            );
            let sim = simulate::run(&ir, &scene, &SimOptions::default());
            let failed = sim.as_ref().err().map(|e| e.0[0].code);
            if !errors.is_empty() {
                rejected.set(rejected.get() + 1);
                // must fail: the simulator fails on this scene
                prop_assert!(
                    failed.is_some(),
                    "rejected ({ds}) but the simulator runs it"
                );
            } else if failed.is_some_and(|c| PICK_PLACE.contains(&c)) {
                // may fail: the checker warned
                warned.set(warned.get() + 1);
                prop_assert!(
                    ds.iter().any(|d| d.code == "W0406" || d.code == "W0408"),
                    "accepted without a warning, the simulator fails: {:?}\n{}",
                    sim.err(),
                    ir.to_json()
                );
            } else if failed.is_none() {
                ran.set(ran.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "checked {}, rejected {}, warned and failed {}, ran {}",
        checked.get(),
        rejected.get(),
        warned.get(),
        ran.get()
    );
    assert!(
        checked.get() >= 100 && rejected.get() >= 10 && ran.get() >= 30,
        "checked {}, rejected {}, ran {}",
        checked.get(),
        rejected.get(),
        ran.get()
    );
}
