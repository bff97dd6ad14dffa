//! Real-hand evaluation: labelled MediaPipe hands (JSON lines, one hand a line) through
//! the pose classifier, and landmark sessions with the tokens a person expects.
//!
//! Takes: readers of labelled hands (`docs/model.md`, "Real hands"), a classifier.
//! Gives: [`RealReport`] per file: per-label accuracy, the confusion matrix, macro
//! accuracy, the share of out-of-vocabulary (`oov:`) hands called a pose (both with 95 %
//! intervals), the expected calibration error; [`SessionCheck`] for a session manifest.
//! Must never: train anything, or read files it was not given.

use gesturec::hands::landmarks::{FrameKind, Landmarks};
use gesturec::hands::normalise::{features_into, FEATURE_LEN};
use gesturec::hands::pose::{PoseClassifier, PoseLabel};
use gesturec::hands::session::{aspect, read_until_capped, MAX_LINE, MAX_SKIPPED_BYTES};
use gesturec::util;
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::BufRead;

/// What a labelled hand should be called.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Expected {
    /// One of the poses.
    Pose(PoseLabel),
    /// A shape that is none of the poses (`oov:NAME`): it should come out `none`.
    Oov(String),
    /// A folder of several poses (`mixed:a/b`): reported, not scored.
    Mixed(String),
}

/// Label names of other datasets read as gesturec's (`docs/model.md`, "Label aliases"):
/// HaGRID's gesture classes (v1 and v2) and MediaPipe's gesture recogniser categories.
/// Matched after [`Expected::parse`] fails, ignoring case, with `-` and spaces read as
/// `_`. The other datasets' out-of-vocabulary one-hand shapes become `oov:NAME`; their
/// two-hand gestures and the names whose shape is not certain (HaGRID v2 `three3`) are no
/// alias, so such a line is skipped with its reason rather than scored against a guess.
pub const LABEL_ALIASES: &[(&str, &str)] = &[
    // HaGRID
    ("like", "thumb_up"),
    ("dislike", "thumb_down"),
    ("one", "point"),
    ("peace", "two"),
    ("peace_inverted", "two"),
    ("two_up", "two"),
    ("two_up_inverted", "two"),
    ("stop", "palm"),
    ("stop_inverted", "palm"),
    ("call", "oov:call"),
    ("mute", "oov:mute"),
    ("rock", "oov:rock"),
    ("three2", "oov:three_thumb_index_middle"),
    ("three_gun", "oov:three_gun"),
    ("thumb_index", "oov:thumb_index"),
    ("thumb_index2", "oov:thumb_index2"),
    ("little_finger", "oov:little_finger"),
    ("middle_finger", "oov:middle_finger"),
    ("grabbing", "oov:grabbing"),
    ("grip", "oov:grip"),
    ("no_gesture", "oov:no_gesture"),
    ("nothing", "oov:nothing"),
    // MediaPipe's gesture recogniser (canned categories)
    ("closed_fist", "fist"),
    ("open_palm", "palm"),
    ("pointing_up", "point"),
    ("thumbs_up", "thumb_up"),
    ("thumbs_down", "thumb_down"),
    ("victory", "two"),
    ("iloveyou", "ily"),
];

impl Expected {
    /// A label as `label` gives it, else through [`LABEL_ALIASES`]: the label and the
    /// alias it was read through (None for gesturec's own names).
    pub fn parse_or_alias(s: &str) -> Option<(Expected, Option<&'static str>)> {
        if let Some(e) = Expected::parse(s) {
            return Some((e, None));
        }
        let key: String = s
            .trim()
            .chars()
            .map(|c| match c {
                '-' | ' ' => '_',
                c => c.to_ascii_lowercase(),
            })
            .collect();
        // gesturec's own names in another case (`Fist`, MediaPipe's `None`) are read too.
        if let Some(e) = Expected::parse(&key) {
            return Some((e, PoseLabel::from_name(&key).map(|p| p.name())));
        }
        LABEL_ALIASES
            .iter()
            .find(|(k, _)| *k == key)
            .and_then(|(k, v)| Expected::parse(v).map(|e| (e, Some(*k))))
    }

