//! The dwell filter: per-hand label probabilities to gesture tokens.
//!
//! Takes: per frame, for every tracked hand (see `track`), its landmarks and
//! the classifier's probability row ([`PoseLabel::COUNT`] values).
//! Gives: [`Emitted`] tokens. A token is emitted when one label's windowed
//! probability (the mean over the last [`DwellConfig::window`] seconds) stays
//! at or above [`DwellConfig::threshold`] for [`DwellConfig::dwell`] seconds;
//! the hand re-arms for that label only after it left the pose (windowed
//! probability below [`DwellConfig::release`], another label stable, or the
//! track ended). Brief poses and in-between shapes emit nothing. Two hands in
//! `palm` at once give TEN, two `fist` UNDO (never also the one-hand tokens).
//! Payloads are measured over the stable window with trimmed means (the middle
//! half of the values, robust to outlier landmarks): the pointing ray
//! (origin landmark 5, direction 7 − 5), the palm centre on the table (x, y),
//! the pinch width (landmarks 4 to 8) — in workspace frames only.
//! Must never: use handedness labels, assume a metric scale for image frames
//! (their tokens carry no payload, warned once, W0701), or grow its memory with
//! the session's length (windows are bounded by time and by [`MAX_SAMPLES`]).

use crate::diagnostics::{Diagnostic, Diagnostics};
use crate::hands::landmarks::{FrameKind, Landmarks, INDEX_DIP, INDEX_MCP, INDEX_TIP, THUMB_TIP};
use crate::hands::pose::PoseLabel;
use crate::language::token::{Deixis, Payload, Span, Terminal, Token};
use crate::util::{median, trimmed_mean};
use crate::world::geometry;
use std::collections::VecDeque;

/// Most payload samples kept per stable window (a window longer than this
/// many frames uses its first `MAX_SAMPLES` frames for the payload).
pub const MAX_SAMPLES: usize = 2048;

/// A hand unseen for longer than this (seconds) cannot be the second hand of TEN / UNDO.
pub const PARTNER_GAP: f64 = 0.2;

/// Options of the dwell filter (all have CLI flags; defaults in `docs/session.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct DwellConfig {
    /// Smoothing window, seconds: the windowed probability is the mean over it.
    pub window: f64,
    /// A label is stable while its windowed probability is at least this
    /// (workspace and camera frames).
    pub threshold: f64,
    /// The same for image frames (a webcam through MediaPipe): their
    /// foreshortened views leave the classifier less sure of a held pose, and
    /// their tokens carry no payload that an earlier start could bias.
    pub image_threshold: f64,
    /// How long a label must stay stable before its token is emitted, seconds.
    pub dwell: f64,
    /// After a token, the hand re-arms for that label when its windowed
    /// probability falls below this (or another label becomes stable).
    pub release: f64,
    /// The shortest absence from a pose, seconds, after which the same pose
    /// held again is a new token. Only the frames that show no pose count (a
    /// relaxed or in-between hand): a flick to another pose that gives no
    /// token pauses the clock, and a pose interrupted for less and held again
    /// continues the token already given, as a brief pose gives no token. 0:
    /// the first frame out of the pose (or with another pose stable) re-arms.
    pub rearm: f64,
    /// Fewest frames in a stable window.
    pub min_frames: usize,
    /// Detect TEN (two palms) and UNDO (two fists).
    pub two_hand: bool,
    /// How long a hand's stable palm or fist waits for another visible hand to
    /// make the same pose (then TEN or UNDO instead of PALM or END), seconds.
    pub pair_wait: f64,
    /// The second hand of TEN / UNDO: while one hand's palm or fist waits for a partner,
    /// another hand whose windowed probability of the same pose is its largest and at
    /// least this, and has stayed at or above `release` (no other pose stable) for
    /// `dwell` seconds, is that partner even if it never became stable on its own. Two
    /// hands making one gesture together are more likely than either hand alone, and a
    /// second hand caught between shapes (a loose fist) otherwise turns UNDO into END.
    pub pair_threshold: f64,
}

impl Default for DwellConfig {
    fn default() -> Self {
        DwellConfig {
            window: 0.2,
            threshold: 0.6,
            image_threshold: 0.55,
            dwell: 0.3,
            release: 0.3,
            rearm: 0.05,
            min_frames: 3,
            two_hand: true,
            pair_wait: 0.3,
            pair_threshold: 0.5,
        }
    }
}

impl DwellConfig {
    /// The stability threshold for frames of `kind` (`image_threshold` for image frames).
    pub fn threshold_for(&self, kind: FrameKind) -> f64 {
        if kind == FrameKind::Image {
            self.image_threshold
        } else {
            self.threshold
        }
    }

    /// Checks the options; the error says which one is wrong (E0700).
    pub fn validate(&self) -> Result<(), Diagnostic> {
        let bad = |what: String| {
            Err(Diagnostic::unlocated(
                "E0700",
                crate::diagnostics::Severity::Error,
                format!("invalid dwell option: {what}"),
            )
            .with_help("see `gesturec tokens --help` and docs/session.md for the ranges"))
        };
        if !(self.window.is_finite() && self.window >= 0.0) {
            return bad(format!("window {} s (must be >= 0)", self.window));
        }
        if !(self.threshold > 0.5 && self.threshold <= 1.0) {
            return bad(format!(
                "threshold {} (must be in (0.5, 1], so that one label at most is stable)",
                self.threshold
            ));
        }
        if !(self.image_threshold > 0.5 && self.image_threshold <= 1.0) {
            return bad(format!(
                "image threshold {} (must be in (0.5, 1], so that one label at most is stable)",
                self.image_threshold
            ));
        }
        if !(self.dwell.is_finite() && self.dwell >= 0.0) {
            return bad(format!("dwell {} s (must be >= 0)", self.dwell));
        }
        if !(self.release >= 0.0
            && self.release <= self.threshold
            && self.release <= self.image_threshold)
        {
            return bad(format!(
                "release {} (must be in [0, threshold] and [0, image threshold])",
                self.release
            ));
        }
        if !(self.rearm.is_finite() && self.rearm >= 0.0) {
            return bad(format!("rearm {} s (must be >= 0)", self.rearm));
        }
        if !(self.pair_wait.is_finite() && self.pair_wait >= 0.0) {
            return bad(format!("pair wait {} s (must be >= 0)", self.pair_wait));
        }
        if !(self.pair_threshold > 0.0
            && self.pair_threshold >= self.release
            && self.pair_threshold <= self.threshold
            && self.pair_threshold <= self.image_threshold)
        {
            return bad(format!(
                "pair threshold {} (must be in (0, threshold] and (0, image threshold], and at least release)",
                self.pair_threshold
            ));
        }
        Ok(())
    }
}

