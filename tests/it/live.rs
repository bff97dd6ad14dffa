//! Live teaching (`gesturec::live`): the event sequence of the bundled sessions
//! (golden, `tests/data/golden/live/`), the final program against the batch
//! compiler's, undo, an impossible token, reset, the pose-event rate, and every
//! event against `docs/live.schema.json`.

use crate::golden::assert_golden;
use gesturec::hands::classify::OnnxClassifier;
use gesturec::language::token::{Span, Terminal, Token};
use gesturec::live::{Event, Live, LiveOptions, Teacher};
use gesturec::world::scene::Scene;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scene() -> Scene {
    Scene::from_json(&std::fs::read_to_string(root().join("examples/scenes/study.json")).unwrap())
        .unwrap()
}

fn session(n: u32) -> String {
    std::fs::read_to_string(root().join(format!("examples/sessions/task{n}.jsonl"))).unwrap()
}

fn live_events(n: u32, scene: Option<Scene>) -> Vec<Event> {
    let clf = OnnxClassifier::embedded().unwrap();
    let mut live = Live::new(Box::new(clf), &LiveOptions::default(), scene).unwrap();
    let mut events = Vec::new();
    live.run(session(n).as_bytes(), &format!("task{n}.jsonl"), |e| {
        events.push(e.clone());
        Ok(())
    })
    .unwrap();
    events
}

/// The events in a stable, readable form (no probabilities; pose events counted).
fn render(events: &[Event]) -> String {
    let mut s = String::new();
    let mut poses = 0;
    for e in events {
        match e {
            Event::Pose(_) => {
                poses += 1;
                continue;
            }
            Event::Started(x) => s.push_str(&format!(
                "started {} {:?} scene={}\n",
                x.input, x.frame_kind, x.scene
            )),
            Event::HandLost(h) => s.push_str(&format!("hand_lost {} t={:.3}\n", h.hand, h.t)),
            Event::Token(t) => s.push_str(&format!(
                "token #{} {} {} decided@{}\n",
                t.index,
                t.token.terminal,
                t.token.span.describe(),
                t.decided.map(|d| d.frame).unwrap_or(0)
            )),
            Event::Undo(u) => s.push_str(&format!(
                "undo removed={:?}\n",
                u.removed.as_ref().map(|t| t.terminal)
            )),
            Event::Unexpected(u) => s.push_str(&format!(
                "unexpected {} {} expected: {}\n",
                u.token.terminal, u.diagnostic.code, u.expected.text
            )),
            Event::Expect(x) => s.push_str(&format!("  expect after {}: {}\n", x.after, x.text)),
            Event::Program(p) => {
                s.push_str(&format!(
                    "  program tokens={} complete={}\n",
                    p.tokens, p.complete
                ));
                for l in p.text.lines() {
                    s.push_str(&format!("    | {l}\n"));
                }
            }
            Event::Resolved(r) => {
                let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code).collect();
                s.push_str(&format!(
                    "  resolved complete={} checked={} ok={} {:?}\n",
                    r.complete, r.checked_tokens, r.ok, codes
                ));
            }
            Event::Diagnostic(d) => s.push_str(&format!("diagnostic {}\n", d.diagnostic.code)),
            Event::Reset(r) => s.push_str(&format!("reset {}\n", r.discarded)),
            Event::Finished(f) => s.push_str(&format!(
                "finished tokens={} complete={} dropped={} frames={} skipped={}\n",
                f.tokens, f.complete, f.dropped, f.frames, f.frames_skipped
            )),
        }
    }
    s.push_str(&format!("pose events: {poses}\n"));
    s
}

#[test]
fn event_sequences_of_the_bundled_sessions_are_golden() {
    let scene = scene();
    for n in 1..=4 {
        let events = live_events(n, Some(scene.clone()));
        assert_golden(
            &root().join(format!("tests/data/golden/live/task{n}.events")),
            &render(&events),
        );
    }
}

