//! Evaluation of the landmark pipeline on synthesized sessions (the figures of
//! `docs/session.md`): token accuracy, false tokens on idle motion, latency,
//! throughput.
//!
//! Takes: a seed, counts, a [`PoseClassifier`] and [`PipelineOptions`].
//! Gives: random scripts from the grammar (every construct, UNDO included),
//! a built-in evaluation scene, comparison of a token stream with the scripted
//! one (terminals exactly, payloads within tolerances), and the reports.
//! Must never: be used by compilation (evaluation only) or hide a failure
//! (every mismatching session is listed).

use super::{tokens_from_reader, PipelineError, PipelineOptions};
use crate::handmodel::Rng;
use crate::pose::PoseClassifier;
use crate::scene::Scene;
use crate::synth::{first_hit, pose_of, synth_idle, synth_session_from_script, HeldToken, Phase, PhaseSpan, SessionConfig, SynthError, Webcam};
use crate::token::Span;
use crate::token::{Deixis, Payload, Terminal, Token};

/// The evaluation scene: a table with six objects in front of the user.
pub const EVAL_SCENE: &str = r#"{"format":"gesturec-scene","version":1,"table":{"z":0.0},
 "robot":{"base":[0.45,0.45,0.0],"reach":0.9},
 "objects":[
  {"id":"cube_small","label":"cube","center":[0.32,0.05,0.02],"size":[0.04,0.04,0.04]},
  {"id":"cube_large","label":"cube","center":[0.55,0.08,0.035],"size":[0.07,0.07,0.07]},
  {"id":"box","label":"box","center":[0.45,0.25,0.05],"size":[0.2,0.14,0.1]},
  {"id":"cyl","label":"cylinder","center":[0.62,-0.08,0.04],"size":[0.06,0.06,0.08]},
  {"id":"plate","label":"plate","center":[0.25,-0.1,0.01],"size":[0.12,0.12,0.02]},
  {"id":"ball","label":"ball","center":[0.42,-0.15,0.03],"size":[0.06,0.06,0.06]}
 ]}"#;

/// The evaluation scene, parsed.
pub fn eval_scene() -> Scene {
    // EVAL_SCENE is a constant checked by a unit test.
    Scene::from_json(EVAL_SCENE).unwrap_or_else(|_| Scene::empty_table())
}

const OBJECTS: [&str; 6] = ["cube_small", "cube_large", "box", "cyl", "plate", "ball"];

struct Gen<'r> {
    rng: &'r mut Rng,
    out: Vec<String>,
}

impl Gen<'_> {
    fn tok(&mut self, s: impl Into<String>) {
        self.out.push(s.into());
    }
    fn table_point(&mut self) -> String {
        format!("({:.2}, {:.2})", self.rng.range(0.25, 0.65), self.rng.range(-0.15, 0.2))
    }
    fn target(&mut self) -> String {
        if self.rng.chance(0.7) {
            format!("point @{}", OBJECTS[self.rng.below(OBJECTS.len())])
        } else {
            let p = self.table_point();
            format!("point {p}")
        }
    }
    fn cond(&mut self) {
        match self.rng.below(3) {
            0 => self.tok("yes"),
            1 => self.tok("no"),
            _ => {
                let w = self.rng.range(0.02, 0.09);
                self.tok(format!("pinch {w:.3}"))
            }
        }
    }
    fn count(&mut self) {
        let tens = if self.rng.chance(0.3) { 1 + self.rng.below(2) } else { 0 };
        for _ in 0..tens {
            self.tok("ten");
        }
        if tens == 0 || self.rng.chance(0.5) {
            let d = ["point", "two", "three", "four", "palm"][self.rng.below(5)];
            self.tok(d);
        }
        self.tok("yes");
    }
    fn block(&mut self, depth: usize) {
        let n = 1 + self.rng.below(2);
        for _ in 0..n {
            let kind = if depth >= 2 { 0 } else { self.rng.below(6) };
            self.stmt(kind, depth);
        }
    }
    /// 0 move, 1 for-each, 2 while, 3 repeat, 4 branch chain, 5 move with an undo.
    fn stmt(&mut self, kind: usize, depth: usize) {
        match kind {
            1 => {
                self.tok("loop");
                let p = self.table_point();
                self.tok(format!("palm {p}"));
                self.block(depth + 1);
                self.tok("end");
            }
            2 => {
                self.tok("loop");
                for _ in 0..1 + self.rng.below(2) {
                    self.cond();
                }
                self.block(depth + 1);
                self.tok("end");
            }
            3 => {
                self.tok("loop");
                self.block(depth + 1);
                self.tok("end");
                self.count();
            }
            4 => {
                let arms = 1 + self.rng.below(2);
                for _ in 0..arms {
                    self.tok("branch");
                    for _ in 0..1 + self.rng.below(2) {
                        self.cond();
                    }
                    self.block(depth + 1);
                    self.tok("end");
                }
                if self.rng.chance(0.3) {
                    self.tok("branch");
                    self.block(depth + 1);
                    self.tok("end");
                }
            }
            5 => {
                let a = self.target();
                self.tok(a);
                // A wrong gesture taken back with undo (both fists).
                let wrong = ["two", "three", "yes", "no", "branch", "loop"][self.rng.below(6)];
                self.tok(wrong);
                self.tok("undo");
                let b = self.target();
                self.tok(b);
            }
            _ => {
                let a = self.target();
                self.tok(a);
                let b = self.target();
                self.tok(b);
            }
        }
    }
}