    /// gesturec's own names: a pose, `oov:NAME`, `mixed:NAME`; `none` (a hand that is no
    /// pose) is `oov:none`, scored as the out-of-vocabulary hands are, not as a pose.
    pub fn parse(s: &str) -> Option<Expected> {
        if s == "none" {
            return Some(Expected::Oov("none".into()));
        }
        if let Some(n) = s.strip_prefix("oov:") {
            return Some(Expected::Oov(n.to_string()));
        }
        if let Some(n) = s.strip_prefix("mixed:") {
            return Some(Expected::Mixed(n.to_string()));
        }
        PoseLabel::from_name(s).map(Expected::Pose)
    }
    pub fn name(&self) -> String {
        match self {
            Expected::Pose(p) => p.name().to_string(),
            Expected::Oov(n) => format!("oov:{n}"),
            Expected::Mixed(n) => format!("mixed:{n}"),
        }
    }
}

/// One labelled real hand.
#[derive(Clone, Debug)]
pub struct RealHand {
    pub label: Expected,
    /// The [`LABEL_ALIASES`] entry (or pose name in another case) the label was read
    /// through; None when the line gave gesturec's own name.
    pub alias: Option<&'static str>,
    /// The line gave no image size; the default of `eval-real --image-size` was used.
    pub sized_by_default: bool,
    /// MediaPipe's metric world landmarks, when the line gives them (only the image-size
    /// check uses them: the classifier sees the image landmarks).
    pub world: Option<Landmarks>,
    /// MediaPipe's image-normalised landmarks (x, y of the image's width and height, z like x).
    pub landmarks: Landmarks,
    /// Image width and height in pixels (for the aspect correction).
    pub image_size: (f64, f64),
    /// The folder the line's `image` lies in (its last directory, at most
    /// [`MAX_FOLDER_CHARS`] characters), when it gives one: a dataset's subclass, such as
    /// HaGRID's `stop` and `stop_inverted` palms.
    pub folder: Option<String>,
}

/// Longest folder name a [`RealHand`] keeps (longer ones are cut).
pub const MAX_FOLDER_CHARS: usize = 64;

/// The last directory of an image path (`hagrid/stop_inverted/x.jpg` → `stop_inverted`).
fn image_folder(path: &str) -> Option<String> {
    let mut parts = path.rsplit(['/', '\\']);
    parts.next()?;
    let dir = parts.next().filter(|d| !d.is_empty())?;
    Some(dir.chars().take(MAX_FOLDER_CHARS).collect())
}

/// One landmark: exactly three numbers, as `[x, y, z]` or `{"x":..,"y":..,"z":..}` (other
/// keys such as `visibility` allowed). A missing or non-numeric z is no landmark: read as 0
/// it would flatten the hand without a word (the session reader rejects it too, E0207).
fn point(v: &Value) -> Option<[f64; 3]> {
    match v {
        Value::Array(a) if a.len() == 3 => Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]),
        Value::Object(o) => Some([
            o.get("x")?.as_f64()?,
            o.get("y")?.as_f64()?,
            o.get("z")?.as_f64()?,
        ]),
        _ => None,
    }
}

/// 21 landmarks from `[[x,y,z],...]` or `[{"x":..,"y":..,"z":..},...]`.
pub fn landmark_list(v: &Value) -> Option<Landmarks> {
    let a = v.as_array()?;
    if a.len() != 21 {
        return None;
    }
    let mut lm = [[0.0; 3]; 21];
    for (i, p) in a.iter().enumerate() {
        lm[i] = point(p)?;
        if !lm[i].iter().all(|c| c.is_finite()) {
            return None;
        }
    }
    Some(lm)
}

/// Parses one labelled hand line.
pub fn parse_hand(line: &str) -> Result<RealHand, String> {
    parse_hand_sized(line, None)
}