#[test]
fn the_final_program_equals_the_batch_compilers() {
    let scene = scene();
    for n in 1..=4 {
        let text = session(n);
        let batch = gesturec::session_tokens(text.as_bytes(), "s").unwrap();
        let ast = gesturec::parse_tokens(batch.tokens.clone()).unwrap();
        let (ir, _) = gesturec::compile(&ast, &scene).unwrap();
        let events = live_events(n, Some(scene.clone()));
        let live_tokens: Vec<Token> = events
            .iter()
            .filter_map(|e| {
                if let Event::Token(t) = e {
                    Some(t.token.clone())
                } else {
                    None
                }
            })
            .collect();
        assert_eq!(
            live_tokens, batch.tokens,
            "task {n}: the same tokens, in the same order, with the same payloads"
        );
        let last_program = events
            .iter()
            .rev()
            .find_map(|e| {
                if let Event::Program(p) = e {
                    Some(p)
                } else {
                    None
                }
            })
            .unwrap();
        assert!(last_program.complete, "task {n}");
        assert_eq!(last_program.ast.as_ref(), Some(&ast), "task {n}");
        let last_resolved = events
            .iter()
            .rev()
            .find_map(|e| {
                if let Event::Resolved(r) = e {
                    Some(r)
                } else {
                    None
                }
            })
            .unwrap();
        assert!(last_resolved.complete && last_resolved.ok, "task {n}");
        assert_eq!(last_resolved.ir.as_ref(), Some(&ir), "task {n}");
        assert_eq!(
            last_resolved.listing.as_deref(),
            Some(gesturec::emit::listing::emit(&ir).as_str())
        );
        // Every token's expect and program follow right after it.
        for (i, e) in events.iter().enumerate() {
            if let Event::Token(t) = e {
                assert!(
                    matches!(&events[i + 1], Event::Expect(x) if x.after == t.index + 1),
                    "task {n}: expect after token {i}"
                );
                assert!(
                    matches!(&events[i + 2], Event::Program(p) if p.tokens == t.index + 1),
                    "task {n}: program after token {i}"
                );
            }
        }
        // Token decisions come while the frames are read, not at the end.
        let finished = events
            .iter()
            .position(|e| matches!(e, Event::Finished(_)))
            .unwrap();
        let first_token = events
            .iter()
            .position(|e| matches!(e, Event::Token(_)))
            .unwrap();
        let poses_after = events[first_token..finished]
            .iter()
            .filter(|e| matches!(e, Event::Pose(_)))
            .count();
        assert!(
            poses_after > 0,
            "task {n}: tokens are interleaved with frames"
        );
    }
}

fn tok(t: Terminal, frame: u64) -> Token {
    Token::new(
        t,
        Span::Session {
            frame_start: frame,
            frame_end: frame + 9,
            t_start: frame as f64 / 30.0,
            t_end: (frame + 9) as f64 / 30.0,
        },
    )
}

fn kinds(events: &[Event]) -> Vec<&'static str> {
    events.iter().map(|e| e.kind()).collect()
}

fn last_expect(events: &[Event]) -> &gesturec::live::Expect {
    events
        .iter()
        .rev()
        .find_map(|e| {
            if let Event::Expect(x) = e {
                Some(x)
            } else {
                None
            }
        })
        .unwrap()
}

fn last_program(events: &[Event]) -> &gesturec::live::ProgramEvent {
    events
        .iter()
        .rev()
        .find_map(|e| {
            if let Event::Program(p) = e {
                Some(p)
            } else {
                None
            }
        })
        .unwrap()
}