/// A random valid `.gest` script whose first statement is of kind `i % 6`
/// (move, for-each, while, repeat, branch, move with undo), so that every
/// construct appears in every 6 consecutive scripts.
pub fn random_script(seed: u64, i: u64) -> String {
    let mut rng = Rng::derive(seed, 0xE7A1_0000 + i);
    for _ in 0..100 {
        let mut g = Gen { rng: &mut rng, out: Vec::new() };
        g.stmt((i % 6) as usize, 0);
        if g.rng.chance(0.5) {
            let k = g.rng.below(6);
            g.stmt(k, 1);
        }
        let text = g.out.join("\n") + "\n";
        if crate::parse_script(&text).is_ok() {
            return text;
        }
    }
    "point @box\npoint @plate\n".to_string()
}

/// Tolerances for payload comparison, metres and degrees.
#[derive(Clone, Debug)]
pub struct Tolerance {
    /// Table points (palm centre, ray hit on the table).
    pub table: f64,
    /// Pinch width.
    pub width: f64,
    /// Miss distance of a ray from an object's box.
    pub object: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { table: 0.04, width: 0.012, object: 0.02 }
    }
}

fn ray_table(origin: &[f64; 3], dir: &[f64; 3], z: f64) -> Option<[f64; 2]> {
    if dir[2].abs() < 1e-9 {
        return None;
    }
    let t = (z - origin[2]) / dir[2];
    (t > 0.0).then(|| [origin[0] + t * dir[0], origin[1] + t * dir[1]])
}

/// Distance from a ray to an object's axis-aligned box (yaw ignored; the
/// evaluation scene has none), sampled along the ray.
fn ray_box_miss(origin: &[f64; 3], dir: &[f64; 3], o: &crate::scene::Object) -> f64 {
    let mut best = f64::INFINITY;
    for k in 0..400 {
        let t = k as f64 * 0.005;
        let p = [origin[0] + t * dir[0], origin[1] + t * dir[1], origin[2] + t * dir[2]];
        let mut d2 = 0.0;
        for a in 0..3 {
            let e = ((p[a] - o.center[a]).abs() - o.size[a] / 2.0).max(0.0);
            d2 += e * e;
        }
        best = best.min(d2.sqrt());
    }
    best
}

