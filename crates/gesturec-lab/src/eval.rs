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

use crate::handmodel::Rng;
use crate::synth::{
    pose_of, synth_idle, synth_session_from_script, HeldToken, Phase, PhaseSpan, SessionConfig,
    Webcam,
};
use gesturec::diagnostics::Error;
use gesturec::hands::check::{payload_deviations, payload_mismatch, PayloadKind, Tolerance};
use gesturec::hands::pipeline::{classify_reader, tokens_from_reader, PipelineOptions};
use gesturec::hands::pose::{PoseClassifier, PoseLabel};
use gesturec::language::token::Span;
use gesturec::language::token::{Payload, Terminal, Token};
use gesturec::world::scene::Scene;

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
        format!(
            "({:.2}, {:.2})",
            self.rng.range(0.25, 0.65),
            self.rng.range(-0.15, 0.2)
        )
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
        let tens = if self.rng.chance(0.3) {
            1 + self.rng.below(2)
        } else {
            0
        };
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
        let mut g = Gen {
            rng: &mut rng,
            out: Vec::new(),
        };
        g.stmt((i % 6) as usize, 0);
        if g.rng.chance(0.5) {
            let k = g.rng.below(6);
            g.stmt(k, 1);
        }
        let text = g.out.join("\n") + "\n";
        if gesturec::parse_script(&text).is_ok() {
            return text;
        }
    }
    "point @box\npoint @plate\n".to_string()
}

/// What the synthesized person was doing during most of a token's stable window
/// (`None` for a token without a session span).
pub fn phase_of(span: &Span, phases: &[PhaseSpan]) -> Option<Phase> {
    let Span::Session { t_start, t_end, .. } = *span else {
        return None;
    };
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
    let Some(ph) = phase_of(span, phases) else {
        return "no recorded phase".into();
    };
    let mut text = describe_phase(ph);
    if ph == Phase::Transition {
        let Span::Session { t_start, t_end, .. } = *span else {
            return text;
        };
        let mid = (t_start + t_end) / 2.0;
        let before = phases
            .iter()
            .rev()
            .find(|p| p.t_end < mid && p.phase != Phase::Transition);
        let after = phases
            .iter()
            .find(|p| p.t_start > mid && p.phase != Phase::Transition);
        if let (Some(b), Some(a)) = (before, after) {
            text = format!(
                "{text} from {} to {}",
                describe_phase(b.phase),
                describe_phase(a.phase)
            );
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
            let Span::Session { t_start, t_end, .. } = t.span else {
                return None;
            };
            // A token is decided a dwell time into its stable window, which may begin
            // while the hand is still moving into the pose: it is genuine when a hold of
            // its pose overlaps the window or follows it closely.
            let want = Phase::Hold(pose_of(t.terminal));
            let near = t_end + SPURIOUS_SLACK;
            let genuine = phases
                .iter()
                .any(|p| p.phase == want && p.t_start <= near && p.t_end >= t_start);
            (!genuine).then(|| (k, phase_of(&t.span, phases).unwrap_or(Phase::Away)))
        })
        .collect()
}

/// One frame's classified hands for [`weak_holds`]: its time and each hand's probabilities.
pub type FrameProbs = (f64, Vec<[f32; PoseLabel::COUNT]>);