#[test]
fn undo_removes_the_token_before_it() {
    let mut t = Teacher::new(None);
    t.push(tok(Terminal::Loop, 0), None);
    let e = t.push(tok(Terminal::Two, 10), None);
    assert_eq!(kinds(&e), ["unexpected"], "TWO cannot follow LOOP");
    let e = t.push(tok(Terminal::Undo, 20), None);
    assert_eq!(kinds(&e), ["undo", "expect", "program"]);
    match &e[0] {
        Event::Undo(u) => {
            assert_eq!(u.removed.as_ref().map(|t| t.terminal), Some(Terminal::Two));
            assert!(u.removed_was_unexpected);
        }
        _ => unreachable!(),
    }
    let e = t.push(tok(Terminal::Undo, 30), None);
    match &e[0] {
        Event::Undo(u) => assert_eq!(u.removed.as_ref().map(|t| t.terminal), Some(Terminal::Loop)),
        _ => unreachable!(),
    }
    assert_eq!(last_program(&e).tokens, 0);
    assert!(last_program(&e).complete, "the empty program is complete");
    // Nothing left: W0001.
    let e = t.push(tok(Terminal::Undo, 40), None);
    assert_eq!(kinds(&e), ["undo", "diagnostic", "expect", "program"]);
    assert!(matches!(&e[1], Event::Diagnostic(d) if d.diagnostic.code == "W0001"));
    // Live undo gives the same program as the batch compiler's UNDO.
    let stream = [
        Terminal::Point,
        Terminal::Point,
        Terminal::Loop,
        Terminal::Undo,
        Terminal::Point,
        Terminal::Point,
    ];
    let mut t = Teacher::new(None);
    for (i, x) in stream.iter().enumerate() {
        t.push(tok(*x, 10 * i as u64), None);
    }
    let batch = gesturec::parse_tokens(
        stream
            .iter()
            .enumerate()
            .map(|(i, x)| tok(*x, 10 * i as u64)),
    )
    .unwrap();
    assert_eq!(gesturec::parse_tokens(t.tokens()).unwrap(), batch);
}

#[test]
fn an_impossible_token_is_reported_at_once_and_dropped() {
    let mut t = Teacher::new(None);
    let e = t.push(tok(Terminal::End, 0), None);
    assert_eq!(kinds(&e), ["unexpected"]);
    let Event::Unexpected(u) = &e[0] else {
        unreachable!()
    };
    assert_eq!(u.diagnostic.code, "E0103");
    assert!(u.dropped);
    assert_eq!(
        u.expected.terminals,
        vec![Terminal::Point, Terminal::Branch, Terminal::Loop]
    );
    assert!(
        u.expected
            .text
            .starts_with("a statement (POINT, LOOP, BRANCH)"),
        "{}",
        u.expected.text
    );
    assert_eq!(
        u.diagnostic.span(),
        Some(tok(Terminal::End, 0).span),
        "located at the gesture"
    );
    assert!(t.tokens().is_empty());
    assert_eq!(t.dropped(), 1);
    // Teaching goes on as if it had not been made.
    t.push(tok(Terminal::Loop, 10), None);
    let e = t.push(tok(Terminal::Ten, 20), None);
    let Event::Unexpected(u) = &e[0] else {
        panic!("{e:?}")
    };
    assert_eq!(u.diagnostic.code, "E0101");
    assert_eq!(
        u.expected.text,
        "the group to repeat for (PALM over it), a condition (YES, NO, PINCH), or the first statement of the loop body (POINT, LOOP, BRANCH)"
    );
    for (i, x) in [
        Terminal::Palm,
        Terminal::Point,
        Terminal::Point,
        Terminal::End,
    ]
    .iter()
    .enumerate()
    {
        t.push(tok(*x, 30 + 10 * i as u64), None);
    }
    assert!(t.complete());
    assert_eq!(
        t.gest().unwrap(),
        gesturec::parse_script("loop palm point point end")
            .unwrap()
            .to_gest()
    );
}

#[test]
fn expect_and_program_mark_the_open_parts() {
    let mut t = Teacher::new(None);
    t.push(tok(Terminal::Loop, 0), None);
    t.push(tok(Terminal::Point, 10), None);
    t.push(tok(Terminal::Point, 20), None);
    let e = t.push(tok(Terminal::End, 30), None);
    assert_eq!(last_expect(&e).choices[0].role, "count");
    let p = last_program(&e);
    assert!(!p.complete && p.ast.is_none());
    assert_eq!(p.text, "repeat … times\n  move <bare> -> <bare>\n");
    t.push(tok(Terminal::Three, 40), None);
    let e = t.push(tok(Terminal::Yes, 50), None);
    let p = last_program(&e);
    assert!(p.complete);
    assert_eq!(p.text, "repeat 3 times\n  move <bare> -> <bare>\n");
    assert_eq!(
        p.ast.as_ref().unwrap().pretty(),
        gesturec::parse_script("loop point point end three yes")
            .unwrap()
            .pretty()
    );
}

