//! Eval: the measured figures of docs/circle.md, over seeded synthesized trials.
//!
//! Takes: a seed, the pixel noise, trial counts and the config. Gives: for the
//! thesis protocol (four robots side by side, the ten selections of Table 4.1,
//! five trials each) and for 20 and 100 robots, how many trials selected
//! exactly the intended group, the fraction of robots decided correctly, how
//! often the group's command was right, and whether all robots agreed. Never:
//! hard-codes a result, or runs inside the unit tests at full size.

use crate::arena::{synthesize, Layout, Scenario, Sensor, UserModel};
use crate::command::Direction;
use crate::config::Config;
use crate::rng::Rng;
use crate::robot::run_arena;
use crate::selection::SelectionReading;
use crate::store::MemoryStore;
use serde::Serialize;

/// The ten selections of Table 4.1 (inclusive column ranges, robot 1 = col 0).
pub const THESIS_CASES: [(usize, usize); 10] = [
    (0, 0),
    (1, 1),
    (2, 2),
    (3, 3),
    (0, 1),
    (1, 2),
    (2, 3),
    (0, 2),
    (1, 3),
    (0, 3),
];

#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    pub seed: u64,
    pub intended: Vec<String>,
    pub got: Vec<String>,
    pub exact: bool,
    pub robots_correct: usize,
    pub robots: usize,
    pub command: Direction,
    pub got_command: Option<Direction>,
    pub agreed: bool,
    /// The robots decided wrongly, with what each saw.
    pub wrong: Vec<WrongRobot>,
}

#[derive(Debug, Clone, Serialize)]
pub struct WrongRobot {
    pub id: String,
    pub intended: bool,
    pub reading: Option<SelectionReading>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Protocol {
    pub name: String,
    pub robots: usize,
    pub trials: usize,
    pub exact: usize,
    pub robots_correct: usize,
    pub robots_total: usize,
    pub command_correct: usize,
    pub agreed: usize,
    /// Per Table 4.1 row (thesis protocol only): intended pattern, exact count, errors made.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub table: Vec<(String, usize, Vec<String>)>,
    /// Every trial that was not fully right (group and command).
    pub failures: Vec<Trial>,
}

impl Protocol {
    pub fn robot_rate(&self) -> f64 {
        self.robots_correct as f64 / self.robots_total.max(1) as f64
    }
}

pub fn run_trial(sc: &Scenario, cfg: &Config) -> Trial {
    let (arena, truth) = synthesize(sc);
    let mut store = MemoryStore::new();
    let (got, cmd, agreed, wrong) = match run_arena(&arena, cfg, &mut store) {
        Ok(run) => {
            let (g, c, a) = run.decision();
            let wrong = run
                .robots
                .iter()
                .filter(|r| truth.selected.contains(&r.id) != g.contains(&r.id))
                .map(|r| WrongRobot {
                    id: r.id.clone(),
                    intended: truth.selected.contains(&r.id),
                    reading: r.selection_reading(0).cloned(),
                })
                .collect();
            (g, c, a, wrong)
        }
        // The memory store cannot fail; count it as a wrong trial if it did.
        Err(_) => (Vec::new(), None, false, Vec::new()),
    };
    let robots = arena.robots.len();
    let robots_correct = arena
        .robots
        .iter()
        .filter(|r| truth.selected.contains(&r.id) == got.contains(&r.id))
        .count();
    let mut intended = truth.selected.clone();
    intended.sort();
    let mut g = got.clone();
    g.sort();
    Trial {
        seed: sc.seed,
        exact: intended == g,
        intended,
        got: g,
        robots_correct,
        robots,
        command: truth.command,
        got_command: cmd,
        agreed,
        wrong,
    }
}

fn summarize(name: &str, robots: usize, trials: Vec<Trial>) -> Protocol {
    Protocol {
        name: name.into(),
        robots,
        trials: trials.len(),
        exact: trials.iter().filter(|t| t.exact).count(),
        robots_correct: trials.iter().map(|t| t.robots_correct).sum(),
        robots_total: trials.iter().map(|t| t.robots).sum(),
        command_correct: trials
            .iter()
            .filter(|t| t.got_command == Some(t.command))
            .count(),
        agreed: trials.iter().filter(|t| t.agreed).count(),
        table: Vec::new(),
        failures: trials
            .into_iter()
            .filter(|t| !t.exact || t.got_command != Some(t.command) || !t.agreed)
            .collect(),
    }
}

/// Arena variations an independent builder of the thesis protocol could
/// choose (issue 16, sixth session), set by `circle-eval --set arena.KEY=V`
/// or `circle-synth --variant KEY=V`. Off, they change nothing.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Variant {
    /// `ar`: AR(1) coefficient per frame of the detection noise.
    pub noise_ar: f64,
    /// `bias_u`, `bias_v`: hand box centre offset against the face's (face sizes).
    pub hand_bias: [f64; 2],
    /// `stamp_jitter`: Gaussian time-stamp error (s).
    pub stamp_jitter_s: f64,
    /// `burst`: probability per frame of a hand dropout of `burst_len` frames.
    pub burst_rate: f64,
    pub burst_len: Option<(usize, usize)>,
    /// `turn`: seconds per turn (A-B or A).
    pub turn_time: Option<(f64, f64)>,
    /// `image`: WxH in px (the focal length scales with the width unless
    /// `hfov` is given, so the field of view stays that of 640 px at f = 500).
    pub image: Option<(f64, f64)>,
    /// `hfov`: horizontal field of view (degrees).
    pub hfov_deg: Option<f64>,
    /// `distance`: distance of the thesis row (m; the robots stay `spacing`
    /// apart).
    pub distance: Option<f64>,
    /// `spacing`: distance between neighbours of the thesis row (m; default
    /// 0.6 m, the thesis layout's 0.3 rad at 2 m).
    pub spacing: Option<f64>,
}