/// [`parse_hand`] with an image size for lines that give none (`eval-real --image-size`);
/// [`RealHand::sized_by_default`] says whether it was used.
pub fn parse_hand_sized(line: &str, default_size: Option<(f64, f64)>) -> Result<RealHand, String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let o = v.as_object().ok_or("not a JSON object")?;
    let label = o
        .get("label")
        .and_then(|l| l.as_str())
        .ok_or("no `label`")?;
    let (label, alias) = Expected::parse_or_alias(label).ok_or_else(|| {
        format!("unknown label `{label}` (a pose name, `oov:NAME`, `mixed:NAME` or a HaGRID / MediaPipe gesture name of docs/model.md's alias table)")
    })?;
    let landmarks = o
        .get("landmarks")
        .and_then(landmark_list)
        .ok_or("`landmarks` is not a list of 21 landmarks of three numbers each ([x, y, z] or {\"x\", \"y\", \"z\"}; z is required)")?;
    let given = (
        o.get("image_width").and_then(|v| v.as_f64()),
        o.get("image_height").and_then(|v| v.as_f64()),
    );
    let (w, h, sized_by_default) = match (given, default_size) {
        ((Some(w), Some(h)), _) => (w, h, false),
        ((None, None), Some((w, h))) => (w, h, true),
        ((None, _), _) => return Err("no `image_width` (or give `--image-size WxH`)".into()),
        (_, _) => return Err("no `image_height` (or give `--image-size WxH`)".into()),
    };
    if !(w > 0.0 && h > 0.0) {
        return Err("`image_width` and `image_height` must be positive".into());
    }
    let world = o.get("world_landmarks").and_then(landmark_list);
    let folder = o
        .get("image")
        .and_then(|v| v.as_str())
        .and_then(image_folder);
    Ok(RealHand {
        label,
        alias,
        sized_by_default,
        world,
        landmarks,
        image_size: (w, h),
        folder,
    })
}

/// The feature row of a real hand as the session reader makes it: x and z times
/// width / height (so x, y and z share one unit), up = −y of the image.
pub fn hand_features(h: &RealHand, out: &mut [f32]) -> bool {
    let a = h.image_size.0 / h.image_size.1;
    let mut lm = h.landmarks;
    for p in lm.iter_mut() {
        p[0] *= a;
        p[2] *= a;
    }
    features_into(&lm, FrameKind::Image.up(), out)
}

/// Counts for one expected label.
#[derive(Clone, Debug, Default)]
pub struct LabelRow {
    pub n: u64,
    /// Predictions per `PoseLabel` column.
    pub predicted: [u64; PoseLabel::COUNT],
}

impl LabelRow {
    /// Counts one hand the model called `best`.
    fn add(&mut self, best: PoseLabel) {
        self.n += 1;
        self.predicted[best.index()] += 1;
    }
    pub fn correct(&self, label: &Expected) -> u64 {
        match label {
            Expected::Pose(p) => self.predicted[p.index()],
            Expected::Oov(_) => self.predicted[PoseLabel::None.index()],
            Expected::Mixed(_) => 0,
        }
    }
}

/// Most unreadable lines of a file whose reasons a [`RealReport`] keeps.
pub const SKIPPED_KEPT: usize = 5;

