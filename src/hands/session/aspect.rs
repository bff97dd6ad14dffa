//! The image's aspect ratio as MediaPipe's own world landmarks tell it, to catch a
//! missing or wrong image size.
//!
//! Takes: MediaPipe result lines (their image-normalised `landmarks` and metric
//! `worldLandmarks`, Tasks API or legacy names) of a session read with no calibration.
//! Gives: [`AspectProbe`], which fits each hand's image x and y against its world x and y
//! (x is normalised by the image width, y by its height, so the two scales' ratio is the
//! image's width / height), and after [`PROBE_HANDS`] hands (or at the end) the median and
//! the verdict: whether the size the session was read with (none: square) disagrees with
//! it, and the W0215 warning it makes ([`AspectVerdict::warning`]). On real photographs the per-hand estimate is within 3 % of the true ratio at the
//! median of every source and within 10 % for eight hands in ten (docs/session.md).
//! Must never: change a frame (it only advises), allocate per line after it is done, or
//! look at more than [`PROBE_HANDS`] hands.

use crate::diagnostics::Diagnostic;
use crate::hands::landmarks::Landmarks;
use crate::language::token::Span;
use serde::Deserialize;

/// Hands looked at before the verdict.
pub const PROBE_HANDS: usize = 30;
/// Lines looked at, at most (lines without world landmarks or hands count too), so a
/// session with no world landmarks is not parsed twice beyond its start.
pub const PROBE_LINES: usize = 300;
/// Fewest hands for a verdict at the end of a shorter session.
pub const MIN_HANDS: usize = 8;
/// How far (as a ratio) the estimate may lie from the size read with before a warning:
/// 12 %, beyond the per-hand spread's median error and short of 4:3 against square (33 %).
pub const TOLERANCE: f64 = 1.12;

/// Whether an estimated width / height over the one read with lies further than
/// [`TOLERANCE`] from 1, either way: the size read with is likely wrong.
pub fn beyond_tolerance(ratio: f64) -> bool {
    ratio.ln().abs() > TOLERANCE.ln()
}

/// Common camera aspect ratios (width / height), with a typical size for the hint.
const COMMON: [(f64, &str, &str); 8] = [
    (1.0, "1:1", "720x720"),
    (4.0 / 3.0, "4:3", "640x480"),
    (3.0 / 4.0, "3:4 (4:3 portrait)", "480x640"),
    (16.0 / 9.0, "16:9", "1280x720"),
    (9.0 / 16.0, "9:16 (16:9 portrait)", "720x1280"),
    (3.0 / 2.0, "3:2", "1200x800"),
    (2.0 / 3.0, "2:3 (3:2 portrait)", "800x1200"),
    (16.0 / 10.0, "16:10", "1280x800"),
];

/// Collects per-hand estimates of the image's width / height.
#[derive(Debug, Default)]
pub struct AspectProbe {
    estimates: Vec<f64>,
    lines: usize,
    done: bool,
}

/// What the world landmarks say about the image size.
#[derive(Clone, Debug, PartialEq)]
pub struct AspectVerdict {
    /// The median width / height over the hands looked at.
    pub estimate: f64,
    pub hands: usize,
    /// The nearest common ratio within 6 %, with its name and a typical size.
    pub common: Option<(&'static str, &'static str)>,
}

#[derive(Deserialize)]
struct P {
    x: f64,
    y: f64,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum HandPoints {
    List(Vec<P>),
    Legacy { landmark: Vec<P> },
}

impl HandPoints {
    fn points(&self) -> &[P] {
        match self {
            HandPoints::List(v) | HandPoints::Legacy { landmark: v } => v,
        }
    }
}

#[derive(Deserialize)]
struct Line {
    #[serde(default, alias = "hand_landmarks", alias = "multi_hand_landmarks")]
    landmarks: Option<Vec<HandPoints>>,
    #[serde(
        default,
        rename = "worldLandmarks",
        alias = "hand_world_landmarks",
        alias = "multi_hand_world_landmarks"
    )]
    world: Option<Vec<HandPoints>>,
}