/// One hand in one frame, as the dwell filter sees it.
#[derive(Clone, Copy, Debug)]
pub struct HandInput<'a> {
    /// Track uid (never reused; from `track`).
    pub uid: u64,
    pub landmarks: &'a Landmarks,
    /// [`PoseLabel::COUNT`] probabilities in label order.
    pub probs: &'a [f32],
}

/// A token and when (frame time and index) the filter emitted it.
#[derive(Clone, Debug, PartialEq)]
pub struct Emitted {
    pub token: Token,
    /// Time of the frame at which the token was decided.
    pub at_t: f64,
    pub at_frame: u64,
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    origin: [f64; 3],
    dir: [f64; 3],
    centre: [f64; 2],
    width: f64,
}

#[derive(Clone, Debug)]
enum State {
    Armed,
    Holding {
        label: PoseLabel,
        since_t: f64,
        since_frame: u64,
    },
    /// Stable palm/fist waiting for a second hand.
    Pending {
        label: PoseLabel,
        token: Token,
        deadline: f64,
        at_t: f64,
        at_frame: u64,
    },
    Fired {
        label: PoseLabel,
    },
}

#[derive(Clone, Debug)]
struct HandState {
    uid: u64,
    window: VecDeque<(f64, [f32; PoseLabel::COUNT])>,
    sums: [f64; PoseLabel::COUNT],
    means: [f64; PoseLabel::COUNT],
    state: State,
    samples: Vec<Sample>,
    /// Time of the last frame this hand was seen in.
    last_seen: f64,
    /// The palm or fist this hand shows at least weakly and since when (time, frame):
    /// what makes it the second hand of TEN / UNDO ([`DwellConfig::pair_threshold`]).
    weak: Option<(PoseLabel, f64, u64)>,
    /// The label of this hand's last token and whether the hand has been out of
    /// it for `rearm` seconds since (only then is that label held again a new token).
    last: Option<LastToken>,
}

#[derive(Clone, Copy, Debug)]
struct LastToken {
    label: PoseLabel,
    /// Seconds out of the pose in the current absence, counting only the frames
    /// in which no other pose is stable (a flick to another pose that gives no
    /// token pauses the clock); `None` while the pose is present.
    absent: Option<Absence>,
    /// The hand was out of the pose, with no other pose shown, for at least
    /// `rearm` seconds of one absence.
    rearmed: bool,
}

#[derive(Clone, Copy, Debug)]
struct Absence {
    /// Seconds counted so far.
    counted: f64,
    /// Time of the previous frame of this absence when it counted (not paused).
    prev: Option<f64>,
}

/// What a frame says about the last token's pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Presence {
    /// Its windowed probability is at least `release` and no other pose is stable.
    Present,
    /// Another pose is stable (a flick, unless it becomes a token).
    Other,
    /// Neither: the hand shows no pose (relaxed, in between).
    Away,
}

impl LastToken {
    fn new(label: PoseLabel) -> LastToken {
        LastToken {
            label,
            absent: None,
            rearmed: false,
        }
    }

    /// Follows the presence of the label. With `rearm` 0 the first frame out of
    /// the pose re-arms (whether another pose is stable or none is).
    fn observe(&mut self, t: f64, presence: Presence, rearm: f64) {
        if presence == Presence::Present {
            self.absent = None;
            return;
        }
        if rearm <= 0.0 {
            self.rearmed = true;
            return;
        }
        let a = self.absent.get_or_insert(Absence {
            counted: 0.0,
            prev: None,
        });
        match presence {
            Presence::Away => {
                if let Some(p) = a.prev {
                    a.counted += (t - p).max(0.0);
                }
                a.prev = Some(t);
                if a.counted + 1e-9 >= rearm {
                    self.rearmed = true;
                }
            }
            _ => a.prev = None,
        }
    }
}

impl HandState {
    fn new(uid: u64) -> HandState {
        HandState {
            uid,
            window: VecDeque::new(),
            sums: [0.0; PoseLabel::COUNT],
            means: [0.0; PoseLabel::COUNT],
            state: State::Armed,
            samples: Vec::new(),
            last_seen: f64::NEG_INFINITY,
            last: None,
            weak: None,
        }
    }

    fn push_probs(&mut self, t: f64, window: f64, probs: &[f32]) {
        let mut row = [0.0f32; PoseLabel::COUNT];
        for (r, p) in row.iter_mut().zip(probs) {
            *r = if p.is_finite() { *p } else { 0.0 };
        }
        for (s, p) in self.sums.iter_mut().zip(row.iter()) {
            *s += f64::from(*p);
        }
        self.window.push_back((t, row));
        while let Some((t0, old)) = self.window.front() {
            if t - *t0 > window + 1e-9 && self.window.len() > 1 {
                for (s, p) in self.sums.iter_mut().zip(old.iter()) {
                    *s -= f64::from(*p);
                }
                self.window.pop_front();
            } else {
                break;
            }
        }
        let n = self.window.len().max(1) as f64;
        for (m, s) in self.means.iter_mut().zip(self.sums.iter()) {
            *m = *s / n;
        }
    }

    /// The non-`none` label with the highest windowed probability.
    fn best(&self) -> (PoseLabel, f64) {
        let mut best = (PoseLabel::Point, f64::MIN);
        for l in PoseLabel::ALL.iter().skip(1) {
            let m = self.means[l.index()];
            if m > best.1 {
                best = (*l, m);
            }
        }
        best
    }
}

/// Where one hand is in the dwell filter ([`DwellFilter::progress`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// No label stable.
    Armed,
    /// A label is stable; its dwell time runs.
    Holding,
    /// A stable palm or fist waits for a second hand.
    Pending,
    /// The label's token was given; the hand must leave the pose first.
    Fired,
}

/// A hand's dwell progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandProgress {
    pub phase: Phase,
    /// The label held (Holding, Pending, Fired).
    pub label: Option<PoseLabel>,
    /// Held time over the dwell time, 0..1 (1 once decided).
    pub progress: f64,
    /// The best non-`none` label's windowed probability, and that label.
    pub windowed: f64,
    pub best: PoseLabel,
}