fn range_of(v: &str) -> Result<(f64, f64), String> {
    let (a, b) = v.split_once('-').unwrap_or((v, v));
    let a: f64 = a.trim().parse().map_err(|_| format!("bad range {v}"))?;
    let b: f64 = b.trim().parse().map_err(|_| format!("bad range {v}"))?;
    if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= a) {
        return Err(format!("bad range {v}"));
    }
    Ok((a, b))
}

impl Variant {
    /// Set one knob from `KEY=VALUE` (an `arena.` prefix is accepted).
    pub fn set(&mut self, kv: &str) -> Result<(), String> {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("expected KEY=VALUE, got {kv}"))?;
        let k = k.trim().trim_start_matches("arena.");
        let num = || -> Result<f64, String> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("bad value for arena.{k}: {v}"))
        };
        match k {
            "ar" => self.noise_ar = num()?.clamp(0.0, 0.999),
            "bias_u" => self.hand_bias[0] = num()?,
            "bias_v" => self.hand_bias[1] = num()?,
            "stamp_jitter" => self.stamp_jitter_s = num()?.max(0.0),
            "burst" => self.burst_rate = num()?.clamp(0.0, 1.0),
            "burst_len" => {
                let (a, b) = range_of(v)?;
                self.burst_len = Some((a.max(1.0) as usize, b.max(1.0) as usize));
            }
            "turn" => self.turn_time = Some(range_of(v)?),
            "image" => {
                let (w, h) = v
                    .split_once('x')
                    .ok_or_else(|| format!("arena.image: expected WxH, got {v}"))?;
                let w: f64 = w.parse().map_err(|_| format!("bad arena.image {v}"))?;
                let h: f64 = h.parse().map_err(|_| format!("bad arena.image {v}"))?;
                if !((16.0..=20_000.0).contains(&w) && (16.0..=20_000.0).contains(&h)) {
                    return Err(format!("bad arena.image {v}"));
                }
                self.image = Some((w, h));
            }
            "hfov" => {
                let d = num()?;
                if !(1.0..179.0).contains(&d) {
                    return Err(format!("arena.hfov must be 1-179 degrees, got {v}"));
                }
                self.hfov_deg = Some(d);
            }
            "distance" => {
                let d = num()?;
                if !(0.5..=20.0).contains(&d) {
                    return Err(format!("arena.distance must be 0.5-20 m, got {v}"));
                }
                self.distance = Some(d);
            }
            "spacing" => {
                let d = num()?;
                if !(0.05..=5.0).contains(&d) {
                    return Err(format!("arena.spacing must be 0.05-5 m, got {v}"));
                }
                self.spacing = Some(d);
            }
            _ => return Err(format!("unknown arena variant {k}")),
        }
        Ok(())
    }

    /// Apply to a drawn sensor and user.
    pub fn apply(&self, sensor: &mut Sensor, user: &mut UserModel) {
        sensor.noise_ar = self.noise_ar;
        sensor.hand_bias = self.hand_bias;
        sensor.stamp_jitter_s = self.stamp_jitter_s;
        sensor.burst_rate = self.burst_rate;
        if let Some(l) = self.burst_len {
            sensor.burst_len = l;
        }
        if let Some((w, h)) = self.image {
            sensor.focal_px *= w / sensor.width;
            sensor.width = w;
            sensor.height = h;
        }
        if let Some(d) = self.hfov_deg {
            sensor.focal_px = sensor.width / 2.0 / (d.to_radians() / 2.0).tan();
        }
        if self.turn_time.is_some() {
            user.turn_time = self.turn_time;
        }
    }

    /// The thesis layout at this variant's distance.
    pub fn thesis_layout(&self) -> Layout {
        let mut l = Layout::thesis();
        let spacing = self.spacing.unwrap_or(l.r0 * l.dphi);
        if let Some(d) = self.distance {
            l.r0 = d;
        }
        if self.distance.is_some() || self.spacing.is_some() {
            l.dphi = spacing / l.r0;
        }
        l
    }
}