/// Whether a measured payload matches a scripted one (None when it does, else why not).
pub fn payload_mismatch(expected: &Token, got: &Token, scene: &Scene, tol: &Tolerance) -> Option<String> {
    let z = scene.table.z;
    match (&expected.payload, &got.payload) {
        (Payload::None, _) => None,
        (Payload::Width { metres: a }, Payload::Width { metres: b }) => {
            ((a - b).abs() > tol.width).then(|| format!("width {b:.3} m, scripted {a:.3} m"))
        }
        (Payload::Deixis { deixis: e }, Payload::Deixis { deixis: g }) => match (expected.terminal, e, g) {
            (_, Deixis::Object { id }, Deixis::Ray { origin, direction }) => {
                let hit = first_hit(scene, *origin, *direction).map(|(h, _)| h.to_string());
                if hit.as_deref() == Some(id.as_str()) {
                    return None;
                }
                let miss = scene.object(id).map(|o| ray_box_miss(origin, direction, o)).unwrap_or(f64::INFINITY);
                (miss > tol.object).then(|| format!("ray hits {hit:?}, misses @{id} by {miss:.3} m"))
            }
            (_, Deixis::Table { x, y }, Deixis::Ray { origin, direction }) => match ray_table(origin, direction, z) {
                Some(p) => {
                    let d = ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt();
                    (d > tol.table).then(|| format!("ray meets the table {d:.3} m from ({x}, {y})"))
                }
                None => Some("the ray never meets the table".into()),
            },
            (_, Deixis::Table { x, y }, Deixis::Table { x: gx, y: gy }) => {
                let d = ((gx - x).powi(2) + (gy - y).powi(2)).sqrt();
                (d > tol.table).then(|| format!("palm at ({gx:.3}, {gy:.3}), {d:.3} m from ({x}, {y})"))
            }
            (_, Deixis::Object { id }, Deixis::Table { x: gx, y: gy }) => {
                let o = scene.object(id)?;
                let inside = (gx - o.center[0]).abs() <= o.size[0] / 2.0 + tol.table && (gy - o.center[1]).abs() <= o.size[1] / 2.0 + tol.table;
                (!inside).then(|| format!("palm at ({gx:.3}, {gy:.3}) is not over @{id}"))
            }
            (_, Deixis::Ray { direction: ed, .. }, Deixis::Ray { direction: gd, .. }) => {
                let c = (ed[0] * gd[0] + ed[1] * gd[1] + ed[2] * gd[2]) / (norm3(ed) * norm3(gd)).max(1e-12);
                (c < 5f64.to_radians().cos()).then(|| format!("ray direction off by {:.1} deg", c.clamp(-1.0, 1.0).acos().to_degrees()))
            }
            (_, e, g) => Some(format!("payload {g}, scripted {e}")),
        },
        (e, g) => Some(format!("payload {g:?}, scripted {e:?}")),
    }
}

/// Which payload a deviation is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PayloadKind {
    /// A table point (palm centre or pointing ray on the table), metres.
    Table,
    /// A pointing ray at an object: how far it passes from the box, metres (0 = a hit).
    Object,
    /// A pinch width, metres.
    Width,
    /// The angle between a ray meant for a table point and the line from its origin to
    /// that point, degrees.
    RayAngle,
}

impl PayloadKind {
    pub fn name(self) -> &'static str {
        match self {
            PayloadKind::Table => "table point",
            PayloadKind::Object => "object ray miss",
            PayloadKind::Width => "pinch width",
            PayloadKind::RayAngle => "table-point ray angle",
        }
    }

    /// Unit of the deviation and the factor from the stored value to it.
    pub fn unit(self) -> (&'static str, f64) {
        match self {
            PayloadKind::RayAngle => ("deg", 1.0),
            _ => ("mm", 1000.0),
        }
    }
}

/// How far a measured payload is from the scripted one, in metres (`None` when the
/// token carries no comparable payload).
pub fn payload_deviation(expected: &Token, got: &Token, scene: &Scene) -> Option<(PayloadKind, f64)> {
    payload_deviations(expected, got, scene).into_iter().next()
}

/// Every deviation of a measured payload from the scripted one: the first as
/// [`payload_deviation`], then for a ray meant for a table point its angular error.
pub fn payload_deviations(expected: &Token, got: &Token, scene: &Scene) -> Vec<(PayloadKind, f64)> {
    let mut v: Vec<(PayloadKind, f64)> = payload_deviation_metres(expected, got, scene).into_iter().collect();
    if let (Payload::Deixis { deixis: Deixis::Table { x, y } }, Payload::Deixis { deixis: Deixis::Ray { origin, direction } }) = (&expected.payload, &got.payload) {
        let want = [x - origin[0], y - origin[1], scene.table.z - origin[2]];
        let c = (want[0] * direction[0] + want[1] * direction[1] + want[2] * direction[2]) / (norm3(&want) * norm3(direction)).max(1e-12);
        v.push((PayloadKind::RayAngle, c.clamp(-1.0, 1.0).acos().to_degrees()));
    }
    v
}

