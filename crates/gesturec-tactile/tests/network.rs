//! The agent network as a whole: agents removed and added at run time
//! (including `confusion`), arbitration with any set of agents, and the
//! `contact` agent filtering task-caused impulses.

use gesturec_tactile::agents::{AgentConfig, Config};
use gesturec_tactile::engine::{run_items, Event, RunOptions, Session};
use gesturec_tactile::forces::{parse_all, Item, Sample};
use gesturec_tactile::nudge::{ContactFilter, Region, VectorSpec};
use gesturec_tactile::trajectory::{Params, Shape};

const W: f64 = 0.30;
const H: f64 = 0.20;

/// Half-sine impulses `(centre time, direction)`, 0.4 s, 15 N, at 100 Hz.
fn samples(pulses: &[(f64, [f64; 2])], t_end: f64) -> Vec<Sample> {
    let mut out = Vec::new();
    for i in 0..=(t_end * 100.0) as usize {
        let t = i as f64 / 100.0;
        let mut f = [0.1, -0.1];
        for (tc, d) in pulses {
            let u = (t - (tc - 0.2)) / 0.4;
            if (0.0..=1.0).contains(&u) {
                let k = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let a = 15.0 * (std::f64::consts::PI * u).sin();
                f[0] += a * d[0] / k;
                f[1] += a * d[1] / k;
            }
        }
        out.push(Sample { t, f });
    }
    out
}

fn run_session(mut s: Session, items: &[Item]) -> Vec<Event> {
    let mut out = Vec::new();
    for i in items {
        s.push_item(i, &mut out);
    }
    s.finish(&mut out);
    out
}

fn changes(ev: &[Event]) -> Vec<String> {
    ev.iter()
        .filter_map(|e| match e {
            Event::Shape { from, to, .. } => Some(format!("{from}->{to}")),
            Event::Param { name, from, to, .. } => Some(format!("{name} {from}->{to}")),
            _ => None,
        })
        .collect()
}

fn p() -> Params {
    Params {
        width: W,
        height: H,
        ..Params::default()
    }
}

/// Triangle: two pulls toward the top-right on the hypotenuse (3.0–6.6 s).
fn tri_to_rect() -> Vec<Item> {
    samples(&[(3.9, [1.0, 1.0]), (5.4, [1.0, 1.0])], 9.0)
        .into_iter()
        .map(Item::Sample)
        .collect()
}

/// Rectangle: alternate outward pulls at the right (4 s) and left (9 s) side middles.
fn widen() -> Vec<Item> {
    samples(&[(4.0, [1.0, 0.0]), (9.0, [-1.0, 0.0])], 11.0)
        .into_iter()
        .map(Item::Sample)
        .collect()
}

#[test]
fn the_rest_works_without_confusion() {
    let cfg = Config::default_config();
    for (shape, items, expect) in [
        (
            Shape::Triangle,
            tri_to_rect(),
            vec!["triangle->rectangle".to_string()],
        ),
        (
            Shape::Rectangle,
            widen(),
            vec!["width 0.3->0.35".to_string()],
        ),
    ] {
        let mut s = Session::new(shape, p(), &cfg, RunOptions { trace: Some(0.5) }).unwrap();
        assert!(s.network_mut().remove("confusion"));
        assert!(!s.network().names().contains(&"confusion".to_string()));
        let ev = run_session(s, &items);
        assert_eq!(changes(&ev), expect);
        // the sensor is gone from the blackboard: traces carry no confusion value
        assert!(ev.iter().all(|e| !matches!(
            e,
            Event::Trace {
                confusion: Some(_),
                ..
            }
        )));
    }
}

#[test]
fn confusion_is_posted_while_present() {
    let s = Session::new(
        Shape::Triangle,
        p(),
        &Config::default_config(),
        RunOptions { trace: Some(0.5) },
    )
    .unwrap();
    let ev = run_session(s, &tri_to_rect());
    assert!(ev.iter().any(|e| matches!(
        e,
        Event::Trace {
            confusion: Some(_),
            ..
        }
    )));
}

#[test]
fn agents_removed_and_added_from_the_stream() {
    let mut items = vec![Item::Command {
        t: 0.0,
        command: gesturec_tactile::forces::Command::RemoveAgent("rectangle".into()),
    }];
    items.extend(tri_to_rect());
    let ev = run_items(
        Shape::Triangle,
        p(),
        &Config::default_config(),
        RunOptions::default(),
        &items,
        0,
    )
    .unwrap();
    assert!(
        changes(&ev).is_empty(),
        "without its agent the rectangle cannot win"
    );
    assert!(ev.iter().any(|e| matches!(e, Event::Agent { action, name, error: None, .. } if action == "removed" && name == "rectangle")));

    // put it back mid-run (from a JSON line), before the pulls
    let cfg = Config::default_config();
    let rect = cfg.agents.iter().find(|a| a.name() == "rectangle").unwrap();
    let mut text = String::from("{\"t\":0.0,\"remove_agent\":\"rectangle\"}\n");
    text.push_str(&format!(
        "{{\"t\":1.0,\"add_agent\":{}}}\n",
        serde_json::to_string(rect).unwrap()
    ));
    for s in samples(&[(3.9, [1.0, 1.0]), (5.4, [1.0, 1.0])], 9.0) {
        if s.t > 1.0 {
            text.push_str(&format!(
                "{{\"t\":{},\"f\":[{},0,{}]}}\n",
                s.t, s.f[0], s.f[1]
            ));
        }
    }
    let (items, bad) = parse_all(&text);
    assert!(bad.is_empty(), "{bad:?}");
    let ev = run_items(Shape::Triangle, p(), &cfg, RunOptions::default(), &items, 0).unwrap();
    assert_eq!(changes(&ev), vec!["triangle->rectangle"]);
}

