//! Small, fast runs of the synthesizer through the whole pipeline: a smoke
//! version of `gesturec circle-eval` with loose bounds (the real figures are
//! measured by the committed command, not here).

use gesturec_circle::arena::{synthesize, Layout, Scenario, Sensor, UserModel};
use gesturec_circle::command::Direction;
use gesturec_circle::config::Config;
use gesturec_circle::eval;
use gesturec_circle::input::{arena_to_json, parse_arena};
use gesturec_circle::robot::run_arena;
use gesturec_circle::store::MemoryStore;

fn scenario(seed: u64, cols: (usize, usize), command: Direction) -> Scenario {
    Scenario {
        seed,
        layout: Layout::thesis(),
        sensor: Sensor::default(),
        rows: (0, 0),
        cols,
        command,
        wait_after_circle: 1.3,
        user: UserModel::default(),
    }
}

#[test]
fn thesis_protocol_smoke() {
    let cfg = Config::default();
    let p = eval::thesis(99, &eval::Spec::plain(3.0), 1, &cfg);
    assert_eq!(p.trials, 10);
    assert!(p.exact >= 8, "exact {} of 10", p.exact);
    assert!(
        p.command_correct >= 8,
        "command {} of 10",
        p.command_correct
    );
    assert_eq!(p.agreed, 10);
}

#[test]
fn twenty_robots_smoke() {
    let cfg = Config::default();
    let p = eval::many(
        "20",
        Layout::twenty(),
        5,
        &eval::Spec::plain(3.0),
        2,
        2,
        4,
        &cfg,
    );
    assert!(p.robot_rate() >= 0.9, "{}", p.robot_rate());
}

#[test]
fn synthesized_arena_survives_the_file_format() {
    let (arena, truth) = synthesize(&scenario(4, (0, 1), Direction::Right));
    let text = arena_to_json(&arena, None).to_string();
    let back = parse_arena(&text).unwrap();
    assert!(back.robots.iter().all(|r| r.skipped.is_empty()));
    let run = run_arena(&back, &Config::default(), &mut MemoryStore::new()).unwrap();
    let (group, cmd, agreed) = run.decision();
    assert_eq!(group, truth.selected);
    assert_eq!(cmd, Some(Direction::Right));
    assert!(agreed);
}

#[test]
fn a_robot_that_never_reports_is_not_in_the_group() {
    // r2 is circled but its tracker never finds the face: it never posts, the
    // group is the other circled robot and the rest still decide.
    let (mut arena, _) = synthesize(&scenario(8, (1, 2), Direction::Left));
    for f in arena.robots[1].frames.iter_mut() {
        f.face = None;
    }
    let run = run_arena(&arena, &Config::default(), &mut MemoryStore::new()).unwrap();
    let (group, cmd, agreed) = run.decision();
    assert_eq!(group, vec!["r3".to_string()]);
    assert_eq!(cmd, Some(Direction::Left));
    assert!(agreed);
    assert!(run.robots[1].outcomes().is_empty());
    assert_eq!(run.robots[1].transitions().len(), 0);
}

#[test]
fn short_timers_are_honoured() {
    let cfg = Config {
        selection_interval: 0.3,
        command_interval: 0.4,
        work_time: 0.2,
        ..Config::default()
    };
    let (arena, _) = synthesize(&scenario(12, (2, 3), Direction::Left));
    let run = run_arena(&arena, &cfg, &mut MemoryStore::new()).unwrap();
    let o = run.robots[2].outcomes()[0].clone();
    let ts = o.selection_started.unwrap();
    let tc = o.command_started.unwrap();
    assert!(
        (o.t - (tc + 0.4)).abs() < 1e-9,
        "decided at the end of the command interval"
    );
    let tr = run.robots[2].transitions();
    let k = tr
        .iter()
        .position(|t| t.to.as_str() == "read_command")
        .unwrap();
    // Selection records carry the time the loop closed, which can be before
    // the robot posted it: the timer fires at t_s + interval, or on entry to
    // the previous state if that was later.
    let rc = &tr[k];
    assert!((rc.t - (ts + 0.3).max(tr[k - 1].t)).abs() < 1e-9, "{tr:?}");
    let work = tr.iter().find(|t| t.to.as_str() == "work").unwrap();
    let back = tr.iter().rev().find(|t| t.from.as_str() == "work").unwrap();
    assert!((back.t - work.t - 0.2).abs() < 1e-9);
}

#[test]
fn two_rounds_in_one_stream() {
    // The user circles r1+r2 and points left, then (15 s later) circles r3+r4
    // and points right: two rounds, each decided by everybody, keys apart.
    let (a, _) = synthesize(&scenario(31, (0, 1), Direction::Left));
    let (mut b, _) = synthesize(&scenario(32, (2, 3), Direction::Right));
    let mut arena = a.clone();
    for (ra, rb) in arena.robots.iter_mut().zip(b.robots.iter_mut()) {
        let last = ra.frames.last().map(|f| f.t).unwrap_or(0.0);
        ra.frames.extend(rb.frames.iter().map(|f| {
            let mut f = *f;
            f.t += last + 2.0;
            f
        }));
    }
    let mut store = MemoryStore::new();
    let run = run_arena(&arena, &Config::default(), &mut store).unwrap();
    let v = run.report();
    let rounds = v["rounds"].as_array().unwrap();
    assert_eq!(rounds.len(), 2, "{}", v["rounds"]);
    assert_eq!(rounds[0]["selected"], serde_json::json!(["r1", "r2"]));
    assert_eq!(rounds[0]["command"], "left");
    assert_eq!(rounds[1]["selected"], serde_json::json!(["r3", "r4"]));
    assert_eq!(rounds[1]["command"], "right");
    assert!(rounds.iter().all(|r| r["agreed"] == true));
    for r in &run.robots {
        assert_eq!(r.outcomes().len(), 2, "{}", r.id);
    }
}