/// The figures of one file of labelled hands.
#[derive(Clone, Debug, Default)]
pub struct RealReport {
    pub name: String,
    pub rows: BTreeMap<Expected, LabelRow>,
    /// How many lines could not be read.
    pub skipped: u64,
    /// The first [`SKIPPED_KEPT`] of them (line number, reason); the rest are only counted,
    /// so a file of garbage cannot fill the memory with reasons.
    pub skipped_first: Vec<(u64, String)>,
    /// Hands with degenerate geometry (counted as `none`).
    pub degenerate: u64,
    /// Top-label confidence and correctness of the scored hands (pose and oov), binned
    /// as they come (the calibration error needs no list of every hand).
    pub calibration: CalibrationBins,
    /// Hands whose label was read through an alias: (the alias, the label it gave) and
    /// their count. Keys come from the fixed [`LABEL_ALIASES`] table, so this stays small.
    pub aliases: BTreeMap<(&'static str, String), u64>,
    /// Hands whose line gave no image size, read with `--image-size`.
    pub sized_by_option: u64,
    /// For the first [`ASPECT_KEPT`] hands with world landmarks: the image's width /
    /// height as they tell it ([`aspect::landmarks_estimate`]) over the one read with.
    pub aspect_ratios: Vec<f64>,
    /// The hands of each label by the folder of their `image` ([`RealHand::folder`]): at
    /// most [`MAX_FOLDERS`] (label, folder) pairs; hands of further pairs are counted in
    /// `folders_dropped` (they are still scored in `rows`).
    pub folders: BTreeMap<(Expected, String), LabelRow>,
    pub folders_dropped: u64,
}

/// Most (label, folder) pairs one file's [`RealReport::folders`] keeps.
pub const MAX_FOLDERS: usize = 512;

/// Most distinct labels (`oov:NAME` and `mixed:NAME` included) one file may have; a hand
/// with another label is skipped and counted, so the report's rows stay bounded whatever
/// the file holds.
pub const MAX_LABELS: usize = 1024;

/// Most hands whose aspect estimate a [`RealReport`] keeps (the check needs a median, not
/// every hand; a file of any length stays in bounded memory for it).
pub const ASPECT_KEPT: usize = 10_000;

/// What the world landmarks say of the image sizes a file's hands were read with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AspectCheck {
    /// Hands with world landmarks looked at.
    pub hands: usize,
    /// Median over them of (width / height the world landmarks tell) / (the one read with).
    pub median_ratio: f64,
    /// Beyond the session reader's tolerance (W0215's, [`aspect::TOLERANCE`]): the sizes are
    /// likely wrong, which costs the thumbs most (docs/model.md, "Session 19").
    pub disagrees: bool,
}

impl RealReport {
    /// Counts an unreadable line, keeping the reasons of the first [`SKIPPED_KEPT`].
    pub fn skip(&mut self, line: u64, reason: String) {
        self.skipped += 1;
        if self.skipped_first.len() < SKIPPED_KEPT {
            self.skipped_first.push((line, reason));
        }
    }

    /// The scored pose rows: (pose, hands called it, hands), poses with hands only. The one
    /// choice of rows behind [`Self::accuracy`], the macro accuracy and its interval.
    fn pose_counts(&self) -> impl Iterator<Item = (PoseLabel, u64, u64)> + '_ {
        self.rows.iter().filter_map(|(l, r)| match l {
            Expected::Pose(p) if r.n > 0 => Some((*p, r.correct(l), r.n)),
            _ => None,
        })
    }
    /// Per-pose accuracy (poses only).
    pub fn accuracy(&self) -> Vec<(PoseLabel, f64, u64)> {
        self.pose_counts()
            .map(|(p, k, n)| (p, k as f64 / n as f64, n))
            .collect()
    }
    /// Mean of the per-pose accuracies (None without pose hands).
    pub fn macro_accuracy(&self) -> Option<f64> {
        let a = self.accuracy();
        if a.is_empty() {
            None
        } else {
            Some(a.iter().map(|x| x.1).sum::<f64>() / a.len() as f64)
        }
    }
    /// 95 % interval of [`Self::macro_accuracy`] ([`util::mean_of_proportions_interval`]
    /// over the poses' counts). It assumes independent hands: the frames of one video or
    /// runs of one person's photographs are not, and their true interval is wider.
    pub fn macro_interval(&self) -> Option<(f64, f64)> {
        let groups: Vec<(u64, u64)> = self.pose_counts().map(|(_, k, n)| (k, n)).collect();
        (!groups.is_empty()).then(|| util::mean_of_proportions_interval(&groups, util::Z95))
    }
    /// 95 % Wilson interval of the out-of-vocabulary share called a pose (independent
    /// hands assumed, as for [`Self::macro_interval`]).
    pub fn oov_interval(&self) -> Option<(f64, f64)> {
        let (k, n) = self.oov_called_pose();
        (n > 0).then(|| util::wilson_interval(k, n, util::Z95))
    }
    /// Out-of-vocabulary hands called a pose: (count, of).
    pub fn oov_called_pose(&self) -> (u64, u64) {
        let mut k = (0, 0);
        for (l, r) in &self.rows {
            if let Expected::Oov(_) = l {
                k.0 += r.n - r.predicted[PoseLabel::None.index()];
                k.1 += r.n;
            }
        }
        k
    }
    /// The image-size check, from at least [`aspect::MIN_HANDS`] hands with world landmarks.
    pub fn aspect_check(&self) -> Option<AspectCheck> {
        if self.aspect_ratios.len() < aspect::MIN_HANDS {
            return None;
        }
        let median_ratio = util::median_of(&self.aspect_ratios);
        Some(AspectCheck {
            hands: self.aspect_ratios.len(),
            median_ratio,
            disagrees: aspect::beyond_tolerance(median_ratio),
        })
    }

    /// Expected calibration error of the top label over the scored hands (15 bins).
    pub fn ece(&self) -> Option<f64> {
        self.calibration.ece()
    }

    /// The folder rows of the labels whose hands come from more than one folder (a label
    /// from one folder only says nothing its own row does not).
    pub fn split_folders(&self) -> impl Iterator<Item = (&Expected, &str, &LabelRow)> + '_ {
        self.folders.iter().filter_map(|((l, f), r)| {
            let several = self
                .folders
                .range((l.clone(), String::new())..)
                .take(2)
                .filter(|((m, _), _)| m == l)
                .count()
                > 1;
            several.then_some((l, f.as_str(), r))
        })
    }
}

