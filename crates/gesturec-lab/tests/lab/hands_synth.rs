//! Synthetic sessions (src/synth.rs): format, frame count, and that the geometry really
//! performs the script (rays hit the named objects, palms over the point, pinch widths).
use gesturec::world::scene::Scene;
use gesturec_lab::synth::{synth_idle, synth_session_from_script, SessionConfig, SynthReport};
use serde_json::Value;

const SCENE: &str = r#"{"format":"gesturec-scene","version":1,"table":{"z":0.0},"robot":{"base":[0,0,0],"reach":0.85},
 "objects":[{"id":"cube_small","label":"cube","center":[0.40,0.10,0.02],"size":[0.04,0.04,0.04]},
            {"id":"cube_big","label":"cube","center":[0.30,-0.05,0.03],"size":[0.06,0.06,0.06],"yaw":0.4},
            {"id":"box","label":"box","center":[0.55,-0.20,0.05],"size":[0.15,0.12,0.10]}]}"#;

const SCRIPT: &str = "loop palm (0.42, 0.10)\n  branch pinch 0.04\n    point @cube_small\n    point @box\n  end\nend\npoint @cube_big point (0.6, 0.25) ten three yes undo";

type P = [f64; 3];

/// A frame: its time and each hand's landmarks.
type Frame = (f64, Vec<Vec<P>>);

fn parse(text: &str) -> (Value, Vec<Frame>) {
    let mut lines = text.lines();
    let header: Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    let frames = lines
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            let hands = v["hands"]
                .as_array()
                .unwrap()
                .iter()
                .map(|h| {
                    let lm = h["landmarks"].as_array().unwrap();
                    assert_eq!(lm.len(), 21);
                    lm.iter()
                        .map(|p| {
                            [
                                p[0].as_f64().unwrap(),
                                p[1].as_f64().unwrap(),
                                p[2].as_f64().unwrap(),
                            ]
                        })
                        .collect()
                })
                .collect();
            (v["t"].as_f64().unwrap(), hands)
        })
        .collect();
    (header, frames)
}

