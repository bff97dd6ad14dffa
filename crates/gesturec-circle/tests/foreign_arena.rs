//! Arenas written by a generator that is not ours: drawn directly in image
//! space, following only the input conventions of the issue (pixels, u right,
//! v down, image not mirrored, `face` = [u, v, size] or null, `hand` = [u, v]
//! or null, shared time base). Different image size, frame rate, time origin,
//! face sizes and noise from our synthesizer, plus NaN, backwards and
//! incomplete frames.

use gesturec_circle::config::Config;
use gesturec_circle::input::parse_arena;
use gesturec_circle::robot::run_arena;
use gesturec_circle::store::MemoryStore;
use serde_json::Value;

/// Tiny independent noise source (xorshift, sum of uniforms ~ Gaussian).
struct Noise(u64);
impl Noise {
    fn u(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn g(&mut self, sigma: f64) -> f64 {
        (self.u() + self.u() + self.u() + self.u() - 2.0) * sigma * 1.73
    }
}

fn smooth(a: (f64, f64), b: (f64, f64), s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let k = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
    (a.0 + (b.0 - a.0) * k, a.1 + (b.1 - a.1) * k)
}

/// One robot: face at (fu, fv) with box size `s`; the loop's centre is at
/// `loop_off` face sizes from the face; `turns` of the loop; the pointing hold
/// is `point_u` face sizes to the image's right (the user's left) of the face.
#[allow(clippy::too_many_arguments)]
fn robot_frames(
    seed: u64,
    fu: f64,
    fv: f64,
    s: f64,
    loop_off: (f64, f64),
    turns: f64,
    point_u: f64,
    inject: bool,
) -> String {
    robot_frames_at(25.0, seed, fu, fv, s, loop_off, turns, point_u, inject)
}

#[allow(clippy::too_many_arguments)]
fn robot_frames_at(
    rate: f64,
    seed: u64,
    fu: f64,
    fv: f64,
    s: f64,
    loop_off: (f64, f64),
    turns: f64,
    point_u: f64,
    inject: bool,
) -> String {
    robot_frames_noisy(2.0, rate, seed, fu, fv, s, loop_off, turns, point_u, inject)
}

/// As `robot_frames_at`, with `sigma` px of noise on face and hand.
#[allow(clippy::too_many_arguments)]
fn robot_frames_noisy(
    sigma: f64,
    rate: f64,
    seed: u64,
    fu: f64,
    fv: f64,
    s: f64,
    loop_off: (f64, f64),
    turns: f64,
    point_u: f64,
    inject: bool,
) -> String {
    let mut n = Noise(seed * 2654435761 + 1);
    let t0 = 1000.0;
    let rest = (fu - 1.5 * s, fv + 5.0 * s);
    let c = (fu + loop_off.0 * s, fv + loop_off.1 * s);
    let (rx, ry) = (2.2 * s, 1.6 * s);
    let start = (c.0, c.1 + ry);
    let point = (fu + point_u * s, fv + 1.0 * s);
    let hand = |t: f64| -> (f64, f64) {
        if t < 1.5 {
            rest
        } else if t < 2.1 {
            smooth(rest, start, (t - 1.5) / 0.6)
        } else if t < 4.1 {
            let a = std::f64::consts::TAU * turns * (t - 2.1) / 2.0;
            (c.0 + rx * a.sin(), c.1 + ry * a.cos())
        } else if t < 5.6 {
            let a = std::f64::consts::TAU * turns;
            (c.0 + rx * a.sin(), c.1 + ry * a.cos())
        } else if t < 6.2 {
            let a = std::f64::consts::TAU * turns;
            smooth(
                (c.0 + rx * a.sin(), c.1 + ry * a.cos()),
                point,
                (t - 5.6) / 0.6,
            )
        } else if t < 7.4 {
            point
        } else if t < 8.0 {
            smooth(point, rest, (t - 7.4) / 0.6)
        } else {
            rest
        }
    };
    let mut lines = Vec::new();
    let total = (11.0 * rate) as usize;
    for k in 0..total {
        let t = k as f64 / rate + n.g(0.002) + 0.013 * (seed % 3) as f64;
        let face = if t < 0.4 || n.u() < 0.04 {
            "null".to_string()
        } else {
            format!(
                "[{:.2}, {:.2}, {:.2}]",
                fu + n.g(sigma),
                fv + n.g(sigma),
                s * (1.0 + n.g(0.03))
            )
        };
        let (hu, hv) = hand(t);
        let hand_s = if n.u() < 0.05 {
            "null".to_string()
        } else {
            format!("[{:.2}, {:.2}]", hu + n.g(sigma), hv + n.g(sigma))
        };
        lines.push(format!(
            "{{\"t\": {:.4}, \"face\": {face}, \"hand\": {hand_s}}}",
            t0 + t
        ));
        if inject && k == 40 {
            lines.push(format!(
                "{{\"t\": {:.4}, \"face\": [NaN, 1, 2], \"hand\": null}}",
                t0 + t + 0.01
            ));
            lines.push(format!(
                "{{\"t\": {:.4}, \"face\": null, \"hand\": null}}",
                t0 + t - 1.0
            ));
            lines.push(format!("{{\"t\": {:.4}, \"face\": null}}", t0 + t + 0.011));
        }
    }
    lines.join(",\n")
}

fn arena(robots: &[(String, String)]) -> String {
    let rs: Vec<String> = robots
        .iter()
        .map(|(id, frames)| format!("{{\"id\": \"{id}\", \"frames\": [\n{frames}\n]}}"))
        .collect();
    format!(
        "{{\"format\": \"gesturec-circle\", \"version\": 1, \"image\": {{\"width\": 1280, \"height\": 720}}, \
         \"robots\": [{}]}}",
        rs.join(",\n")
    )
}

fn run(text: &str) -> Value {
    let a = parse_arena(text).expect("arena parses");
    let mut store = MemoryStore::new();
    run_arena(&a, &Config::default(), &mut store)
        .expect("memory store")
        .report()
}

fn ids(v: &Value) -> Vec<String> {
    let mut x: Vec<String> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    x.sort();
    x
}

#[test]
fn foreign_arena_group_and_command() {
    // Five robots; the user circles "bravo" and "charlie" (their faces are
    // inside the loop), the others see the loop off to one side of the face.
    // Pointing to the user's left shows as the hand moving to the image right.
    let specs = [
        ("alpha", 560.0, 210.0, 30.0, (-3.4, 0.5), 1.0, 3.0),
        ("bravo", 640.0, 190.0, 42.0, (0.3, 0.6), 1.08, 3.5),
        ("charlie", 610.0, 230.0, 55.0, (-0.4, 0.5), 0.93, 4.0),
        ("delta", 700.0, 200.0, 38.0, (3.6, 0.7), 1.05, 2.5),
        ("echo", 500.0, 260.0, 26.0, (2.9, -0.6), 1.0, 0.4),
    ];
    let robots: Vec<(String, String)> = specs
        .iter()
        .enumerate()
        .map(|(i, &(id, fu, fv, s, off, turns, pu))| {
            (
                id.to_string(),
                robot_frames(i as u64 + 1, fu, fv, s, off, turns, pu, i % 2 == 0),
            )
        })
        .collect();
    let v = run(&arena(&robots));
    assert_eq!(
        ids(&v["selected"]),
        vec!["bravo", "charlie"],
        "{}",
        v["robots"]
    );
    assert_eq!(v["command"], "left");
    assert_eq!(v["agreed"], true);
    assert_eq!(v["skipped_frames"], 9);
    for r in v["robots"].as_array().unwrap() {
        let t: Vec<f64> = r["transitions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["t"].as_f64().unwrap())
            .collect();
        assert!(t.windows(2).all(|w| w[0] <= w[1]));
        assert!(t[0] >= 1000.0, "times stay on the input's time base");
        let sel = r["decision"]["selected"].as_bool().unwrap();
        let to: Vec<&str> = r["transitions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["to"].as_str().unwrap())
            .collect();
        assert_eq!(to.contains(&"work"), sel, "{to:?}");
    }
}

#[test]
fn pointing_to_the_users_right_is_image_left() {
    let specs = [
        ("a", 600.0, 200.0, 40.0, (0.2, 0.5)),
        ("b", 640.0, 200.0, 40.0, (3.5, 0.5)),
    ];
    let robots: Vec<(String, String)> = specs
        .iter()
        .enumerate()
        .map(|(i, &(id, fu, fv, s, off))| {
            (
                id.to_string(),
                robot_frames(10 + i as u64, fu, fv, s, off, 1.0, -3.5, false),
            )
        })
        .collect();
    let v = run(&arena(&robots));
    assert_eq!(ids(&v["selected"]), vec!["a"]);
    assert_eq!(v["command"], "right");
}

#[test]
fn an_open_arc_selects_nobody() {
    let robots: Vec<(String, String)> = (0..3)
        .map(|i| {
            (
                format!("r{i}"),
                robot_frames(20 + i, 600.0, 200.0, 40.0, (0.0, 0.5), 0.55, 3.0, false),
            )
        })
        .collect();
    let v = run(&arena(&robots));
    assert_eq!(ids(&v["selected"]), Vec::<String>::new());
    assert_eq!(v["command"], Value::Null);
    for r in v["robots"].as_array().unwrap() {
        let to: Vec<&str> = r["transitions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["to"].as_str().unwrap())
            .collect();
        assert!(
            !to.contains(&"selected") && !to.contains(&"read_command"),
            "{to:?}"
        );
    }
}

#[test]
fn other_frame_rates() {
    for rate in [15.0, 60.0] {
        let specs = [
            ("a", 600.0, 200.0, 40.0, (0.2, 0.5)),
            ("b", 640.0, 220.0, 30.0, (-3.5, 0.5)),
        ];
        let robots: Vec<(String, String)> = specs
            .iter()
            .enumerate()
            .map(|(i, &(id, fu, fv, s, off))| {
                (
                    id.to_string(),
                    robot_frames_at(rate, 40 + i as u64, fu, fv, s, off, 1.0, 3.5, false),
                )
            })
            .collect();
        let v = run(&arena(&robots));
        assert_eq!(ids(&v["selected"]), vec!["a"], "{rate} Hz");
        assert_eq!(v["command"], "left", "{rate} Hz");
    }
}

/// One noisy trial of the three-robot arena (robot `a` circled): the arena
/// text and the command the user pointed.
fn noisy_trial(rate: f64, sigma: f64, seed: u64) -> (String, &'static str) {
    let specs = [
        ("a", 600.0, 200.0, 40.0, (0.2, 0.5)),
        ("b", 640.0, 220.0, 40.0, (-3.6, 0.5)),
        ("c", 560.0, 210.0, 40.0, (3.4, 0.6)),
    ];
    let point = if seed.is_multiple_of(2) { 3.5 } else { -3.5 };
    let robots: Vec<(String, String)> = specs
        .iter()
        .enumerate()
        .map(|(i, &(id, fu, fv, s, off))| {
            (
                id.to_string(),
                robot_frames_noisy(
                    sigma,
                    rate,
                    60 + 7 * seed + i as u64,
                    fu,
                    fv,
                    s,
                    off,
                    1.05,
                    point,
                    false,
                ),
            )
        })
        .collect();
    let want = if point > 0.0 { "left" } else { "right" };
    (arena(&robots), want)
}

#[test]
fn heavy_noise_at_15_fps() {
    // 8 px of noise on 40 px faces at 15 fps (a fifth of a face: the regime
    // where the old speed-threshold segmenter lost the command), several seeds.
    for seed in 0..4u64 {
        let (text, want) = noisy_trial(15.0, 8.0, seed);
        let v = run(&text);
        assert_eq!(
            ids(&v["selected"]),
            vec!["a"],
            "seed {seed}: {}",
            v["robots"]
        );
        assert_eq!(v["command"], want, "seed {seed}");
    }
}

fn run_with(text: &str, cfg: &Config) -> Value {
    let a = parse_arena(text).expect("arena parses");
    let mut store = MemoryStore::new();
    run_arena(&a, cfg, &mut store)
        .expect("memory store")
        .report()
}

/// Group and command right, over seeds, at `rate` Hz and `sigma` px.
fn foreign_score(
    rate: f64,
    sigma: f64,
    seeds: std::ops::Range<u64>,
    cfg: &Config,
) -> (usize, usize) {
    let mut right = (0, 0);
    for seed in seeds {
        let (text, want) = noisy_trial(rate, sigma, seed);
        let v = run_with(&text, cfg);
        if ids(&v["selected"]) == vec!["a"] {
            right.0 += 1;
        }
        if v["command"] == want {
            right.1 += 1;
        }
    }
    right
}

#[test]
fn heavy_noise_at_10_fps() {
    // 8 px on 40 px faces at 10 fps: the hold test needs most of the user's
    // 1.5 s wait after the circle, so this exercises the reading of a
    // gesture still in progress (docs/circle.md).
    let (group, command) = foreign_score(10.0, 8.0, 0..12, &Config::default());
    assert_eq!(group, 12, "group right in {group} of 12");
    assert!(command >= 11, "command right in {command} of 12");
}