#[test]
fn reset_starts_over() {
    let clf = OnnxClassifier::embedded().unwrap();
    let mut live = Live::new(Box::new(clf), &LiveOptions::default(), Some(scene())).unwrap();
    let start = live.start("pushed", None);
    // With a scene the empty program is complete and checked too.
    assert_eq!(kinds(&start), ["started", "expect", "program", "resolved"]);
    live.push_token(tok(Terminal::Loop, 0));
    live.push_token(tok(Terminal::Palm, 10));
    let e = live.reset();
    assert_eq!(kinds(&e), ["reset", "expect", "program", "resolved"]);
    assert!(matches!(&e[0], Event::Reset(r) if r.discarded == 2));
    assert_eq!(last_expect(&e), last_expect(&start));
    assert!(live.teacher().tokens().is_empty());
    let e = live.end();
    assert!(matches!(e.last(), Some(Event::Finished(f)) if f.tokens == 0 && f.complete));
}

#[test]
fn a_statement_is_checked_against_the_scene_as_soon_as_it_is_complete() {
    // A pick that hits nothing: E0401 at the first move, before the program is complete.
    let ray = |o: [f64; 3], d: [f64; 3], f| {
        Token::with_payload(
            Terminal::Point,
            gesturec::language::token::Payload::Deixis {
                deixis: gesturec::language::token::Deixis::Ray {
                    origin: o,
                    direction: d,
                },
            },
            tok(Terminal::Point, f).span,
        )
    };
    let mut t = Teacher::new(Some(scene()));
    t.push(ray([0.0, 0.0, 0.5], [0.0, 0.0, 1.0], 0), None);
    let e = t.push(ray([0.3, 0.0, 0.3], [0.0, 0.0, -1.0], 10), None);
    let r = e
        .iter()
        .find_map(|e| {
            if let Event::Resolved(r) = e {
                Some(r)
            } else {
                None
            }
        })
        .expect("a resolved event");
    assert!(!r.ok && r.complete);
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.is_error() && d.span().is_some()),
        "{:?}",
        r.diagnostics
    );
    // Inside an open loop nothing is checked yet; the earlier statements are.
    let e = t.push(tok(Terminal::Loop, 20), None);
    let r = e.iter().find_map(|e| {
        if let Event::Resolved(r) = e {
            Some(r)
        } else {
            None
        }
    });
    assert!(r.is_none(), "the same complete prefix is not checked twice");
}

#[test]
fn pose_events_are_rate_limited_per_hand() {
    let events = live_events(4, None);
    let mut last: std::collections::HashMap<u64, (f64, String, String)> = Default::default();
    let mut n = 0;
    for e in &events {
        if let Event::Pose(p) = e {
            n += 1;
            let key = (p.label.clone(), format!("{:?}{:?}", p.dwell, p.dwell_label));
            if let Some((t, l, d)) = last.get(&p.hand) {
                let changed = *l != key.0 || *d != key.1;
                assert!(
                    changed || p.t - t >= 0.1 - 1e-6,
                    "hand {} at {}: {} s after the last unchanged pose event",
                    p.hand,
                    p.t,
                    p.t - t
                );
            }
            last.insert(p.hand, (p.t, key.0, key.1));
        }
    }
    let frames = events
        .iter()
        .find_map(|e| {
            if let Event::Finished(f) = e {
                Some(f.frames)
            } else {
                None
            }
        })
        .unwrap();
    assert!(
        n > 0 && (n as u64) < frames,
        "{n} pose events for {frames} frames"
    );
}