/// Equal-width confidence bins (the bin of `p` is ⌈p · bins⌉, the first for 0): per bin the
/// summed confidence, the number right and the count. Memory is the bins', whatever the
/// number of hands.
#[derive(Clone, Debug)]
pub struct CalibrationBins {
    bins: Vec<(f64, f64, u64)>,
    n: u64,
}

impl Default for CalibrationBins {
    /// The 15 bins `eval-real` reports with.
    fn default() -> Self {
        CalibrationBins::new(15)
    }
}

impl CalibrationBins {
    pub fn new(bins: usize) -> CalibrationBins {
        CalibrationBins {
            bins: vec![(0.0, 0.0, 0); bins],
            n: 0,
        }
    }
    /// Counts one top-label confidence `p` and whether that label was right.
    pub fn add(&mut self, p: f32, ok: bool) {
        let k = self.bins.len();
        if k == 0 {
            return;
        }
        let b = ((p as f64 * k as f64).ceil() as usize).clamp(1, k) - 1;
        self.bins[b].0 += p as f64;
        self.bins[b].1 += ok as u8 as f64;
        self.bins[b].2 += 1;
        self.n += 1;
    }
    /// Σ over the bins of share × |accuracy − confidence| (None before any hand).
    pub fn ece(&self) -> Option<f64> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        Some(
            self.bins
                .iter()
                .filter(|b| b.2 > 0)
                .map(|b| (b.2 as f64 / n) * (b.1 / b.2 as f64 - b.0 / b.2 as f64).abs())
                .sum(),
        )
    }
}

/// Expected calibration error of a list of (confidence, right): Σ over equal-width
/// confidence bins of share × |accuracy − confidence| ([`CalibrationBins`]).
pub fn expected_calibration_error(c: &[(f32, bool)], bins: usize) -> Option<f64> {
    let mut b = CalibrationBins::new(bins);
    for &(p, ok) in c {
        b.add(p, ok);
    }
    b.ece()
}

/// Classifies every labelled hand of `r` (batches of `batch`). Lines are read at most
/// [`MAX_LINE`] bytes at a time: a longer line is skipped and counted without being kept,
/// and reading stops with an error once [`MAX_SKIPPED_BYTES`] of such lines were passed
/// over, so any reader (an endless one too) ends, in bounded memory.
pub fn evaluate_hands<R: BufRead>(
    r: R,
    name: &str,
    clf: &mut dyn PoseClassifier,
    batch: usize,
) -> Result<RealReport, HandsError> {
    evaluate_hands_with(r, name, clf, batch, None, &mut |_| {})
}