fn payload_deviation_metres(expected: &Token, got: &Token, scene: &Scene) -> Option<(PayloadKind, f64)> {
    let z = scene.table.z;
    match (&expected.payload, &got.payload) {
        (Payload::Width { metres: a }, Payload::Width { metres: b }) => Some((PayloadKind::Width, (a - b).abs())),
        (Payload::Deixis { deixis: Deixis::Object { id } }, Payload::Deixis { deixis: Deixis::Ray { origin, direction } }) => {
            let o = scene.object(id)?;
            Some((PayloadKind::Object, ray_box_miss(origin, direction, o)))
        }
        (Payload::Deixis { deixis: Deixis::Table { x, y } }, Payload::Deixis { deixis: Deixis::Ray { origin, direction } }) => {
            let p = ray_table(origin, direction, z)?;
            Some((PayloadKind::Table, ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt()))
        }
        (Payload::Deixis { deixis: Deixis::Table { x, y } }, Payload::Deixis { deixis: Deixis::Table { x: gx, y: gy } }) => {
            Some((PayloadKind::Table, ((gx - x).powi(2) + (gy - y).powi(2)).sqrt()))
        }
        _ => None,
    }
}

fn norm3(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// What the synthesized person was doing during most of a token's stable window
/// (`None` for a token without a session span).
pub fn phase_of(span: &Span, phases: &[PhaseSpan]) -> Option<Phase> {
    let Span::Session { t_start, t_end, .. } = *span else { return None };
    let first = phases.partition_point(|p| p.t_end < t_start);
    phases[first..]
        .iter()
        .take_while(|p| p.t_start <= t_end)
        .map(|p| (p.t_end.min(t_end) - p.t_start.max(t_start), p.phase))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, ph)| ph)
}

/// Describes what the person was doing around a token: the phase it came from and,
/// for a transition, the phases before and after it.
pub fn describe_context(span: &Span, phases: &[PhaseSpan]) -> String {
    let Some(ph) = phase_of(span, phases) else { return "no recorded phase".into() };
    let mut text = describe_phase(ph);
    if ph == Phase::Transition {
        let Span::Session { t_start, t_end, .. } = *span else { return text };
        let mid = (t_start + t_end) / 2.0;
        let before = phases.iter().rev().find(|p| p.t_end < mid && p.phase != Phase::Transition);
        let after = phases.iter().find(|p| p.t_start > mid && p.phase != Phase::Transition);
        if let (Some(b), Some(a)) = (before, after) {
            text = format!("{text} from {} to {}", describe_phase(b.phase), describe_phase(a.phase));
        }
    }
    text
}

/// Describes a phase for a person reading an evaluation report.
pub fn describe_phase(p: Phase) -> String {
    match p {
        Phase::Transition => "a transition".into(),
        Phase::Hold(l) => format!("a held {} pose", l.name()),
        Phase::Rest => "a resting hand".into(),
        Phase::Thinking => "a thinking hand".into(),
        Phase::Accidental(l) => format!("a brief accidental {} pose", l.name()),
        Phase::Away => "no hand".into(),
    }
}

/// Seconds after a token's decision within which its scripted hold may still begin.
const SPURIOUS_SLACK: f64 = 0.35;

/// Tokens whose stable window was not (mostly) a held pose of their own terminal:
/// `(token index, what the person was doing)`.
pub fn spurious(got: &[Token], phases: &[PhaseSpan]) -> Vec<(usize, Phase)> {
    got.iter()
        .enumerate()
        .filter_map(|(k, t)| {
            let Span::Session { t_start, t_end, .. } = t.span else { return None };
            // A token is decided a dwell time into its stable window, which may begin
            // while the hand is still moving into the pose: it is genuine when a hold of
            // its pose overlaps the window or follows it closely.
            let want = Phase::Hold(pose_of(t.terminal));
            let near = t_end + SPURIOUS_SLACK;
            let genuine = phases.iter().any(|p| p.phase == want && p.t_start <= near && p.t_end >= t_start);
            (!genuine).then(|| (k, phase_of(&t.span, phases).unwrap_or(Phase::Away)))
        })
        .collect()
}