/// Holds in which the classifier did not mostly see the held pose: for every scripted hold
/// whose frames gave its pose the top probability in fewer than half of them (in the frame's
/// hand that gives the pose the highest probability, so a second hand does not hide it), a
/// line naming the hold, how its frames were classified, and the pose's median probability.
/// This is where a missed token usually comes from (the model), as opposed to a hold the
/// model saw that the dwell filter did not take.
pub fn weak_holds(phases: &[PhaseSpan], frames: &[FrameProbs]) -> Vec<String> {
    let mut out = Vec::new();
    for ph in phases {
        let Phase::Hold(label) = ph.phase else {
            continue;
        };
        let first = frames.partition_point(|f| f.0 < ph.t_start);
        let mut counts = [0usize; PoseLabel::COUNT];
        let mut p_label = Vec::new();
        for (_, hands) in frames[first..].iter().take_while(|f| f.0 <= ph.t_end) {
            let best = hands
                .iter()
                .max_by(|a, b| a[label.index()].total_cmp(&b[label.index()]));
            match best {
                Some(p) => {
                    let top = (0..PoseLabel::COUNT)
                        .max_by(|&a, &b| p[a].total_cmp(&p[b]))
                        .unwrap_or(0);
                    counts[top] += 1;
                    p_label.push(p[label.index()]);
                }
                None => p_label.push(0.0),
            }
        }
        let n = p_label.len();
        if n == 0 || 2 * counts[label.index()] >= n {
            continue;
        }
        p_label.sort_by(f32::total_cmp);
        let mut seen: Vec<(usize, PoseLabel)> = PoseLabel::ALL
            .iter()
            .map(|&l| (counts[l.index()], l))
            .filter(|c| c.0 > 0)
            .collect();
        seen.sort_by_key(|c| std::cmp::Reverse(c.0));
        let missing = n - seen.iter().map(|c| c.0).sum::<usize>();
        let mut shares: Vec<String> = seen
            .iter()
            .map(|(c, l)| format!("{} {c}", l.name()))
            .collect();
        if missing > 0 {
            shares.push(format!("no hand {missing}"));
        }
        out.push(format!(
            "weak hold: `{}` held {:.2}-{:.2} s ({n} frames) was classified {}; p({}) median {:.2}",
            label.name(),
            ph.t_start,
            ph.t_end,
            shares.join(", "),
            label.name(),
            p_label[n / 2]
        ));
    }
    out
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
#[allow(clippy::too_many_arguments)] // the session's parts, each from another source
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
            exp_t
                .iter()
                .map(|t| t.keyword())
                .collect::<Vec<_>>()
                .join(" "),
            got_t
                .iter()
                .map(|t| t.keyword())
                .collect::<Vec<_>>()
                .join(" ")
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
    SessionOutcome {
        index,
        script: script.to_string(),
        expected: exp_t,
        got: got_t,
        problems,
        latencies,
        deviations,
        frames: 0,
    }
}

/// How the evaluation's sessions differ from the synthesizer's defaults.
#[derive(Clone, Copy, Debug, Default)]
pub struct EvalVariant {
    /// What a webcam across the table sees instead of workspace landmarks.
    pub webcam: Option<Webcam>,
    /// Landmark jitter (σ per coordinate, metres) instead of the default
    /// ([`crate::handmodel::Noise::TYPICAL`], 2 mm); outliers unchanged.
    pub jitter: Option<f64>,
}

impl EvalVariant {
    fn apply(&self, cfg: &mut SessionConfig) {
        cfg.webcam = self.webcam;
        if let Some(j) = self.jitter {
            cfg.noise.jitter = j;
        }
    }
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
    variant: &EvalVariant,
) -> Result<SessionOutcome, Error> {
    let script = random_script(seed, i);
    let mut expected = gesturec::language::lexer::lex(&script)?;
    if variant.webcam.is_some() {
        for t in &mut expected {
            t.payload = Payload::None;
        }
    }
    let mut buf: Vec<u8> = Vec::new();
    let mut cfg = SessionConfig::new(seed.wrapping_mul(1_000_003).wrapping_add(i));
    variant.apply(&mut cfg);
    let rep = synth_session_from_script(&script, Some(scene), &cfg, &mut buf)?;
    let out = tokens_from_reader(&buf[..], &format!("session {i}"), clf, opts)?;
    let mut o = compare(
        i,
        &script,
        &expected,
        &rep.tokens,
        &out.tokens,
        &out.emitted_at,
        scene,
        tol,
    );
    if !o.exact() {
        let mut frames: Vec<FrameProbs> = Vec::new();
        classify_reader(&buf[..], &format!("session {i}"), clf, opts, |c| {
            frames.push((c.frame.t, c.probs.to_vec()));
        })?;
        o.problems.extend(weak_holds(&rep.phases, &frames));
        for (k, _) in spurious(&out.tokens, &rep.phases) {
            let t = &out.tokens[k];
            o.problems.push(format!(
                "token {k} `{}` at {} came from {}",
                t.terminal.keyword(),
                t.span.describe(),
                describe_context(&t.span, &rep.phases)
            ));
        }
    }
    o.frames = out.report.frames_read;
    Ok(o)
}