/// Why [`evaluate_hands`] stopped before the end of its input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HandsError {
    /// The input is no file of labelled hands (more than [`MAX_SKIPPED_BYTES`] of lines
    /// longer than any hand): the input is rejected.
    NotHands(String),
    /// Reading the input or running the classifier failed.
    Failed(String),
}

impl std::fmt::Display for HandsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HandsError::NotHands(m) | HandsError::Failed(m) => f.write_str(m),
        }
    }
}

/// One classified real hand, as [`evaluate_hands_with`] hands it to its observer.
#[derive(Clone, Debug)]
pub struct ClassifiedHand<'a> {
    /// 1-based line of the hand in its file.
    pub line: u64,
    pub label: &'a Expected,
    pub predicted: PoseLabel,
    /// The model's probabilities, in `PoseLabel` order.
    pub probabilities: &'a [f32],
    /// The feature row the model saw.
    pub features: &'a [f32],
}

/// [`evaluate_hands`] with an image size for lines that give none (`--image-size`; None:
/// such lines are skipped), calling `observe` for every hand that had a feature row (in input
/// order), e.g. to write each hand's prediction and features for an analysis.
pub fn evaluate_hands_with<R: BufRead>(
    r: R,
    name: &str,
    clf: &mut dyn PoseClassifier,
    batch: usize,
    image_size: Option<(f64, f64)>,
    observe: &mut dyn FnMut(&ClassifiedHand),
) -> Result<RealReport, HandsError> {
    let batch = batch.max(1);
    let mut rep = RealReport {
        name: name.to_string(),
        ..Default::default()
    };
    let mut feats: Vec<f32> = Vec::with_capacity(batch * FEATURE_LEN);
    let mut labels: Vec<(u64, Expected, Option<String>)> = Vec::with_capacity(batch);
    let mut row = [0.0f32; FEATURE_LEN];
    let mut flush = |feats: &mut Vec<f32>,
                     labels: &mut Vec<(u64, Expected, Option<String>)>,
                     rep: &mut RealReport|
     -> Result<(), HandsError> {
        if labels.is_empty() {
            return Ok(());
        }
        let p = clf
            .classify_batch(feats, labels.len())
            .map_err(|e| HandsError::Failed(e.to_string()))?;
        for (k, (line, l, folder)) in labels.drain(..).enumerate() {
            let pr = &p[k * PoseLabel::COUNT..(k + 1) * PoseLabel::COUNT];
            let best = gesturec::hands::classify::argmax(pr);
            observe(&ClassifiedHand {
                line,
                label: &l,
                predicted: best,
                probabilities: pr,
                features: &feats[k * FEATURE_LEN..(k + 1) * FEATURE_LEN],
            });
            record(rep, l, folder, best, pr[best.index()]);
        }
        feats.clear();
        Ok(())
    };
    let mut r = r;
    let mut buf: Vec<u8> = Vec::new();
    let read = |r: &mut R, buf: &mut Vec<u8>| {
        buf.clear();
        read_until_capped(r, MAX_LINE, buf).map_err(|e| HandsError::Failed(format!("{name}: {e}")))
    };
    // Bytes of over-long lines passed over so far: reading stops beyond
    // `MAX_SKIPPED_BYTES`, so an endless line ends the file instead of hanging.
    let mut passed: u64 = 0;
    // The labels met so far (their rows are only made as batches are classified).
    let mut labels_seen: std::collections::BTreeSet<Expected> = Default::default();
    for i in 0usize.. {
        if read(&mut r, &mut buf)? == 0 {
            break;
        }
        let number = i as u64 + 1;
        if buf.len() >= MAX_LINE && buf.last() != Some(&b'\n') {
            // Longer than any hand: passed over to its end without being kept.
            let mut rest = Vec::new();
            passed += buf.len() as u64;
            while passed <= MAX_SKIPPED_BYTES {
                let n = read(&mut r, &mut rest)?;
                passed += n as u64;
                if n == 0 || rest.last() == Some(&b'\n') {
                    break;
                }
            }
            rep.skip(number, format!("longer than {MAX_LINE} bytes"));
            if passed > MAX_SKIPPED_BYTES {
                return Err(HandsError::NotHands(format!(
                    "{name}: line {number}: more than {MAX_SKIPPED_BYTES} bytes of over-long lines; not a file of labelled hands"
                )));
            }
            continue;
        }
        let bytes = line_bytes(i == 0, buf.strip_suffix(b"\n").unwrap_or(&buf));
        let Ok(line) = std::str::from_utf8(bytes) else {
            rep.skip(number, "not UTF-8 text".into());
            continue;
        };
        if line.trim().is_empty() {
            continue;
        }
        let h = match parse_hand_sized(line, image_size) {
            Ok(h) => h,
            Err(e) => {
                rep.skip(number, e);
                continue;
            }
        };
        if !labels_seen.contains(&h.label) {
            if labels_seen.len() >= MAX_LABELS {
                rep.skip(
                    number,
                    format!("a label beyond the first {MAX_LABELS} distinct ones of the file"),
                );
                continue;
            }
            labels_seen.insert(h.label.clone());
        }
        rep.sized_by_option += h.sized_by_default as u64;
        if rep.aspect_ratios.len() < ASPECT_KEPT {
            let read_with = h.image_size.0 / h.image_size.1;
            if let Some(e) = h
                .world
                .as_ref()
                .and_then(|w| aspect::landmarks_estimate(&h.landmarks, w))
            {
                rep.aspect_ratios.push(e / read_with);
            }
        }
        if let Some(a) = h.alias {
            *rep.aliases.entry((a, h.label.name())).or_default() += 1;
        }
        if !hand_features(&h, &mut row) {
            rep.degenerate += 1;
            record(&mut rep, h.label, h.folder, PoseLabel::None, 1.0);
            continue;
        }
        feats.extend_from_slice(&row);
        labels.push((number, h.label, h.folder));
        if labels.len() >= batch {
            flush(&mut feats, &mut labels, &mut rep)?;
        }
    }
    flush(&mut feats, &mut labels, &mut rep)?;
    Ok(rep)
}