#[test]
fn every_event_is_valid_against_the_schema() {
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("docs/live.schema.json")).unwrap(),
    )
    .unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let mut all = live_events(2, Some(scene()));
    all.extend(live_events(4, None));
    let mut t = Teacher::new(Some(scene()));
    // The last UNDO has nothing left to undo: a W0001 diagnostic event.
    for x in [
        Terminal::End,
        Terminal::Branch,
        Terminal::Pinch,
        Terminal::Undo,
        Terminal::Undo,
        Terminal::Undo,
        Terminal::Undo,
    ] {
        all.extend(t.push(tok(x, 0), None));
    }
    all.extend(t.reset());
    let mut seen = std::collections::BTreeSet::new();
    for e in &all {
        let v = serde_json::to_value(e).unwrap();
        let errors: Vec<String> = validator.iter_errors(&v).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}\n{v}", e.kind());
        seen.insert(e.kind());
    }
    for k in [
        "started",
        "pose",
        "token",
        "undo",
        "unexpected",
        "expect",
        "program",
        "resolved",
        "diagnostic",
        "reset",
        "finished",
    ] {
        assert!(seen.contains(k), "no {k} event was checked");
    }
}

#[test]
fn a_wrong_image_size_is_said_while_teaching_not_at_the_end() {
    // 60 MediaPipe lines of a 1280x720 camera, with world landmarks, and no image size.
    let text = crate::mp_camera::mp_session_seen_by(1280.0, 720.0, 60);
    let clf = OnnxClassifier::embedded().unwrap();
    let mut live = Live::new(Box::new(clf), &LiveOptions::default(), None).unwrap();
    let mut events = Vec::new();
    live.run(text.as_bytes(), "mp.jsonl", |e| {
        events.push(e.clone());
        Ok(())
    })
    .unwrap();
    let at = events
        .iter()
        .position(|e| matches!(e, Event::Diagnostic(d) if d.diagnostic.code == "W0215"))
        .expect("a W0215 event");
    let Event::Diagnostic(d) = &events[at] else {
        unreachable!()
    };
    assert!(d.diagnostic.message.contains("16:9"), "{:?}", d.diagnostic);
    assert!(
        d.diagnostic
            .help
            .as_deref()
            .unwrap_or("")
            .contains("--image-size 1280x720"),
        "{:?}",
        d.diagnostic
    );
    // Said once, while frames still come (pose events after it), not among the end's.
    let w = events
        .iter()
        .filter(|e| matches!(e, Event::Diagnostic(d) if d.diagnostic.code == "W0215"))
        .count();
    assert_eq!(w, 1);
    assert!(
        events[at + 1..].iter().any(|e| matches!(e, Event::Pose(_))),
        "frames follow the advice"
    );
}

#[test]
fn a_skipped_line_is_said_when_it_is_read_not_at_the_end() {
    // A broken line a third of the way into a bundled session.
    let good = session(1);
    let mut lines: Vec<&str> = good.lines().collect();
    let at = lines.len() / 3;
    lines.insert(at, r#"{"t":1e300,"hands":"oops"}"#);
    let text = lines.join("\n") + "\n";
    let clf = OnnxClassifier::embedded().unwrap();
    let mut live = Live::new(Box::new(clf), &LiveOptions::default(), Some(scene())).unwrap();
    let mut events = Vec::new();
    let report = live
        .run(text.as_bytes(), "task1.jsonl", |e| {
            events.push(e.clone());
            Ok(())
        })
        .unwrap();
    assert_eq!(report.frames_skipped(), 1);
    let said: Vec<usize> = events
        .iter()
        .enumerate()
        .filter(|(_, e)| matches!(e, Event::Diagnostic(d) if d.diagnostic.is_error()))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(said.len(), 1, "said once: {said:?}");
    let Event::Diagnostic(d) = &events[said[0]] else {
        unreachable!()
    };
    let line = format!("line {}:", at + 1);
    assert!(
        d.diagnostic.message.starts_with(&line),
        "{:?}",
        d.diagnostic
    );
    // While the frames after it still come: tokens are decided after it.
    assert!(
        events[said[0] + 1..]
            .iter()
            .any(|e| matches!(e, Event::Token(_))),
        "no token after the diagnostic: it came at the end"
    );
    // The program is the same as without the broken line.
    let Some(Event::Finished(f)) = events.last() else {
        panic!("no finished event")
    };
    let plain = live_events(1, Some(scene()));
    let Some(Event::Finished(g)) = plain.last() else {
        panic!("no finished event")
    };
    assert_eq!(f.gest, g.gest);
}