/// The dwell filter over all hands of a session.
#[derive(Debug)]
pub struct DwellFilter {
    cfg: DwellConfig,
    kind: FrameKind,
    hands: Vec<HandState>,
    /// Tokens decided but held back while an earlier pending palm/fist waits.
    held: Vec<Emitted>,
    warnings: Diagnostics,
    warned_image: bool,
    /// The slot of each hand of the current frame (reused: no allocation per frame).
    slots: Vec<usize>,
}

fn round(x: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    let r = (x * f).round() / f;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

fn sample(lm: &Landmarks) -> Sample {
    let o = lm[INDEX_MCP];
    let d = [
        lm[INDEX_DIP][0] - o[0],
        lm[INDEX_DIP][1] - o[1],
        lm[INDEX_DIP][2] - o[2],
    ];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let dir = if n > 0.0 {
        [d[0] / n, d[1] / n, d[2] / n]
    } else {
        [0.0; 3]
    };
    let mut c = [0.0; 2];
    for p in lm {
        c[0] += p[0] / 21.0;
        c[1] += p[1] / 21.0;
    }
    let w = lm[THUMB_TIP];
    let i = lm[INDEX_TIP];
    let width = ((w[0] - i[0]).powi(2) + (w[1] - i[1]).powi(2) + (w[2] - i[2]).powi(2)).sqrt();
    Sample {
        origin: o,
        dir,
        centre: c,
        width,
    }
}

/// The trimmed mean of one measured quantity over `samples`.
fn column(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> f64 {
    let mut v: Vec<f64> = samples.iter().map(f).collect();
    trimmed_mean(&mut v)
}

/// Fewest samples for which [`settled_aim`] looks for the hand still turning in.
const SETTLE_MIN_SAMPLES: usize = 6;
/// A sample is off the settled aim when its direction is more than this many times the
/// newest half's median deviation away from that half's aim ...
const SETTLE_SPREAD_FACTOR: f64 = 3.0;
/// ... and more than this (radians, 1.5°) whatever the jitter.
const SETTLE_MIN_ANGLE: f64 = 0.026;

/// The samples of a pointing hold taken once the hand has settled on its aim.
///
/// The pose is often recognised while the arm is still turning the finger onto the
/// target (the shape is a point before the aim is), so the stable window can open with
/// frames whose rays sweep in from elsewhere: 4 of 10 frames tens of centimetres off on
/// the table in synthesized sessions, more than a trimmed mean can absorb. The aim of the
/// newest half of the window (component-wise trimmed means) is taken as the settled one; the
/// samples are kept from the first one within `SETTLE_SPREAD_FACTOR` times the newest
/// half's median deviation of it (at least [`SETTLE_MIN_ANGLE`]); later outliers are left
/// to the trimmed means. Fewer than [`SETTLE_MIN_SAMPLES`] samples: all of them; too few
/// left: the newest half. On 1,200 synthesized sessions (`eval-tokens --seed 1..6`) this
/// took the table-point rays more than 4 cm off from 8 to 2 (`docs/session.md`).
fn settled_aim(samples: &[Sample]) -> Vec<Sample> {
    let n = samples.len();
    if n < SETTLE_MIN_SAMPLES {
        return samples.to_vec();
    }
    let newest = &samples[n / 2..];
    let mut v: Vec<f64> = Vec::with_capacity(newest.len());
    let mut aim = [0.0; 3];
    for (k, a) in aim.iter_mut().enumerate() {
        v.clear();
        v.extend(newest.iter().map(|s| s.dir[k]));
        *a = trimmed_mean(&mut v);
    }
    let Some(aim) = geometry::normalise(aim) else {
        return newest.to_vec();
    };
    let off = |s: &Sample| {
        let c = s.dir[0] * aim[0] + s.dir[1] * aim[1] + s.dir[2] * aim[2];
        c.clamp(-1.0, 1.0).acos()
    };
    v.clear();
    v.extend(newest.iter().map(off));
    let limit = (SETTLE_SPREAD_FACTOR * median(&mut v)).max(SETTLE_MIN_ANGLE);
    let kept: Vec<Sample> = match samples.iter().position(|s| off(s) <= limit) {
        Some(first) => samples[first..].to_vec(),
        None => Vec::new(),
    };
    if kept.len() < newest.len().min(3) {
        newest.to_vec()
    } else {
        kept
    }
}

/// The payload of `label` measured over `samples` (component-wise trimmed means; a
/// pointing ray over the samples after the aim settled, [`settled_aim`]).
fn payload(label: PoseLabel, samples: &[Sample]) -> Payload {
    let col = |f: &dyn Fn(&Sample) -> f64| column(samples, f);
    match label {
        PoseLabel::Point => {
            let samples = settled_aim(samples);
            let col = |f: &dyn Fn(&Sample) -> f64| column(&samples, f);
            let origin = [
                col(&|s| s.origin[0]),
                col(&|s| s.origin[1]),
                col(&|s| s.origin[2]),
            ];
            let d = [col(&|s| s.dir[0]), col(&|s| s.dir[1]), col(&|s| s.dir[2])];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if n <= 1e-12 {
                return Payload::None;
            }
            Payload::Deixis {
                deixis: Deixis::Ray {
                    origin: origin.map(|x| round(x, 4)),
                    direction: [round(d[0] / n, 4), round(d[1] / n, 4), round(d[2] / n, 4)],
                },
            }
        }
        PoseLabel::Palm => {
            // A position, not a direction: the mean of 21 landmarks has little jitter, but
            // the hand may still be moving in when the label becomes stable, so the
            // settled later half of the window is used.
            let settled = &samples[samples.len() / 2..];
            let (x, y) = (
                column(settled, |s| s.centre[0]),
                column(settled, |s| s.centre[1]),
            );
            Payload::Deixis {
                deixis: Deixis::Table {
                    x: round(x, 4),
                    y: round(y, 4),
                },
            }
        }
        PoseLabel::Pinch => Payload::Width {
            metres: round(col(&|s| s.width), 4),
        },
        _ => Payload::None,
    }
}

fn pair_terminal(label: PoseLabel) -> Option<Terminal> {
    match label {
        PoseLabel::Palm => Some(Terminal::Ten),
        PoseLabel::Fist => Some(Terminal::Undo),
        _ => None,
    }
}

impl DwellFilter {
    /// A filter for a session whose frames are of `kind` (image frames: no payloads).
    pub fn new(cfg: DwellConfig, kind: FrameKind) -> DwellFilter {
        DwellFilter {
            cfg,
            kind,
            hands: Vec::new(),
            held: Vec::new(),
            warnings: Diagnostics::default(),
            warned_image: false,
            slots: Vec::new(),
        }
    }

    /// The windowed probability at which a label is stable in this session's frames.
    pub fn threshold(&self) -> f64 {
        self.cfg.threshold_for(self.kind)
    }

    pub fn config(&self) -> &DwellConfig {
        &self.cfg
    }

    fn slot(&mut self, uid: u64) -> usize {
        if let Some(i) = self.hands.iter().position(|h| h.uid == uid) {
            return i;
        }
        self.hands.push(HandState::new(uid));
        self.hands.len() - 1
    }

    /// Where the hand of track `uid` stands (for live feedback), if it is known.
    pub fn progress(&self, uid: u64) -> Option<HandProgress> {
        let h = self.hands.iter().find(|h| h.uid == uid)?;
        let (best, p) = h.best();
        Some(match h.state {
            State::Armed => HandProgress {
                phase: Phase::Armed,
                label: None,
                progress: 0.0,
                windowed: p,
                best,
            },
            State::Holding { label, since_t, .. } => {
                let held = h.last_seen - since_t;
                let progress = if self.cfg.dwell > 0.0 {
                    (held / self.cfg.dwell).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                HandProgress {
                    phase: Phase::Holding,
                    label: Some(label),
                    progress,
                    windowed: p,
                    best,
                }
            }
            State::Pending { label, .. } => HandProgress {
                phase: Phase::Pending,
                label: Some(label),
                progress: 1.0,
                windowed: p,
                best,
            },
            State::Fired { label } => HandProgress {
                phase: Phase::Fired,
                label: Some(label),
                progress: 1.0,
                windowed: p,
                best,
            },
        })
    }

    /// Feeds one frame: `ended` are track uids that ended before this frame,
    /// `hands` the hands seen in it. Appends decided tokens to `out`, in the
    /// order in which their poses became stable.
    pub fn push_frame(
        &mut self,
        frame: u64,
        t: f64,
        ended: &[u64],
        hands: &[HandInput<'_>],
        out: &mut Vec<Emitted>,
    ) {
        // Ended tracks: a pending palm/fist is emitted alone; other state is dropped.
        for uid in ended {
            if let Some(i) = self.hands.iter().position(|h| h.uid == *uid) {
                let h = self.hands.remove(i);
                if let State::Pending {
                    token,
                    at_t,
                    at_frame,
                    ..
                } = h.state
                {
                    self.held.push(Emitted {
                        token,
                        at_t,
                        at_frame,
                    });
                }
            }
        }
        let mut slots = std::mem::take(&mut self.slots);
        slots.clear();
        for hi in hands {
            let i = self.slot(hi.uid);
            self.hands[i].push_probs(t, self.cfg.window, hi.probs);
            self.hands[i].last_seen = t;
            slots.push(i);
        }
        for (hi, &i) in hands.iter().zip(&slots) {
            self.step(i, frame, t, hi.landmarks);
        }
        self.slots = slots;
        self.resolve_pairs(frame, t);
        self.release(out);
    }

    fn step(&mut self, i: usize, frame: u64, t: f64, lm: &Landmarks) {
        let cfg = self.cfg.clone();
        let (best, pbest) = self.hands[i].best();
        let stable = pbest >= self.threshold();
        let h = &mut self.hands[i];
        h.weak = match h.weak {
            Some(w @ (l, ..)) if h.means[l.index()] >= cfg.release && !(stable && best != l) => {
                Some(w)
            }
            _ => (pair_terminal(best).is_some() && pbest >= cfg.pair_threshold)
                .then_some((best, t, frame)),
        };
        if let Some(last) = &mut h.last {
            // Present: not left by the re-arm rule below (so `rearm` 0 is that rule).
            let l = last.label;
            let presence = if stable && best != l {
                Presence::Other
            } else if h.means[l.index()] >= cfg.release {
                Presence::Present
            } else {
                Presence::Away
            };
            last.observe(t, presence, cfg.rearm);
        }
        if let State::Fired { label } = h.state {
            let left = h.means[label.index()] < cfg.release || (stable && best != label);
            if left {
                h.state = State::Armed;
            } else {
                return;
            }
        }
        if matches!(h.state, State::Pending { .. }) {
            return;
        }
        if !stable {
            h.state = State::Armed;
            h.samples.clear();
            return;
        }
        let (since_t, since_frame) = match h.state {
            State::Holding {
                label,
                since_t,
                since_frame,
            } if label == best => (since_t, since_frame),
            _ => {
                h.samples.clear();
                h.state = State::Holding {
                    label: best,
                    since_t: t,
                    since_frame: frame,
                };
                (t, frame)
            }
        };
        if h.samples.len() < MAX_SAMPLES {
            h.samples.push(sample(lm));
        }
        if t - since_t + 1e-9 < cfg.dwell || h.samples.len() < cfg.min_frames.max(1) {
            return;
        }
        // Stable for the dwell time: decide.
        let Some(terminal) = best.terminal() else {
            return;
        };
        if matches!(h.last, Some(l) if l.label == best && !l.rearmed) {
            // The pose of the last token, back after absences shorter than `rearm`:
            // the same held pose, not a new token.
            h.samples.clear();
            h.state = State::Fired { label: best };
            return;
        }
        h.last = Some(LastToken::new(best));
        let payload = if self.kind == FrameKind::Workspace {
            payload(best, &h.samples)
        } else {
            if !self.warned_image
                && matches!(best, PoseLabel::Point | PoseLabel::Palm | PoseLabel::Pinch)
            {
                self.warned_image = true;
                self.warnings.push(
                    Diagnostic::warning(
                        "W0701",
                        "image-frame session: point, palm and pinch tokens carry no payload (no metric rays, table points or widths)",
                        Span::Session { frame_start: since_frame, frame_end: frame, t_start: since_t, t_end: t },
                        "first such token",
                    )
                    .with_help("for metric payloads give a gesturec-session in the workspace or camera frame (docs/session.md)"),
                );
            }
            Payload::None
        };
        let h = &mut self.hands[i];
        let span = Span::Session {
            frame_start: since_frame,
            frame_end: frame,
            t_start: since_t,
            t_end: t,
        };
        let token = Token::with_payload(terminal, payload, span);
        h.samples.clear();
        let uid = h.uid;
        let wait = cfg.two_hand && pair_terminal(best).is_some() && self.partner(uid, best, t);
        let h = &mut self.hands[i];
        if wait {
            h.state = State::Pending {
                label: best,
                token,
                deadline: t + cfg.pair_wait,
                at_t: t,
                at_frame: frame,
            };
        } else {
            h.state = State::Fired { label: best };
            self.held.push(Emitted {
                token,
                at_t: t,
                at_frame: frame,
            });
        }
    }

    /// Whether another hand, seen within [`PARTNER_GAP`] seconds and not done
    /// with `label`, could still join hand `uid` in a two-hand pose.
    fn partner(&self, uid: u64, label: PoseLabel, t: f64) -> bool {
        self.hands.iter().any(|o| {
            o.uid != uid
                && t - o.last_seen <= PARTNER_GAP
                && !matches!(o.state, State::Fired { label: l } if l == label)
        })
    }

    fn resolve_pairs(&mut self, frame: u64, t: f64) {
        // Two hands pending the same pose: one two-hand token.
        loop {
            let mut found = None;
            'outer: for a in 0..self.hands.len() {
                if let State::Pending { label: la, .. } = self.hands[a].state {
                    for b in a + 1..self.hands.len() {
                        if let State::Pending { label: lb, .. } = self.hands[b].state {
                            if la == lb {
                                found = Some((a, b, la));
                                break 'outer;
                            }
                        }
                    }
                }
            }
            let Some((a, b, label)) = found else { break };
            let (ta, at_a) =
                match std::mem::replace(&mut self.hands[a].state, State::Fired { label }) {
                    State::Pending { token, at_t, .. } => (token, at_t),
                    _ => break,
                };
            let (tb, at_b) =
                match std::mem::replace(&mut self.hands[b].state, State::Fired { label }) {
                    State::Pending { token, at_t, .. } => (token, at_t),
                    _ => break,
                };
            let (at_t, at_frame) = match (ta.span, tb.span) {
                (_, Span::Session { frame_end, .. }) if at_b >= at_a => (at_b, frame_end),
                (Span::Session { frame_end, .. }, _) => (at_a, frame_end),
                _ => (at_a.max(at_b), 0),
            };
            self.push_pair(label, ta.span.to(tb.span), at_t, at_frame);
        }
        // A pending one and another hand showing the same pose weakly for the dwell time.
        while let Some((a, b, label, since_t, since_frame)) = self.weak_partner(t) {
            let State::Pending { token, .. } =
                std::mem::replace(&mut self.hands[a].state, State::Fired { label })
            else {
                break;
            };
            let h = &mut self.hands[b];
            h.state = State::Fired { label };
            h.samples.clear();
            h.last = Some(LastToken::new(label));
            let weak = Span::Session {
                frame_start: since_frame,
                frame_end: frame,
                t_start: since_t,
                t_end: t,
            };
            self.push_pair(label, token.span.to(weak), t, frame);
        }
        // Pending ones that waited long enough, or have no partner left: alone.
        let n = self.hands.len();
        for a in 0..n {
            let State::Pending {
                label, deadline, ..
            } = self.hands[a].state
            else {
                continue;
            };
            let uid = self.hands[a].uid;
            if t >= deadline - 1e-9 || !self.partner(uid, label, t) {
                if let State::Pending {
                    token,
                    at_t,
                    at_frame,
                    ..
                } = std::mem::replace(&mut self.hands[a].state, State::Fired { label })
                {
                    self.held.push(Emitted {
                        token,
                        at_t,
                        at_frame,
                    });
                }
            }
        }
    }

    /// Holds back the two-hand token (TEN / UNDO) of two hands in `label`.
    fn push_pair(&mut self, label: PoseLabel, span: Span, at_t: f64, at_frame: u64) {
        if let Some(term) = pair_terminal(label) {
            self.held.push(Emitted {
                token: Token::new(term, span),
                at_t,
                at_frame,
            });
        }
    }

    /// A hand pending a palm or fist and another hand, seen now, not pending and not done
    /// with that pose, that has shown it weakly for the dwell time
    /// ([`DwellConfig::pair_threshold`]): (pending, partner, label, since time, frame).
    fn weak_partner(&self, t: f64) -> Option<(usize, usize, PoseLabel, f64, u64)> {
        for (a, ha) in self.hands.iter().enumerate() {
            let State::Pending { label, .. } = ha.state else {
                continue;
            };
            for (b, hb) in self.hands.iter().enumerate() {
                if b == a || hb.last_seen < t - 1e-9 {
                    continue;
                }
                if matches!(hb.state, State::Pending { .. })
                    || matches!(hb.state, State::Fired { label: l } if l == label)
                {
                    continue;
                }
                if let Some((l, since_t, since_frame)) = hb.weak {
                    if l == label && t - since_t + 1e-9 >= self.cfg.dwell {
                        return Some((a, b, label, since_t, since_frame));
                    }
                }
            }
        }
        None
    }

    /// Releases held tokens, in the order their poses became stable, as far as
    /// no pending token that became stable earlier still waits.
    fn release(&mut self, out: &mut Vec<Emitted>) {
        if self.held.is_empty() {
            return;
        }
        let first_pending = self
            .hands
            .iter()
            .filter_map(|h| match &h.state {
                State::Pending { token, .. } => Some(span_end(&token.span)),
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        self.held
            .sort_by(|a, b| span_end(&a.token.span).total_cmp(&span_end(&b.token.span)));
        let k = self
            .held
            .iter()
            .take_while(|e| span_end(&e.token.span) <= first_pending)
            .count();
        out.extend(self.held.drain(..k));
    }

    /// Ends the session: every pending token is emitted; returns the warnings.
    pub fn finish(&mut self, out: &mut Vec<Emitted>) -> Diagnostics {
        for h in &mut self.hands {
            if let State::Pending { label, .. } = h.state {
                if let State::Pending {
                    token,
                    at_t,
                    at_frame,
                    ..
                } = std::mem::replace(&mut h.state, State::Fired { label })
                {
                    self.held.push(Emitted {
                        token,
                        at_t,
                        at_frame,
                    });
                }
            }
        }
        self.release(out);
        std::mem::take(&mut self.warnings)
    }
}

fn span_end(s: &Span) -> f64 {
    match s {
        Span::Session { t_end, .. } => *t_end,
        Span::Script { end, .. } => *end as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0 / 30.0;

    fn onehot(l: PoseLabel, p: f32) -> Vec<f32> {
        let mut v = vec![(1.0 - p) / 11.0; PoseLabel::COUNT];
        v[l.index()] = p;
        v
    }

    fn lm() -> Landmarks {
        let mut lm = [[0.0; 3]; 21];
        lm[INDEX_MCP] = [0.1, 0.2, 0.3];
        lm[INDEX_DIP] = [0.1, 0.2 + 0.04, 0.3 - 0.03];
        lm[THUMB_TIP] = [0.0, 0.0, 0.0];
        lm[INDEX_TIP] = [0.05, 0.0, 0.0];
        lm
    }

    /// Runs one hand (uid 0) through `labels` (one per frame) and returns the terminals.
    fn run(labels: &[(PoseLabel, usize)]) -> Vec<Emitted> {
        run_with(DwellConfig::default(), labels)
    }

    fn run_with(cfg: DwellConfig, labels: &[(PoseLabel, usize)]) -> Vec<Emitted> {
        let mut f = DwellFilter::new(cfg, FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        let mut frame = 0u64;
        for (label, n) in labels {
            for _ in 0..*n {
                let p = onehot(*label, 0.95);
                f.push_frame(
                    frame,
                    frame as f64 * DT,
                    &[],
                    &[HandInput {
                        uid: 0,
                        landmarks: &l,
                        probs: &p,
                    }],
                    &mut out,
                );
                frame += 1;
            }
        }
        f.finish(&mut out);
        out
    }

    /// The re-arm rule before continuation: any frame out of the pose re-arms.
    fn former_rule() -> DwellConfig {
        DwellConfig {
            rearm: 0.0,
            ..Default::default()
        }
    }

    fn terms(e: &[Emitted]) -> Vec<Terminal> {
        e.iter().map(|e| e.token.terminal).collect()
    }

    use PoseLabel as L;

    #[test]
    fn brief_pose_gives_nothing() {
        assert!(run(&[(L::None, 10), (L::Point, 5), (L::None, 10)]).is_empty());
    }

    #[test]
    fn stable_pose_gives_one_token_and_longer_hold_still_one() {
        assert_eq!(
            terms(&run(&[(L::None, 5), (L::Two, 20), (L::None, 5)])),
            vec![Terminal::Two]
        );
        assert_eq!(
            terms(&run(&[(L::None, 5), (L::Two, 200), (L::None, 5)])),
            vec![Terminal::Two]
        );
    }

    #[test]
    fn leave_and_come_back_gives_a_second_token() {
        let e = run(&[(L::Ily, 20), (L::None, 16), (L::Ily, 20)]);
        assert_eq!(terms(&e), vec![Terminal::Loop, Terminal::Loop]);
        // A one-frame dropout of the probability does not re-arm.
        let e = run(&[(L::Ily, 20), (L::None, 1), (L::Ily, 20)]);
        assert_eq!(terms(&e), vec![Terminal::Loop]);
    }

    #[test]
    fn a_flick_shorter_than_rearm_continues_the_held_pose() {
        // A real phone video: a palm held, a 0.2 s fist flick, the palm held again. The
        // flick is too brief for END; with `rearm` 0.2 s the palm after it is the same
        // palm, with `rearm` 0 (the former rule) a new one.
        let video = [
            (L::Palm, 28),
            (L::Fist, 7),
            (L::Palm, 5),
            (L::Fist, 6),
            (L::Palm, 60),
        ];
        let rearm = DwellConfig {
            rearm: 0.2,
            ..Default::default()
        };
        assert_eq!(
            terms(&run_with(rearm.clone(), &video)),
            vec![Terminal::Palm]
        );
        assert_eq!(
            terms(&run_with(former_rule(), &video)),
            vec![Terminal::Palm, Terminal::Palm]
        );
        // Another token in between: the same pose again is a new token at once.
        let e = run_with(
            rearm.clone(),
            &[(L::Palm, 20), (L::Fist, 12), (L::Palm, 20)],
        );
        assert_eq!(
            terms(&e),
            vec![Terminal::Palm, Terminal::End, Terminal::Palm]
        );
        // Away longer than `rearm`: a new token.
        let e = run_with(
            rearm.clone(),
            &[(L::Palm, 20), (L::None, 16), (L::Palm, 20)],
        );
        assert_eq!(terms(&e), vec![Terminal::Palm, Terminal::Palm]);
    }

    #[test]
    fn image_frames_use_the_image_threshold() {
        // A fist held at a windowed probability of 0.58: stable in image frames
        // (threshold 0.55 by default), not in workspace frames (0.6).
        let fist = |kind: FrameKind| {
            let mut f = DwellFilter::new(DwellConfig::default(), kind);
            let (l, p) = (lm(), onehot(L::Fist, 0.58));
            let mut out = vec![];
            for frame in 0..30u64 {
                let hand = HandInput {
                    uid: 0,
                    landmarks: &l,
                    probs: &p,
                };
                f.push_frame(frame, frame as f64 * DT, &[], &[hand], &mut out);
            }
            f.finish(&mut out);
            terms(&out)
        };
        assert_eq!(fist(FrameKind::Image), vec![Terminal::End]);
        assert!(fist(FrameKind::Workspace).is_empty());
        let bad = DwellConfig {
            image_threshold: 0.5,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().code, "E0700");
    }

    #[test]
    fn only_frames_without_a_pose_count_towards_rearm() {
        let rearm = DwellConfig {
            rearm: 0.1,
            ..Default::default()
        };
        // A fist flick of 0.27 s (longer than `rearm`, shorter than a dwell) pauses
        // the clock: the palm after it continues the first one.
        let flick = [(L::Palm, 20), (L::Fist, 8), (L::Palm, 20)];
        assert_eq!(
            terms(&run_with(rearm.clone(), &flick)),
            vec![Terminal::Palm]
        );
        assert_eq!(
            terms(&run_with(former_rule(), &flick)),
            vec![Terminal::Palm, Terminal::Palm],
            "rearm 0: any frame out of the pose re-arms"
        );
        // A relaxed hand for 0.27 s in between: a new palm.
        let relax = [(L::Palm, 20), (L::None, 8), (L::Palm, 20)];
        assert_eq!(
            terms(&run_with(rearm, &relax)),
            vec![Terminal::Palm, Terminal::Palm]
        );
    }

    #[test]
    fn direct_change_of_pose_gives_both() {
        assert_eq!(
            terms(&run(&[(L::ThumbUp, 20), (L::ThumbDown, 20)])),
            vec![Terminal::Yes, Terminal::No]
        );
    }

    #[test]
    fn in_between_shapes_emit_nothing() {
        // Probability spread over two labels: neither reaches the threshold.
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        for i in 0..60u64 {
            let mut p = vec![0.0f32; 12];
            p[L::Three.index()] = 0.45;
            p[L::Four.index()] = 0.45;
            p[L::None.index()] = 0.1;
            f.push_frame(
                i,
                i as f64 * DT,
                &[],
                &[HandInput {
                    uid: 0,
                    landmarks: &l,
                    probs: &p,
                }],
                &mut out,
            );
        }
        f.finish(&mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn span_and_latency_of_a_token() {
        let e = run(&[(L::None, 10), (L::Four, 30)]);
        assert_eq!(e.len(), 1);
        let Span::Session {
            frame_start,
            frame_end,
            t_start,
            t_end,
        } = e[0].token.span
        else {
            panic!("session span")
        };
        assert!(frame_start >= 10 && frame_end > frame_start);
        assert!(t_end - t_start >= DwellConfig::default().dwell - 1e-9);
        // Latency from onset (frame 10): the dwell time plus the few frames the window needs.
        let cfg = DwellConfig::default();
        assert!(
            e[0].at_t - 10.0 * DT < cfg.dwell + cfg.window + 2.0 * DT,
            "latency {}",
            e[0].at_t - 10.0 * DT
        );
    }

    fn two_hands(la: PoseLabel, lb: PoseLabel, offset: usize, n: usize) -> Vec<Emitted> {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        for i in 0..(n + offset + 10) {
            let pa = if i < n {
                onehot(la, 0.9)
            } else {
                onehot(L::None, 0.9)
            };
            let pb = if i >= offset && i < offset + n {
                onehot(lb, 0.9)
            } else {
                onehot(L::None, 0.9)
            };
            let hs = [
                HandInput {
                    uid: 3,
                    landmarks: &l,
                    probs: &pa,
                },
                HandInput {
                    uid: 7,
                    landmarks: &l,
                    probs: &pb,
                },
            ];
            f.push_frame(i as u64, i as f64 * DT, &[], &hs, &mut out);
        }
        f.finish(&mut out);
        out
    }

    #[test]
    fn two_palms_give_ten_and_two_fists_undo() {
        assert_eq!(
            terms(&two_hands(L::Palm, L::Palm, 0, 20)),
            vec![Terminal::Ten]
        );
        assert_eq!(
            terms(&two_hands(L::Palm, L::Palm, 4, 20)),
            vec![Terminal::Ten],
            "slightly offset hands"
        );
        assert_eq!(
            terms(&two_hands(L::Fist, L::Fist, 2, 20)),
            vec![Terminal::Undo]
        );
        assert_eq!(
            terms(&two_hands(L::Palm, L::Fist, 0, 20)),
            vec![Terminal::Palm, Terminal::End]
        );
    }

    /// Hand 1 holds a clear fist; hand 2 shows `second` (its fist probability per frame,
    /// the rest `none`) for `frames` frames, then relaxes. The terminals emitted.
    fn fist_with_a_second_hand(second: &[f32], frames: u64) -> Vec<Terminal> {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        let fist = onehot(L::Fist, 0.95);
        for i in 0..40u64 {
            let p = if i < frames {
                second[i as usize % second.len()]
            } else {
                0.0
            };
            let mut other = vec![0.0f32; PoseLabel::COUNT];
            other[L::Fist.index()] = p;
            other[L::None.index()] = 1.0 - p;
            let hs = [
                HandInput {
                    uid: 1,
                    landmarks: &l,
                    probs: &fist,
                },
                HandInput {
                    uid: 2,
                    landmarks: &l,
                    probs: &other,
                },
            ];
            f.push_frame(
                i,
                i as f64 * DT,
                &[],
                &hs[..if i < 25 { 2 } else { 1 }],
                &mut out,
            );
        }
        f.finish(&mut out);
        terms(&out)
    }

    #[test]
    fn a_second_hand_between_shapes_still_makes_undo() {
        // Never stable on its own (windowed ~0.58 < 0.6), but mostly a fist throughout.
        assert_eq!(
            fist_with_a_second_hand(&[0.75, 0.4], 40),
            vec![Terminal::Undo]
        );
        // A relaxed second hand, or one that is a fist only briefly, leaves an END.
        assert_eq!(fist_with_a_second_hand(&[0.05], 40), vec![Terminal::End]);
        assert_eq!(
            fist_with_a_second_hand(&[0.3, 0.45], 40),
            vec![Terminal::End],
            "never the largest"
        );
        assert_eq!(
            fist_with_a_second_hand(&[0.75, 0.4], 6),
            vec![Terminal::End],
            "shorter than the dwell"
        );
    }

    #[test]
    fn ten_survives_a_short_loss_of_both_hands() {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        let palm = onehot(L::Palm, 0.9);
        for i in 0..30u64 {
            let t = i as f64 * DT;
            let hs = [
                HandInput {
                    uid: 1,
                    landmarks: &l,
                    probs: &palm,
                },
                HandInput {
                    uid: 2,
                    landmarks: &l,
                    probs: &palm,
                },
            ];
            // Hand 2 arrives 3 frames late and both are lost in frames 9-10.
            let seen: &[HandInput<'_>] = if (9..11).contains(&i) {
                &[]
            } else if i < 3 {
                &hs[..1]
            } else {
                &hs
            };
            f.push_frame(i, t, &[], seen, &mut out);
        }
        f.finish(&mut out);
        assert_eq!(terms(&out), vec![Terminal::Ten]);
    }

    #[test]
    fn a_hand_that_left_does_not_delay_a_palm() {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let l = lm();
        let none = onehot(L::None, 0.9);
        let palm = onehot(L::Palm, 0.9);
        for i in 0..40u64 {
            let t = i as f64 * DT;
            let a = HandInput {
                uid: 1,
                landmarks: &l,
                probs: if i >= 10 { &palm } else { &none },
            };
            let b = HandInput {
                uid: 2,
                landmarks: &l,
                probs: &none,
            };
            // Hand 2 was seen until frame 3 (its track has not timed out yet).
            let hs = [a, b];
            f.push_frame(i, t, &[], if i < 4 { &hs } else { &hs[..1] }, &mut out);
        }
        f.finish(&mut out);
        assert_eq!(terms(&out), vec![Terminal::Palm]);
        let cfg = DwellConfig::default();
        assert!(
            out[0].at_t - 10.0 * DT < cfg.dwell + cfg.window + 2.0 * DT,
            "no pair wait: latency {}",
            out[0].at_t - 10.0 * DT
        );
    }

    #[test]
    fn one_palm_with_another_hand_visible_is_palm() {
        assert_eq!(
            terms(&two_hands(L::Palm, L::None, 0, 30)),
            vec![Terminal::Palm]
        );
    }

    /// Runs one hand (uid 0) through 20 frames of a clear point whose landmarks in frame
    /// `i` are `landmarks(i)`; the ray (origin, direction) of the one token.
    fn point_ray(landmarks: impl Fn(usize) -> Landmarks) -> ([f64; 3], [f64; 3]) {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Workspace);
        let mut out = vec![];
        let p = onehot(L::Point, 0.95);
        for i in 0..20usize {
            let l = landmarks(i);
            let hand = HandInput {
                uid: 0,
                landmarks: &l,
                probs: &p,
            };
            f.push_frame(i as u64, i as f64 * DT, &[], &[hand], &mut out);
        }
        f.finish(&mut out);
        assert_eq!(out.len(), 1);
        match out[0].token.payload.deixis() {
            Some(Deixis::Ray { origin, direction }) => (*origin, *direction),
            other => panic!("expected a ray, got {other:?}"),
        }
    }

    #[test]
    fn payloads_are_robust_means_over_the_window() {
        let (origin, direction) = point_ray(|i| {
            let mut l = lm();
            // An outlier landmark in one frame must not move the payload.
            if i == 3 {
                l[INDEX_MCP] = [5.0, 5.0, 5.0];
                l[INDEX_TIP] = [3.0, 0.0, 0.0];
            }
            l
        });
        assert_eq!(origin, [0.1, 0.2, 0.3]);
        assert!(
            (direction[1] - 0.8).abs() < 1e-3 && (direction[2] + 0.6).abs() < 1e-3,
            "{direction:?}"
        );
        let e = run(&[(L::Pinch, 20)]);
        assert_eq!(e[0].token.payload, Payload::Width { metres: 0.05 });
        let e = run(&[(L::Palm, 20)]);
        assert!(matches!(
            e[0].token.payload.deixis(),
            Some(Deixis::Table { .. })
        ));
    }

    #[test]
    fn a_ray_is_measured_once_the_aim_has_settled() {
        // The pose is recognised while the finger still sweeps onto its aim: the first
        // five of the ten frames before the token come in from 40° away.
        let aim = (-0.6f64).atan2(0.8);
        let sweep = [40.0, 30.0, 20.0, 12.0, 6.0];
        let (_, direction) = point_ray(|i| {
            let off = match sweep.get(i) {
                Some(d) => *d,
                None if i % 2 == 0 => 0.3,
                None => -0.3,
            };
            let a = aim + f64::to_radians(off);
            let mut l = lm();
            let o = l[INDEX_MCP];
            l[INDEX_DIP] = [o[0], o[1] + 0.05 * a.cos(), o[2] + 0.05 * a.sin()];
            l
        });
        let cos = direction[1] * 0.8 - direction[2] * 0.6;
        let deg = cos.clamp(-1.0, 1.0).acos().to_degrees();
        assert!(deg < 0.5, "{deg:.2}° off the settled aim: {direction:?}");
    }

    #[test]
    fn a_steady_point_keeps_every_sample() {
        let s: Vec<Sample> = (0..10)
            .map(|i| {
                let a = f64::to_radians(if i % 2 == 0 { 1.0 } else { -1.0 });
                sample(&{
                    let mut l = lm();
                    let o = l[INDEX_MCP];
                    l[INDEX_DIP] = [o[0] + 0.05 * a.sin(), o[1] + 0.05 * a.cos(), o[2]];
                    l
                })
            })
            .collect();
        assert_eq!(settled_aim(&s).len(), 10);
        assert_eq!(settled_aim(&s[..4]).len(), 4);
    }

    proptest::proptest! {
        /// Whatever the directions (zero, huge, not finite), the settled samples are a
        /// non-empty suffix of the window, and the payload is computed without a panic.
        #[test]
        fn settled_samples_are_a_suffix_of_the_window(
            dirs in proptest::collection::vec(
                proptest::array::uniform3(proptest::prop_oneof![
                    -1.0f64..1.0,
                    proptest::strategy::Just(0.0),
                    proptest::strategy::Just(f64::NAN),
                    proptest::strategy::Just(1e300),
                ]),
                1..40,
            )
        ) {
            let s: Vec<Sample> = dirs
                .iter()
                .map(|d| Sample { origin: [0.0; 3], dir: *d, centre: [0.0; 2], width: 0.0 })
                .collect();
            let kept = settled_aim(&s);
            proptest::prop_assert!(!kept.is_empty() && kept.len() <= s.len());
            let tail = &s[s.len() - kept.len()..];
            let same = |a: &Sample, b: &Sample| {
                a.dir.iter().zip(&b.dir).all(|(x, y)| x.to_bits() == y.to_bits())
            };
            proptest::prop_assert!(kept.iter().zip(tail).all(|(a, b)| same(a, b)));
            let _ = payload(PoseLabel::Point, &s);
        }
    }

    #[test]
    fn image_frames_have_no_payload_and_warn_once() {
        let mut f = DwellFilter::new(DwellConfig::default(), FrameKind::Image);
        let mut out = vec![];
        let l = lm();
        for i in 0..60u64 {
            let label = if i < 20 {
                L::Point
            } else if i < 30 {
                L::None
            } else {
                L::Pinch
            };
            let p = onehot(label, 0.95);
            f.push_frame(
                i,
                i as f64 * DT,
                &[],
                &[HandInput {
                    uid: 0,
                    landmarks: &l,
                    probs: &p,
                }],
                &mut out,
            );
        }
        let w = f.finish(&mut out);
        assert_eq!(terms(&out), vec![Terminal::Point, Terminal::Pinch]);
        assert!(out.iter().all(|e| e.token.payload == Payload::None));
        assert_eq!(w.0.len(), 1);
        assert_eq!(w.0[0].code, "W0701");
    }

    #[test]
    fn config_is_validated() {
        assert!(DwellConfig::default().validate().is_ok());
        assert!(DwellConfig {
            threshold: 0.4,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(DwellConfig {
            release: 0.9,
            ..Default::default()
        }
        .validate()
        .is_err());
        for pair_threshold in [0.2, 0.7, f64::NAN] {
            assert!(
                DwellConfig {
                    pair_threshold,
                    ..Default::default()
                }
                .validate()
                .is_err(),
                "{pair_threshold}"
            );
        }
    }
}