/// The outcome of one session.
#[derive(Clone, Debug)]
pub struct SessionOutcome {
    pub index: u64,
    pub script: String,
    pub expected: Vec<Terminal>,
    pub got: Vec<Terminal>,
    /// Why the session is not exact (empty when it is).
    pub problems: Vec<String>,
    /// Latency of each token (decision time − scripted hold start), when the terminals matched.
    pub latencies: Vec<f64>,
    /// Payload deviations of the tokens, when the terminals matched.
    pub deviations: Vec<(PayloadKind, f64)>,
    pub frames: u64,
}

impl SessionOutcome {
    pub fn exact(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Compares a session's tokens with the scripted ones.
pub fn compare(
    index: u64,
    script: &str,
    expected: &[Token],
    held: &[HeldToken],
    got: &[Token],
    emitted_at: &[f64],
    scene: &Scene,
    tol: &Tolerance,
) -> SessionOutcome {
    let exp_t: Vec<Terminal> = expected.iter().map(|t| t.terminal).collect();
    let got_t: Vec<Terminal> = got.iter().map(|t| t.terminal).collect();
    let mut problems = Vec::new();
    let mut latencies = Vec::new();
    let mut deviations = Vec::new();
    if exp_t != got_t {
        problems.push(format!(
            "terminals differ: scripted [{}], got [{}]",
            exp_t.iter().map(|t| t.keyword()).collect::<Vec<_>>().join(" "),
            got_t.iter().map(|t| t.keyword()).collect::<Vec<_>>().join(" ")
        ));
    } else {
        for (k, (e, g)) in expected.iter().zip(got).enumerate() {
            if let Some(p) = payload_mismatch(e, g, scene, tol) {
                problems.push(format!("token {k} `{}`: {p}", e.to_gest()));
            }
            deviations.extend(payload_deviations(e, g, scene));
            if let (Some(h), Some(at)) = (held.get(k), emitted_at.get(k)) {
                latencies.push(at - h.t_start);
            }
        }
    }
    SessionOutcome { index, script: script.to_string(), expected: exp_t, got: got_t, problems, latencies, deviations, frames: 0 }
}

/// Errors of an evaluation run.
#[derive(Debug)]
pub enum EvalError {
    Synth(SynthError),
    Pipeline(PipelineError),
}

/// Synthesizes session `i` of the token-accuracy evaluation and runs the pipeline on it.
/// With a `webcam`, the session is what that webcam sees (image frame): such tokens carry
/// no payloads, so only the terminals are compared.
pub fn eval_session(
    seed: u64,
    i: u64,
    clf: &mut dyn PoseClassifier,
    opts: &PipelineOptions,
    scene: &Scene,
    tol: &Tolerance,
    webcam: Option<Webcam>,
) -> Result<SessionOutcome, EvalError> {
    let script = random_script(seed, i);
    let mut expected = crate::lexer::lex(&script).map_err(|d| EvalError::Synth(SynthError::Rejected(d)))?;
    if webcam.is_some() {
        for t in &mut expected {
            t.payload = Payload::None;
        }
    }
    let mut buf: Vec<u8> = Vec::new();
    let mut cfg = SessionConfig::new(seed.wrapping_mul(1_000_003).wrapping_add(i));
    cfg.webcam = webcam;
    let rep = synth_session_from_script(&script, Some(scene), &cfg, &mut buf).map_err(EvalError::Synth)?;
    let out = tokens_from_reader(&buf[..], &format!("session {i}"), clf, opts).map_err(EvalError::Pipeline)?;
    let mut o = compare(i, &script, &expected, &rep.tokens, &out.tokens, &out.emitted_at, scene, tol);
    if !o.exact() {
        for (k, _) in spurious(&out.tokens, &rep.phases) {
            let t = &out.tokens[k];
            o.problems.push(format!("token {k} `{}` at {} came from {}", t.terminal.keyword(), t.span.describe(), describe_context(&t.span, &rep.phases)));
        }
    }
    o.frames = out.report.frames_read;
    Ok(o)
}

/// Tokens emitted on `seconds` of synthetic idle and thinking motion (each is a false token).
/// Each token comes with what the synthesized person was doing at the time.
pub fn eval_idle(
    seed: u64,
    seconds: f64,
    clf: &mut dyn PoseClassifier,
    opts: &PipelineOptions,
    webcam: Option<Webcam>,
) -> Result<(Vec<(Token, Option<Phase>)>, u64), EvalError> {
    let mut buf: Vec<u8> = Vec::new();
    let mut cfg = SessionConfig::new(seed);
    cfg.webcam = webcam;
    let rep = synth_idle(seconds, &cfg, &mut buf).map_err(EvalError::Synth)?;
    let out = tokens_from_reader(&buf[..], "idle", clf, opts).map_err(EvalError::Pipeline)?;
    let toks = out.tokens.into_iter().map(|t| {
        let ph = phase_of(&t.span, &rep.phases);
        (t, ph)
    });
    Ok((toks.collect(), out.report.frames_read))
}

/// The median of a list (0 when empty).
pub fn median(v: &[f64]) -> f64 {
    crate::dwell::median(&mut v.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spurious_tokens_are_traced_to_what_the_person_did() {
        use crate::pose::PoseLabel;
        let span = |a: f64, b: f64| Span::Session { frame_start: (a * 30.0) as u64, frame_end: (b * 30.0) as u64, t_start: a, t_end: b };
        let ph = |phase, a: f64, b: f64| PhaseSpan { phase, frame_start: (a * 30.0) as u64, frame_end: (b * 30.0) as u64, t_start: a, t_end: b };
        let phases = vec![
            ph(Phase::Rest, 0.0, 1.0),
            ph(Phase::Transition, 1.03, 1.4),
            ph(Phase::Hold(PoseLabel::Point), 1.43, 2.5),
            ph(Phase::Transition, 2.53, 3.0),
            ph(Phase::Thinking, 3.03, 5.0),
        ];
        let tok = |t, a, b| Token::with_payload(t, Payload::None, span(a, b));
        let got = vec![
            // Decided while the hand was still moving into the held point: genuine.
            tok(Terminal::Point, 1.2, 1.5),
            // A yes while thinking: spurious.
            tok(Terminal::Yes, 3.5, 3.8),
            // A no in the transition after the point.
            tok(Terminal::No, 2.6, 2.9),
        ];
        let s = spurious(&got, &phases);
        assert_eq!(s, vec![(1, Phase::Thinking), (2, Phase::Transition)]);
        assert_eq!(describe_context(&got[2].span, &phases), "a transition from a held point pose to a thinking hand");
        assert_eq!(phase_of(&span(0.2, 0.5), &phases), Some(Phase::Rest));
        assert_eq!(phase_of(&Span::Script { start: 0, end: 1 }, &phases), None);
    }

    #[test]
    fn eval_scene_parses() {
        assert!(Scene::from_json(EVAL_SCENE).is_ok());
        assert_eq!(eval_scene().objects.len(), 6);
    }

    #[test]
    fn random_scripts_parse_and_cover_every_construct() {
        let mut all = String::new();
        for i in 0..30 {
            let s = random_script(7, i);
            assert!(crate::parse_script(&s).is_ok(), "{s}");
            all.push_str(&s);
        }
        for kw in ["loop", "palm", "branch", "pinch", "yes", "no", "undo", "end", "point @", "point ("] {
            assert!(all.contains(kw), "{kw} missing");
        }
    }

    #[test]
    fn payload_comparison() {
        let scene = eval_scene();
        let tol = Tolerance::default();
        let tok = |t, p| Token::with_payload(t, p, Default::default());
        let e = tok(Terminal::Pinch, Payload::Width { metres: 0.04 });
        assert!(payload_mismatch(&e, &tok(Terminal::Pinch, Payload::Width { metres: 0.045 }), &scene, &tol).is_none());
        assert!(payload_mismatch(&e, &tok(Terminal::Pinch, Payload::Width { metres: 0.07 }), &scene, &tol).is_some());
        let e = tok(Terminal::Point, Payload::Deixis { deixis: Deixis::Object { id: "box".into() } });
        // From above the box, straight down: a hit.
        let down = Payload::Deixis { deixis: Deixis::Ray { origin: [0.45, 0.25, 0.4], direction: [0.0, 0.0, -1.0] } };
        assert!(payload_mismatch(&e, &tok(Terminal::Point, down), &scene, &tol).is_none());
        let away = Payload::Deixis { deixis: Deixis::Ray { origin: [0.45, 0.25, 0.4], direction: [0.0, 0.0, 1.0] } };
        assert!(payload_mismatch(&e, &tok(Terminal::Point, away), &scene, &tol).is_some());
    }
}