/// A token with what the synthesized person was doing when it was decided.
pub type TracedToken = (Token, Option<Phase>);

/// Tokens emitted on `seconds` of synthetic idle and thinking motion (each is a false token).
/// Each token comes with what the synthesized person was doing at the time.
pub fn eval_idle(
    seed: u64,
    seconds: f64,
    clf: &mut dyn PoseClassifier,
    opts: &PipelineOptions,
    variant: &EvalVariant,
) -> Result<(Vec<TracedToken>, u64), Error> {
    let mut buf: Vec<u8> = Vec::new();
    let mut cfg = SessionConfig::new(seed);
    variant.apply(&mut cfg);
    let rep = synth_idle(seconds, &cfg, &mut buf)?;
    let out = tokens_from_reader(&buf[..], "idle", clf, opts)?;
    let toks = out.tokens.into_iter().map(|t| {
        let ph = phase_of(&t.span, &rep.phases);
        (t, ph)
    });
    Ok((toks.collect(), out.report.frames_read))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A phase from `a` to `b` seconds at 30 fps.
    fn phase_span(phase: Phase, a: f64, b: f64) -> PhaseSpan {
        PhaseSpan {
            phase,
            frame_start: (a * 30.0) as u64,
            frame_end: (b * 30.0) as u64,
            t_start: a,
            t_end: b,
        }
    }

    #[test]
    fn holds_the_model_mostly_missed_are_named() {
        let ph = phase_span;
        let p = |l: PoseLabel, v: f32| {
            let mut x = [0.0f32; PoseLabel::COUNT];
            x[PoseLabel::None.index()] = 1.0 - v;
            x[l.index()] = v;
            x
        };
        let phases = vec![
            ph(Phase::Hold(PoseLabel::Point), 0.0, 0.9),
            ph(Phase::Rest, 1.0, 1.9),
            ph(Phase::Hold(PoseLabel::Fist), 2.0, 2.9),
        ];
        let mut frames: Vec<FrameProbs> = Vec::new();
        for k in 0..30 {
            let t = k as f64 / 10.0;
            let hands = match k {
                // The point: seen in 4 of 10 frames (a second hand's `none` does not hide it),
                // 4 frames of pinch, 2 of no hand.
                0..=3 => vec![p(PoseLabel::None, 1.0), p(PoseLabel::Point, 0.9)],
                4..=7 => vec![p(PoseLabel::Pinch, 0.8)],
                8 | 9 => vec![],
                // Resting: not a hold.
                10..=19 => vec![p(PoseLabel::None, 1.0)],
                // The fist: seen in 6 of 10 frames, not weak.
                20..=25 => vec![p(PoseLabel::Fist, 0.9)],
                _ => vec![p(PoseLabel::None, 1.0)],
            };
            frames.push((t, hands));
        }
        let w = weak_holds(&phases, &frames);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains(
                "`point` held 0.00-0.90 s (10 frames) was classified point 4, pinch 4, no hand 2"
            ),
            "{}",
            w[0]
        );
        assert!(w[0].contains("p(point) median 0.00"), "{}", w[0]);
        // Every fist frame missed: the fist hold is named too.
        for f in frames.iter_mut().skip(20).take(6) {
            f.1 = vec![p(PoseLabel::None, 1.0)];
        }
        let w = weak_holds(&phases, &frames);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[1].contains("`fist`") && w[1].contains("none 10"),
            "{}",
            w[1]
        );
    }

    #[test]
    fn spurious_tokens_are_traced_to_what_the_person_did() {
        use gesturec::hands::pose::PoseLabel;
        let span = |a: f64, b: f64| Span::Session {
            frame_start: (a * 30.0) as u64,
            frame_end: (b * 30.0) as u64,
            t_start: a,
            t_end: b,
        };
        let ph = phase_span;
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
        assert_eq!(
            describe_context(&got[2].span, &phases),
            "a transition from a held point pose to a thinking hand"
        );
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
            assert!(gesturec::parse_script(&s).is_ok(), "{s}");
            all.push_str(&s);
        }
        for kw in [
            "loop", "palm", "branch", "pinch", "yes", "no", "undo", "end", "point @", "point (",
        ] {
            assert!(all.contains(kw), "{kw} missing");
        }
    }
}