#[test]
fn a_bad_added_agent_is_reported_not_fatal() {
    let text = "{\"t\":0.5,\"add_agent\":{\"kind\":\"interpretation\",\"name\":\"x\",\"action\":{\"shape\":\"cross\"},\"terms\":[{\"when\":\"corner &&\",\"weight\":1}]}}\n{\"t\":0.6,\"add_agent\":{\"kind\":\"confusion\",\"name\":\"confusion\"}}\n{\"t\":0.7,\"f\":[0,0,0]}\n";
    // the malformed rule is a bad line, located by the reader; the name clash
    // is only known while the network runs, so it is an `agent` event
    let (items, bad) = parse_all(text);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!(bad[0].line, Some(1));
    assert_eq!(bad[0].code, gesturec_tactile::diag::Code::ExprSyntax);
    let ev = run_items(
        Shape::Rectangle,
        p(),
        &Config::default_config(),
        RunOptions::default(),
        &items,
        1,
    )
    .unwrap();
    let errors: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            Event::Agent { error: Some(e), .. } => Some(e.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("already running"), "{errors:?}");
    assert!(matches!(
        ev.last(),
        Some(Event::Final { bad_samples: 1, .. })
    ));
}

#[test]
fn arbitration_works_with_any_set_of_agents() {
    // only the width agent
    let mut cfg = Config::default_config();
    cfg.agents.retain(|a| a.name() == "width");
    let ev = run_items(
        Shape::Rectangle,
        p(),
        &cfg,
        RunOptions::default(),
        &widen(),
        0,
    )
    .unwrap();
    assert_eq!(changes(&ev), vec!["width 0.3->0.35"]);
    // only rectangle and triangle
    let mut cfg = Config::default_config();
    cfg.agents
        .retain(|a| a.name() == "rectangle" || a.name() == "triangle");
    let ev = run_items(
        Shape::Triangle,
        p(),
        &cfg,
        RunOptions::default(),
        &tri_to_rect(),
        0,
    )
    .unwrap();
    assert_eq!(changes(&ev), vec!["triangle->rectangle"]);
    // no agents at all: nudges are recognised, nothing changes
    let mut cfg = Config::default_config();
    cfg.agents.clear();
    let ev = run_items(
        Shape::Triangle,
        p(),
        &cfg,
        RunOptions::default(),
        &tri_to_rect(),
        0,
    )
    .unwrap();
    assert!(changes(&ev).is_empty());
    assert_eq!(
        ev.iter()
            .filter(|e| matches!(e, Event::Nudge { .. }))
            .count(),
        2
    );
}

#[test]
fn contact_filters_task_impulses() {
    // the task pushes up-left at the top-right corner (a fixture): without the
    // contact agent's filter these would read as a triangle gesture
    let pushes: Vec<Item> = samples(
        &[
            (5.0, [-3.0, -2.0]),
            (15.0, [-3.0, -2.0]),
            (25.0, [-3.0, -2.0]),
        ],
        27.0,
    )
    .into_iter()
    .map(Item::Sample)
    .collect();
    let plain = run_items(
        Shape::Rectangle,
        p(),
        &Config::default_config(),
        RunOptions::default(),
        &pushes,
        0,
    )
    .unwrap();
    assert_eq!(changes(&plain), vec!["rectangle->triangle"]);

    let mut cfg = Config::default_config();
    for a in cfg.agents.iter_mut() {
        if let AgentConfig::Contact { filters, .. } = a {
            filters.push(ContactFilter {
                region: Some(Region::Circle {
                    center: [W / 2.0, H / 2.0],
                    radius: 0.05,
                }),
                vector: Some(VectorSpec {
                    direction: [-1.0, -0.7],
                    tolerance_deg: 30.0,
                    min_force: None,
                    max_force: None,
                }),
            });
        }
    }
    let ev = run_items(
        Shape::Rectangle,
        p(),
        &cfg,
        RunOptions::default(),
        &pushes,
        0,
    )
    .unwrap();
    assert!(changes(&ev).is_empty(), "{:?}", changes(&ev));
    assert_eq!(
        ev.iter()
            .filter(|e| matches!(e, Event::Filtered { .. }))
            .count(),
        3
    );
    match ev.last() {
        Some(Event::Final {
            filtered, nudges, ..
        }) => assert_eq!((*filtered, *nudges), (3, 0)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_cloned_session_runs_on_exactly_like_the_original() {
    let items = tri_to_rect();
    let (head, tail) = items.split_at(450); // mid-way, between the two pulls
    let mut a = Session::new(
        Shape::Triangle,
        p(),
        &Config::default_config(),
        RunOptions { trace: Some(0.5) },
    )
    .unwrap();
    let mut ev = Vec::new();
    for i in head {
        a.push_item(i, &mut ev);
    }
    assert!(
        ev.iter().any(|e| matches!(e, Event::Nudge { .. })),
        "the first pull is in the head"
    );
    let b = a.clone();
    let json = |evs: Vec<Event>| evs.iter().map(Event::to_json).collect::<Vec<_>>();
    let (ea, eb) = (json(run_session(a, tail)), json(run_session(b, tail)));
    assert_eq!(ea, eb);
    assert!(
        ea.iter().any(|e| e.contains("\"to\":\"rectangle\"")),
        "{ea:?}"
    );
}