/// What the trials are made of: the tracker noise, the frame rate, and
/// whether the harder tracker and user of issue 16 are used.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Spec {
    pub noise_px: f64,
    /// Fixed frame rate; None: 30 Hz, or in `hard` mode uniform 10-30 Hz per trial.
    pub rate_hz: Option<f64>,
    /// Harder arenas: 10 % dropped detections, 2 % outliers (hand to the face
    /// or elsewhere, face elsewhere), camera heights 0.2-1.0 m, 1-1.5 turns,
    /// sizes and eccentricities that vary, both directions, users who hesitate.
    pub hard: bool,
    /// Arena variations (all off by default).
    pub variant: Variant,
}

impl Spec {
    pub fn plain(noise_px: f64) -> Self {
        Spec {
            noise_px,
            rate_hz: None,
            hard: false,
            variant: Variant::default(),
        }
    }

    /// A spec from the diagnostics' positional arguments: noise in pixels, a frame
    /// rate (0 or less: the default), hard arenas or not.
    pub fn from_args(noise_px: f64, rate: f64, hard: bool) -> Self {
        Spec {
            noise_px,
            rate_hz: (rate > 0.0).then_some(rate),
            hard,
            variant: Variant::default(),
        }
    }

    /// The sensor and user of one trial (drawn from the trial's seed).
    pub fn draw(&self, seed: u64) -> (Sensor, UserModel) {
        let (mut sensor, mut user) = if !self.hard {
            let sensor = Sensor {
                noise_px: self.noise_px,
                rate_hz: self.rate_hz.unwrap_or(30.0),
                ..Sensor::default()
            };
            (sensor, UserModel::default())
        } else {
            let mut r = Rng::derive(seed, 4242);
            let rate = self.rate_hz.unwrap_or_else(|| r.range(10.0, 30.0));
            let height = r.range(0.2, 1.0);
            (Sensor::hard(self.noise_px, rate, height), UserModel::hard())
        };
        self.variant.apply(&mut sensor, &mut user);
        (sensor, user)
    }
}

fn scenario(
    seed: u64,
    layout: Layout,
    spec: &Spec,
    rows: (usize, usize),
    cols: (usize, usize),
    cmd: Direction,
    cfg: &Config,
) -> Scenario {
    let (sensor, user) = spec.draw(seed);
    Scenario {
        seed,
        layout,
        sensor,
        rows,
        cols,
        command: cmd,
        wait_after_circle: cfg.selection_interval + 0.3,
        user,
    }
}

/// The thesis protocol: ten selections x `per_case` trials.
pub fn thesis(seed: u64, spec: &Spec, per_case: usize, cfg: &Config) -> Protocol {
    let lay = spec.variant.thesis_layout();
    let mut rng = Rng::derive(seed, 77);
    let mut trials = Vec::new();
    let mut table = Vec::new();
    for (ci, &(a, b)) in THESIS_CASES.iter().enumerate() {
        let mut exact = 0;
        let mut errors = Vec::new();
        for k in 0..per_case {
            let cmd = if rng.chance(0.5) {
                Direction::Left
            } else {
                Direction::Right
            };
            let s = seed
                .wrapping_mul(1_000_003)
                .wrapping_add((ci * 100 + k) as u64);
            let tr = run_trial(&scenario(s, lay, spec, (0, 0), (a, b), cmd, cfg), cfg);
            if tr.exact {
                exact += 1;
            } else {
                errors.push(
                    (0..4)
                        .map(|c| {
                            if tr.got.contains(&lay.id(0, c)) {
                                '1'
                            } else {
                                '0'
                            }
                        })
                        .collect::<String>(),
                );
            }
            trials.push(tr);
        }
        let pattern: String = (0..4)
            .map(|c| if c >= a && c <= b { '1' } else { '0' })
            .collect();
        table.push((pattern, exact, errors));
    }
    let mut p = summarize("thesis (4 robots, Table 4.1 x5)", 4, trials);
    p.table = table;
    p
}