/// A line of labelled hands without its CR and, on the first line, a BOM.
fn line_bytes(first: bool, line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    if first {
        gesturec::io::strip_bom(line)
    } else {
        line
    }
}

/// How many lines of `data` (split at `\n`) [`evaluate_hands`] scores or counts as
/// skipped: all but the blank ones (nothing but whitespace once CR and a first-line BOM
/// are gone). For checks that every line is accounted for.
pub fn non_blank_lines(data: &[u8]) -> u64 {
    data.split(|b| *b == b'\n')
        .enumerate()
        .filter(|(i, l)| {
            !std::str::from_utf8(line_bytes(*i == 0, l)).is_ok_and(|s| s.trim().is_empty())
        })
        .count() as u64
}

fn record(rep: &mut RealReport, l: Expected, folder: Option<String>, best: PoseLabel, p: f32) {
    let ok = match &l {
        Expected::Pose(x) => Some(*x == best),
        Expected::Oov(_) => Some(best == PoseLabel::None),
        Expected::Mixed(_) => None,
    };
    if let Some(ok) = ok {
        rep.calibration.add(p, ok);
    }
    if let Some(f) = folder {
        let key = (l.clone(), f);
        if rep.folders.len() < MAX_FOLDERS || rep.folders.contains_key(&key) {
            rep.folders.entry(key).or_default().add(best);
        } else {
            rep.folders_dropped += 1;
        }
    }
    rep.rows.entry(l).or_default().add(best);
}

// ---------------------------------------------------------------------------
// Sessions with expected tokens.