/// Slab test against a box rotated by `yaw` about z: distance to the entry point.
fn hits(o: P, d: P, center: P, size: P, yaw: f64) -> Option<f64> {
    let (c, s) = (yaw.cos(), yaw.sin());
    let rel = [o[0] - center[0], o[1] - center[1], o[2] - center[2]];
    let lo = [c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]];
    let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let h = size[k] / 2.0;
        if ld[k].abs() < 1e-12 {
            if lo[k].abs() > h {
                return None;
            }
            continue;
        }
        let (a, b) = ((-h - lo[k]) / ld[k], (h - lo[k]) / ld[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

fn first_object(scene: &Scene, o: P, d: P) -> Option<String> {
    let mut best: Option<(f64, String)> = None;
    for ob in &scene.objects {
        if let Some(t) = hits(o, d, ob.center, ob.size, ob.yaw) {
            if best.as_ref().is_none_or(|b| t < b.0) {
                best = Some((t, ob.id.clone()));
            }
        }
    }
    best.map(|b| b.1)
}

fn run(cfg: &SessionConfig) -> (String, SynthReport) {
    let scene = Scene::from_json(SCENE).unwrap();
    let mut out = Vec::new();
    let rep = synth_session_from_script(SCRIPT, Some(&scene), cfg, &mut out).unwrap();
    (String::from_utf8(out).unwrap(), rep)
}

fn norm(a: P) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[test]
fn header_frames_and_times() {
    let (text, rep) = run(&SessionConfig::new(5));
    let (h, frames) = parse(&text);
    assert_eq!(h["format"], "gesturec-session");
    assert_eq!(h["version"], 1);
    assert_eq!(h["frame"], "workspace");
    assert_eq!(frames.len() as u64, rep.written);
    assert_eq!(rep.written + rep.dropped, rep.frames);
    assert!(
        frames.windows(2).all(|w| w[1].0 > w[0].0),
        "time must increase"
    );
    let last = frames.last().unwrap().0;
    assert!((last * 30.0 - (rep.frames - 1) as f64).abs() < 1.5 || rep.dropped > 0);
    assert_eq!(rep.tokens.len(), 14);
    for t in &rep.tokens {
        let held = (t.frame_end - t.frame_start + 1) as f64 / 30.0;
        assert!((0.38..=1.55).contains(&held), "{} held {held} s", t.token);
    }
    // two hands for ten and undo
    for t in rep
        .tokens
        .iter()
        .filter(|t| t.token == "ten" || t.token == "undo")
    {
        let mid = (t.t_start + t.t_end) / 2.0;
        let f = frames
            .iter()
            .min_by(|a, b| (a.0 - mid).abs().total_cmp(&(b.0 - mid).abs()))
            .unwrap();
        assert!(
            f.1.len() == 2 || f.1.is_empty(),
            "{}: {} hands",
            t.token,
            f.1.len()
        );
    }
}

#[test]
fn clean_sessions_perform_the_payloads_exactly() {
    let scene = Scene::from_json(SCENE).unwrap();
    let (text, rep) = run(&SessionConfig::clean(8));
    let (_, frames) = parse(&text);
    let at = |i: u64| &frames[i as usize].1; // clean: no drops, frame index = line index
    assert_eq!(rep.dropped, 0);
    let expect = [
        ("point @cube_small", "cube_small"),
        ("point @box", "box"),
        ("point @cube_big", "cube_big"),
    ];
    for (tok, id) in expect {
        let t = rep.tokens.iter().find(|t| t.token == tok).unwrap();
        for i in t.frame_start..=t.frame_end {
            let lm = &at(i)[0];
            let d = sub(lm[7], lm[5]);
            let d = [d[0] / norm(d), d[1] / norm(d), d[2] / norm(d)];
            assert_eq!(
                first_object(&scene, lm[5], d).as_deref(),
                Some(id),
                "{tok} at frame {i}"
            );
        }
    }
    // a table point: the ray meets the table there, no object first
    let t = rep
        .tokens
        .iter()
        .find(|t| t.token == "point (0.6, 0.25)")
        .unwrap();
    let lm = &at(t.frame_start)[0];
    let d = sub(lm[7], lm[5]);
    let s = -lm[5][2] / d[2];
    let p = [lm[5][0] + s * d[0], lm[5][1] + s * d[1]];
    assert!(
        (p[0] - 0.6).abs() < 1e-3 && (p[1] - 0.25).abs() < 1e-3,
        "{p:?}"
    );
    // the palm's landmark mean is over (0.42, 0.10)
    let t = rep
        .tokens
        .iter()
        .find(|t| t.token.starts_with("palm"))
        .unwrap();
    let lm = &at(t.frame_start)[0];
    let m = lm.iter().fold([0.0; 3], |a, p| {
        [a[0] + p[0] / 21.0, a[1] + p[1] / 21.0, a[2] + p[2] / 21.0]
    });
    assert!(
        (m[0] - 0.42).abs() < 1e-4 && (m[1] - 0.10).abs() < 1e-4,
        "{m:?}"
    );
    assert!(lm.iter().all(|p| p[2] > 0.0), "palm under the table");
    // pinch width between landmarks 4 and 8
    let t = rep
        .tokens
        .iter()
        .find(|t| t.token.starts_with("pinch"))
        .unwrap();
    let lm = &at(t.frame_end)[0];
    assert!((norm(sub(lm[4], lm[8])) - 0.04).abs() < 2e-3);
}

#[test]
fn noisy_pointing_hits_on_average() {
    let scene = Scene::from_json(SCENE).unwrap();
    let (text, rep) = run(&SessionConfig::new(21));
    let (_, frames) = parse(&text);
    for tok in ["point @cube_small", "point @box", "point @cube_big"] {
        let t = rep.tokens.iter().find(|t| t.token == tok).unwrap();
        let (mut a, mut b, mut n) = ([0.0; 3], [0.0; 3], 0.0);
        for (time, hands) in &frames {
            if *time >= t.t_start - 1e-6 && *time <= t.t_end + 1e-6 && hands.len() == 1 {
                for k in 0..3 {
                    a[k] += hands[0][5][k];
                    b[k] += hands[0][7][k];
                }
                n += 1.0;
            }
        }
        let (a, b) = (a.map(|v| v / n), b.map(|v| v / n));
        let d = sub(b, a);
        let d = d.map(|v| v / norm(d));
        assert_eq!(
            first_object(&scene, a, d).as_deref(),
            Some(&tok[7..]),
            "{tok}"
        );
    }
}

#[test]
fn idle_sessions_have_no_tokens_and_stream_the_requested_length() {
    let mut out = Vec::new();
    let rep = synth_idle(40.0, &SessionConfig::new(3), &mut out).unwrap();
    assert!(rep.tokens.is_empty());
    assert!(
        rep.frames >= 1200 && rep.frames < 1200 + 30 * 8,
        "{}",
        rep.frames
    );
    let (h, frames) = parse(std::str::from_utf8(&out).unwrap());
    assert_eq!(h["generator"]["kind"], "idle");
    assert_eq!(frames.len() as u64, rep.written);
}

#[test]
fn unknown_objects_are_reported_with_their_script_span() {
    let scene = Scene::from_json(SCENE).unwrap();
    let mut out = Vec::new();
    let err = synth_session_from_script(
        "point @nope point @box",
        Some(&scene),
        &SessionConfig::new(1),
        &mut out,
    )
    .unwrap_err();
    match err {
        gesturec::Error::Rejected(ds) => assert_eq!(ds.0[0].code, "E0620"),
        e => panic!("{e}"),
    }
    assert!(out.is_empty(), "nothing written for a rejected script");
}

#[test]
fn phases_cover_every_frame_and_holds_are_the_scripted_tokens() {
    use gesturec_lab::synth::{pose_of, Phase};
    let (_, rep) = run(&SessionConfig::new(5));
    // Contiguous, in order, from frame 0 to the last slot, consecutive phases differ.
    assert_eq!(rep.phases.first().unwrap().frame_start, 0);
    assert_eq!(rep.phases.last().unwrap().frame_end + 1, rep.frames);
    for w in rep.phases.windows(2) {
        assert_eq!(w[0].frame_end + 1, w[1].frame_start, "{w:?}");
        assert_ne!(w[0].phase, w[1].phase, "{w:?}");
        assert!((w[1].t_start - w[1].frame_start as f64 / 30.0).abs() < 1e-9);
    }
    // Every hold phase is one scripted token's hold, with that token's pose, and back.
    let holds: Vec<_> = rep
        .phases
        .iter()
        .filter(|p| matches!(p.phase, Phase::Hold(_)))
        .collect();
    assert_eq!(holds.len(), rep.tokens.len());
    for (h, t) in holds.iter().zip(&rep.tokens) {
        assert_eq!((h.frame_start, h.frame_end), (t.frame_start, t.frame_end));
        assert_eq!(h.phase, Phase::Hold(pose_of(t.terminal)));
    }
    // Between tokens the person also rests (or thinks, or pauses).
    assert!(rep
        .phases
        .iter()
        .any(|p| matches!(p.phase, Phase::Rest | Phase::Thinking)));
    // An idle session has no holds at all, but rests, thinks and leaves the view.
    let rep = synth_idle(120.0, &SessionConfig::new(3), &mut Vec::new()).unwrap();
    assert!(rep
        .phases
        .iter()
        .all(|p| !matches!(p.phase, Phase::Hold(_))));
    for want in [Phase::Rest, Phase::Thinking, Phase::Away, Phase::Transition] {
        assert!(
            rep.phases.iter().any(|p| p.phase == want),
            "no {want:?} in 2 idle minutes"
        );
    }
    assert!(rep
        .phases
        .iter()
        .any(|p| matches!(p.phase, Phase::Accidental(_))));
}