/// Random blocks of robots in a larger layout.
#[allow(clippy::too_many_arguments)]
pub fn many(
    name: &str,
    lay: Layout,
    seed: u64,
    spec: &Spec,
    trials: usize,
    max_rows: usize,
    max_cols: usize,
    cfg: &Config,
) -> Protocol {
    let mut rng = Rng::derive(seed, lay.count() as u64);
    let mut out = Vec::new();
    for k in 0..trials {
        let kr = 1 + rng.below(max_rows.min(lay.rows));
        let kc = 1 + rng.below(max_cols.min(lay.cols));
        let r0 = rng.below(lay.rows - kr + 1);
        let c0 = rng.below(lay.cols - kc + 1);
        let cmd = if rng.chance(0.5) {
            Direction::Left
        } else {
            Direction::Right
        };
        let s = seed
            .wrapping_mul(7_919)
            .wrapping_add(10_000 * lay.count() as u64 + k as u64);
        out.push(run_trial(
            &scenario(s, lay, spec, (r0, r0 + kr - 1), (c0, c0 + kc - 1), cmd, cfg),
            cfg,
        ));
    }
    summarize(name, lay.count(), out)
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub seed: u64,
    pub noise_px: f64,
    pub spec: Spec,
    pub protocols: Vec<Protocol>,
}

impl Report {
    pub fn text(&self) -> String {
        let rate = match (self.spec.rate_hz, self.spec.hard) {
            (Some(r), _) => format!("{r} Hz"),
            (None, true) => "10-30 Hz".into(),
            (None, false) => "30 Hz".into(),
        };
        let mut s = format!(
            "circle evaluation: seed {}, pixel noise {} px, {rate}{}\n",
            self.seed,
            self.noise_px,
            if self.spec.hard { ", hard arenas" } else { "" }
        );
        s.push_str("protocol                              robots trials exact-group robots-correct  command-correct agreed\n");
        for p in &self.protocols {
            s.push_str(&format!(
                "{:<38}{:>6} {:>6} {:>5}/{:<5} {:>7.2}%       {:>5}/{:<5}    {}/{}\n",
                p.name,
                p.robots,
                p.trials,
                p.exact,
                p.trials,
                100.0 * p.robot_rate(),
                p.command_correct,
                p.trials,
                p.agreed,
                p.trials
            ));
            if !p.table.is_empty() {
                s.push_str("  R1 R2 R3 R4  correct  errors made\n");
                for (pat, ok, errs) in &p.table {
                    let cells: Vec<String> = pat.chars().map(|c| c.to_string()).collect();
                    s.push_str(&format!(
                        "  {}  {}/{}      {}\n",
                        cells.join("  "),
                        ok,
                        self.per_case(p),
                        errs.join(", ")
                    ));
                }
            }
        }
        let (c, n) = self.command_overall();
        s.push_str(&format!(
            "command correct over all trials: {c}/{n} ({:.1}%)\n",
            100.0 * c as f64 / n.max(1) as f64
        ));
        s
    }

    /// Trials with the right command over all protocols.
    pub fn command_overall(&self) -> (usize, usize) {
        (
            self.protocols.iter().map(|p| p.command_correct).sum(),
            self.protocols.iter().map(|p| p.trials).sum(),
        )
    }

    fn per_case(&self, p: &Protocol) -> usize {
        p.trials / p.table.len().max(1)
    }
}

/// Everything the docs report.
pub fn full(
    seed: u64,
    spec: &Spec,
    per_case: usize,
    trials20: usize,
    trials100: usize,
    cfg: &Config,
) -> Report {
    let mut protocols = vec![thesis(seed, spec, per_case, cfg)];
    if trials20 > 0 {
        protocols.push(many(
            "20 robots (2 arcs x 10), random blocks",
            Layout::twenty(),
            seed,
            spec,
            trials20,
            2,
            5,
            cfg,
        ));
    }
    if trials100 > 0 {
        protocols.push(many(
            "100 robots (5 arcs x 20), random blocks",
            Layout::hundred(),
            seed,
            spec,
            trials100,
            3,
            6,
            cfg,
        ));
    }
    Report {
        seed,
        noise_px: spec.noise_px,
        spec: *spec,
        protocols,
    }
}