/// One hand's width / height estimate from its image and world x, y (least-squares scale
/// of each image axis against the same world axis, about the means); `None` for a hand
/// with no extent or scales of opposite signs.
pub fn hand_estimate(image: &[[f64; 2]], world: &[[f64; 2]]) -> Option<f64> {
    if image.len() != world.len() || image.len() < 3 {
        return None;
    }
    let n = image.len() as f64;
    let mean = |v: &[[f64; 2]], k: usize| v.iter().map(|p| p[k]).sum::<f64>() / n;
    let mut scale = [0.0; 2];
    for (k, s) in scale.iter_mut().enumerate() {
        let (mi, mw) = (mean(image, k), mean(world, k));
        let (mut num, mut den) = (0.0, 0.0);
        for (i, w) in image.iter().zip(world) {
            num += (i[k] - mi) * (w[k] - mw);
            den += (w[k] - mw) * (w[k] - mw);
        }
        *s = num / den;
    }
    // x = s·X / width and y = s·Y / height, so y's scale over x's is width / height.
    let r = scale[1] / scale[0];
    (r.is_finite() && r > 0.0).then_some(r)
}

/// The same from 21 image and 21 world landmarks.
pub fn landmarks_estimate(image: &Landmarks, world: &Landmarks) -> Option<f64> {
    let xy = |l: &Landmarks| l.map(|p| [p[0], p[1]]);
    hand_estimate(&xy(image), &xy(world))
}

impl AspectProbe {
    /// True while it still wants lines.
    pub fn wants(&self) -> bool {
        !self.done
    }

    /// Looks at one result line's hands; returns the verdict once [`PROBE_HANDS`] hands
    /// are in, or after [`PROBE_LINES`] lines from the hands it had (and then nothing more).
    pub fn feed(&mut self, line: &[u8]) -> Option<AspectVerdict> {
        if self.done {
            return None;
        }
        self.lines += 1;
        if self.lines > PROBE_LINES {
            return self.verdict();
        }
        let Ok(l) = serde_json::from_slice::<Line>(crate::io::strip_bom(line)) else {
            return None;
        };
        let (Some(image), Some(world)) = (l.landmarks, l.world) else {
            return None;
        };
        for (i, w) in image.iter().zip(&world) {
            let (i, w) = (i.points(), w.points());
            if i.len() != 21 || w.len() != 21 {
                continue;
            }
            let i: Vec<[f64; 2]> = i.iter().map(|p| [p.x, p.y]).collect();
            let w: Vec<[f64; 2]> = w.iter().map(|p| [p.x, p.y]).collect();
            if let Some(e) = hand_estimate(&i, &w) {
                self.estimates.push(e);
            }
            if self.estimates.len() >= PROBE_HANDS {
                return self.verdict();
            }
        }
        None
    }

    /// The verdict from the hands so far (at least [`MIN_HANDS`]), and no more feeding.
    pub fn verdict(&mut self) -> Option<AspectVerdict> {
        if self.done || self.estimates.len() < MIN_HANDS {
            self.done = true;
            return None;
        }
        self.done = true;
        let mut v = std::mem::take(&mut self.estimates);
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let estimate = if n % 2 == 1 {
            v[n / 2]
        } else {
            (v[n / 2 - 1] + v[n / 2]) / 2.0
        };
        let common = COMMON
            .iter()
            .map(|&(r, name, size)| ((estimate / r).ln().abs(), name, size))
            .filter(|(d, _, _)| *d <= 1.06f64.ln())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, name, size)| (name, size));
        Some(AspectVerdict {
            estimate,
            hands: n,
            common,
        })
    }
}

impl AspectVerdict {
    /// Whether reading with width / height `read_with` (1 with no size) disagrees with it.
    pub fn disagrees(&self, read_with: f64) -> bool {
        beyond_tolerance(self.estimate / read_with)
    }