/// A landmark session and the tokens a person watching it expects (a manifest file,
/// `docs/model.md`): `{"format":"gesturec-real-session","session":PATH,"image_size":[W,H],"fps":F,"expect":["palm","yes"]}`.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionSpec {
    /// The session file (relative paths are relative to the manifest).
    pub session: std::path::PathBuf,
    pub image_size: Option<(f64, f64)>,
    /// Frame rate for result lines without timestamps.
    pub fps: Option<f64>,
    /// Token keywords in order (`gesturec tokens` names: `palm`, `yes`, ...).
    pub expect: Vec<String>,
}

/// The `format` value of a session manifest.
pub const SESSION_MANIFEST: &str = "gesturec-real-session";

/// Parses a session manifest (`base`: the manifest's folder).
pub fn parse_session_spec(text: &str, base: &std::path::Path) -> Result<SessionSpec, String> {
    let v: Value = serde_json::from_str(text.trim()).map_err(|e| format!("not JSON: {e}"))?;
    let o = v.as_object().ok_or("not a JSON object")?;
    if o.get("format").and_then(|f| f.as_str()) != Some(SESSION_MANIFEST) {
        return Err(format!("`format` is not \"{SESSION_MANIFEST}\""));
    }
    let s = o
        .get("session")
        .and_then(|s| s.as_str())
        .ok_or("no `session` path")?;
    let p = std::path::Path::new(s);
    let session = if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    };
    let image_size = match o.get("image_size") {
        None | Some(Value::Null) => None,
        Some(Value::Array(a)) if a.len() == 2 => match (a[0].as_f64(), a[1].as_f64()) {
            (Some(w), Some(h)) if w > 0.0 && h > 0.0 => Some((w, h)),
            _ => return Err("`image_size` must be [width, height] in pixels".into()),
        },
        Some(_) => return Err("`image_size` must be [width, height] in pixels".into()),
    };
    // A frame rate that is zero, negative or no number would put every untimed line at the
    // same or a backward time: the manifest is refused, not read with a guess.
    let fps = match o.get("fps") {
        None | Some(Value::Null) => None,
        Some(f) => match f.as_f64() {
            Some(f) if f.is_finite() && f > 0.0 => Some(f),
            _ => return Err("`fps` must be a positive number of frames per second".into()),
        },
    };
    let expect = o
        .get("expect")
        .and_then(|e| e.as_array())
        .ok_or("no `expect` list of token names")?
        .iter()
        .map(|t| {
            t.as_str()
                .map(str::to_string)
                .ok_or("`expect` holds a non-string")
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SessionSpec {
        session,
        image_size,
        fps,
        expect,
    })
}

/// What a session gave against what was expected.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionCheck {
    pub name: String,
    pub expect: Vec<String>,
    /// Token keywords with the time (s) each was decided.
    pub got: Vec<(String, f64)>,
}

impl SessionCheck {
    /// Exactly the expected tokens, in order.
    pub fn exact(&self) -> bool {
        self.got.len() == self.expect.len()
            && self.got.iter().zip(&self.expect).all(|(g, e)| &g.0 == e)
    }
}

/// Runs the session of `spec` through the pipeline (default tracking and dwell).
pub fn check_session(
    spec: &SessionSpec,
    name: &str,
    clf: &mut dyn PoseClassifier,
) -> Result<SessionCheck, gesturec::Error> {
    use gesturec::hands::pipeline::{tokens_from_reader, PipelineOptions};
    let file = std::fs::File::open(&spec.session).map_err(|e| {
        gesturec::Error::Io(gesturec::diagnostics::Diagnostic::unlocated(
            "E0901",
            gesturec::diagnostics::Severity::Error,
            format!("cannot read {}: {e}", spec.session.display()),
        ))
    })?;
    let mut opts = PipelineOptions::default();
    opts.session.image_size = spec.image_size;
    opts.session.fps = spec.fps;
    let out = tokens_from_reader(std::io::BufReader::new(file), name, clf, &opts)?;
    let got = out
        .tokens
        .iter()
        .zip(&out.emitted_at)
        .map(|(t, at)| (t.terminal.keyword().to_string(), *at))
        .collect();
    Ok(SessionCheck {
        name: name.to_string(),
        expect: spec.expect.clone(),
        got,
    })
}