    /// W0215 when the hands were read with `image_size` (none: square) and that
    /// disagrees with the verdict: what the landmarks say and the size to give. `at`
    /// (e.g. `line 31`) opens the message and labels `span`.
    pub fn warning(
        &self,
        image_size: Option<(f64, f64)>,
        at: &str,
        span: Span,
    ) -> Option<Diagnostic> {
        let read_with = image_size.map_or(1.0, |(w, h)| w / h);
        if !self.disagrees(read_with) {
            return None;
        }
        let says = match self.common {
            Some((name, _)) => format!(
                "{name}: width / height {:.2} from {} hands",
                self.estimate, self.hands
            ),
            None => format!(
                "width / height {:.2} from {} hands",
                self.estimate, self.hands
            ),
        };
        let (message, help) = match image_size {
            None => (
                format!(
                    "MediaPipe results with no image size, but their world landmarks say the image is not square ({says}): read as square, every hand is squashed, and poses are recognised less well"
                ),
                match self.common {
                    Some((name, size)) => format!("give the camera's size: --image-size {size} (or its own {name} size), or write image_width / image_height in a gesturec-session header (docs/session.md)"),
                    None => "give the camera's size with --image-size WIDTHxHEIGHT, or write image_width / image_height in a gesturec-session header (docs/session.md)".to_string(),
                },
            ),
            Some((w, h)) => (
                format!(
                    "the image size {w}x{h} (width / height {read_with:.2}) disagrees with what the MediaPipe world landmarks say ({says}): every hand is stretched, and poses are recognised less well"
                ),
                "check --image-size (or the header's image_width / image_height): width first, then height, so a portrait phone video is e.g. 720x1280".to_string(),
            ),
        };
        Some(Diagnostic::warning("W0215", format!("{at}: {message}"), span, at).with_help(help))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand in metres (x right, y down) seen by an orthographic camera of `w` x `h` pixels.
    fn line(w: f64, h: f64) -> String {
        let world: Vec<[f64; 2]> = (0..21)
            .map(|i| {
                let a = i as f64 * 0.7;
                [
                    0.04 * a.cos() + 0.002 * i as f64,
                    -0.05 * a.sin().abs() - 0.003 * i as f64,
                ]
            })
            .collect();
        let px_per_m = 3000.0;
        let pt = |p: &[f64; 2], scale: [f64; 2]| {
            format!(
                r#"{{"x":{},"y":{},"z":0.0}}"#,
                p[0] * scale[0],
                p[1] * scale[1]
            )
        };
        let img: Vec<String> = world
            .iter()
            .map(|p| {
                pt(
                    &[0.5 + p[0] * px_per_m / w, 0.5 + p[1] * px_per_m / h],
                    [1.0, 1.0],
                )
            })
            .collect();
        let wl: Vec<String> = world.iter().map(|p| pt(p, [1.0, 1.0])).collect();
        format!(
            r#"{{"timestampMs":0,"landmarks":[[{}]],"worldLandmarks":[[{}]]}}"#,
            img.join(","),
            wl.join(",")
        )
    }

    #[test]
    fn a_portrait_video_is_seen_as_nine_by_sixteen() {
        let mut p = AspectProbe::default();
        let l = line(720.0, 1280.0);
        let mut verdict = None;
        for _ in 0..PROBE_HANDS {
            assert!(verdict.is_none());
            verdict = p.feed(l.as_bytes());
        }
        let v = verdict.expect("a verdict after PROBE_HANDS hands");
        assert!((v.estimate - 0.5625).abs() < 1e-9, "{v:?}");
        assert_eq!(v.common, Some(("9:16 (16:9 portrait)", "720x1280")));
        assert!(v.disagrees(1.0));
        assert!(!v.disagrees(720.0 / 1280.0));
        assert!(v.disagrees(1280.0 / 720.0), "a swapped size is caught");
        assert!(!p.wants());
        assert_eq!(p.feed(l.as_bytes()), None, "done");
    }

    #[test]
    fn a_square_image_read_without_a_size_agrees() {
        let mut p = AspectProbe::default();
        let l = line(600.0, 600.0);
        for _ in 0..MIN_HANDS {
            assert_eq!(p.feed(l.as_bytes()), None);
        }
        let v = p.verdict().expect("enough hands at the end");
        assert!(!v.disagrees(1.0), "{v:?}");
        assert_eq!(v.common, Some(("1:1", "720x720")));
    }

    #[test]
    fn too_few_hands_or_no_world_landmarks_give_no_verdict() {
        let mut p = AspectProbe::default();
        for _ in 0..MIN_HANDS - 1 {
            p.feed(line(720.0, 1280.0).as_bytes());
        }
        assert_eq!(p.verdict(), None);
        let mut p = AspectProbe::default();
        let no_world = r#"{"timestampMs":0,"landmarks":[[{"x":0.1,"y":0.2,"z":0}]]}"#;
        for _ in 0..100 {
            assert_eq!(p.feed(no_world.as_bytes()), None);
        }
        assert_eq!(p.feed(b"not json"), None);
        assert_eq!(p.verdict(), None);
        // Lines without world landmarks: it stops looking after PROBE_LINES.
        let mut p = AspectProbe::default();
        for _ in 0..PROBE_LINES {
            p.feed(no_world.as_bytes());
        }
        assert!(p.wants());
        assert_eq!(p.feed(no_world.as_bytes()), None);
        assert!(!p.wants(), "done after PROBE_LINES lines");
        // A few hands among many lines: the verdict from them when it stops.
        let mut p = AspectProbe::default();
        let mut got = false;
        for k in 0..PROBE_LINES + 1 {
            let l = if k < MIN_HANDS {
                line(720.0, 1280.0)
            } else {
                no_world.to_string()
            };
            if let Some(v) = p.feed(l.as_bytes()) {
                assert_eq!(v.hands, MIN_HANDS);
                assert!(k == PROBE_LINES);
                got = true;
            }
        }
        assert!(got, "a verdict when it stopped looking");
        assert!(!p.wants());
    }

    #[test]
    fn legacy_dumps_are_read_too() {
        let l = line(640.0, 480.0)
            .replace(
                r#""landmarks":[["#,
                r#""multi_hand_landmarks":[{"landmark":["#,
            )
            .replace(
                r#"]],"worldLandmarks":[["#,
                r#"]}],"multi_hand_world_landmarks":[{"landmark":["#,
            )
            .replace("]]}", "]}]}");
        let mut p = AspectProbe::default();
        let mut v = None;
        for _ in 0..PROBE_HANDS {
            v = p.feed(l.as_bytes()).or(v);
        }
        let v = v.expect("a verdict");
        assert!((v.estimate - 4.0 / 3.0).abs() < 1e-9, "{v:?}");
        assert_eq!(v.common, Some(("4:3", "640x480")));
    }

    proptest::proptest! {
        #[test]
        fn any_line_is_fed_without_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
            let mut p = AspectProbe::default();
            for _ in 0..3 {
                let _ = p.feed(&bytes);
            }
            let _ = p.verdict();
            proptest::prop_assert!(!p.wants());
        }

        #[test]
        fn any_points_give_no_estimate_or_a_finite_positive_one(
            img in proptest::collection::vec(proptest::prelude::any::<[f64; 2]>(), 21),
            world in proptest::collection::vec(proptest::prelude::any::<[f64; 2]>(), 21),
        ) {
            if let Some(e) = hand_estimate(&img, &world) {
                proptest::prop_assert!(e.is_finite() && e > 0.0);
            }
        }
    }

    #[test]
    fn degenerate_hands_give_no_estimate() {
        assert_eq!(hand_estimate(&[[0.5, 0.5]; 21], &[[0.0, 0.0]; 21]), None);
        assert_eq!(hand_estimate(&[[0.5, 0.5]; 2], &[[0.0, 0.0]; 2]), None);
        let img: Vec<[f64; 2]> = (0..21).map(|i| [i as f64, -(i as f64)]).collect();
        let wl: Vec<[f64; 2]> = (0..21).map(|i| [i as f64, i as f64]).collect();
        assert_eq!(hand_estimate(&img, &wl), None, "opposite signs");
    }
}
