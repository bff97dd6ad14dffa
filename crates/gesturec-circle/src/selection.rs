//! Selection: was this robot circled? The cone argument of section 3.2.4 in
//! the robot's own image.
//!
//! Takes: one gesture (timed hand samples in pixels, with its face size) and the
//! face point. Gives: the three rules of section 4.3.3 (long enough, far enough,
//! closes its shape), the closed loop extracted from the path, and whether the
//! face lies inside it by the non-zero winding rule. Never: uses 3-D
//! information, reads the store, or changes robot state.
//!
//! Rule for real paths: the loop is the stretch of the (despiked, smoothed)
//! path between two samples i < j that are close together (gap at most
//! `close_gap_ratio` of the stretch's bounding-box diagonal), long enough to go
//! around (`min_arc_ratio` diagonals) and enclosing area; among the stretches
//! closed to within `well_closed_ratio` the longest is used (else the
//! best-closed one), and its ends are joined by a straight chord. So a lead-in (raising the hand) or a tail is cut off, a not-quite
//! closed loop is closed by its chord, an overshoot or a second turn stays part
//! of the loop, and in a self-intersecting path every lobe the hand went around
//! counts (winding number non-zero, in either direction).

use crate::config::Config;
use crate::segment::{Gesture, Sample};
use serde::Serialize;

/// What the selection reader saw in one gesture.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelectionReading {
    /// All three rules hold.
    pub is_selection: bool,
    /// The first rule that failed, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed_rule: Option<String>,
    pub t_start: f64,
    pub t_end: f64,
    /// When the loop closed (its last sample): the time of the selection record.
    pub t_loop_end: f64,
    pub duration: f64,
    pub samples: usize,
    /// Hand path length in face sizes.
    pub path: f64,
    /// Loop bounding-box diagonal in face sizes (0 if no loop).
    pub extent: f64,
    /// Gap between the loop's ends as a fraction of its diagonal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closure_gap: Option<f64>,
    /// Winding number of the loop around the face point.
    pub winding: i32,
    /// The face is inside the loop (only meaningful if `is_selection`).
    pub face_inside: bool,
    /// Signed distance from the face to the loop boundary in face sizes
    /// (positive inside): the margin of the decision.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// How far (face sizes) the smoothed loop lies inside the loop of the
    /// detections it was smoothed from (from their areas): the smoother's
    /// shrinkage of a curved path, added to the margin for the decision.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shrink: Option<f64>,
}

/// Signed (shoelace) area of a closed polygon.
fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    0.5 * (0..n)
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
}

/// Drop isolated tracker outliers: samples far from the median of their
/// neighbours (e.g. the tracker jumping to the face for one frame).
pub fn despike(samples: &[Sample], limit_px: f64) -> Vec<Sample> {
    let n = samples.len();
    if n < 5 {
        return samples.to_vec();
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let lo = i.saturating_sub(2);
        let hi = (i + 3).min(n);
        let mut us: Vec<f64> = (lo..hi).filter(|&k| k != i).map(|k| samples[k].u).collect();
        let mut vs: Vec<f64> = (lo..hi).filter(|&k| k != i).map(|k| samples[k].v).collect();
        let mu = median(&mut us);
        let mv = median(&mut vs);
        let d = ((samples[i].u - mu).powi(2) + (samples[i].v - mv).powi(2)).sqrt();
        if d <= limit_px {
            out.push(samples[i]);
        }
    }
    out
}

/// Median of a slice (reorders it); 0 for an empty slice.
/// The samples with a `None` at every missing frame of a gap longer than
/// `min_frames` typical intervals (the median interval), the missing times
/// spread evenly over the gap. `min_frames` <= 0: no filling.
pub fn fill_gaps(samples: &[Sample], min_frames: f64) -> Vec<(f64, Option<[f64; 2]>)> {
    let mut out: Vec<(f64, Option<[f64; 2]>)> = Vec::with_capacity(samples.len() + 8);
    let dt_typ = if min_frames > 0.0 && samples.len() >= 3 {
        let mut d: Vec<f64> = samples.windows(2).map(|w| w[1].t - w[0].t).collect();
        median(&mut d)
    } else {
        0.0
    };
    for (i, s) in samples.iter().enumerate() {
        if dt_typ > 0.0 && i > 0 {
            let gap = s.t - samples[i - 1].t;
            if gap > min_frames * dt_typ {
                let m = ((gap / dt_typ).round() as usize)
                    .saturating_sub(1)
                    .min(1000);
                for j in 1..=m {
                    out.push((samples[i - 1].t + gap * j as f64 / (m + 1) as f64, None));
                }
            }
        }
        out.push((s.t, Some([s.u, s.v])));
    }
    out
}

pub fn median(xs: &mut [f64]) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    // Linear-time selection, not a sort (called for every face detection).
    let n = xs.len();
    let (lo, mid, _) = xs.select_nth_unstable_by(n / 2, |a, b| a.total_cmp(b));
    let m = *mid;
    if n % 2 == 1 {
        m
    } else {
        let below = lo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + m)
    }
}

/// Centred moving average over `w` samples (w odd; smaller at the ends).
pub fn smooth(samples: &[Sample], w: usize) -> Vec<[f64; 2]> {
    let n = samples.len();
    let h = w / 2;
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(h);
            let hi = (i + h + 1).min(n);
            let k = (hi - lo) as f64;
            let (su, sv) = samples[lo..hi]
                .iter()
                .fold((0.0, 0.0), |(a, b), s| (a + s.u, b + s.v));
            [su / k, sv / k]
        })
        .collect()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Winding number of the closed polygon `poly` (last vertex joined to the
/// first) around `p`.
pub fn winding_number(poly: &[[f64; 2]], p: [f64; 2]) -> i32 {
    let n = poly.len();
    if n < 3 {
        return 0;
    }
    let mut wn = 0;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let is_left = (b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1]);
        if a[1] <= p[1] {
            if b[1] > p[1] && is_left > 0.0 {
                wn += 1;
            }
        } else if b[1] <= p[1] && is_left < 0.0 {
            wn -= 1;
        }
    }
    wn
}

/// Distance from `p` to the closed polygon's boundary.
pub fn boundary_distance(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
        best = best.min(dist(p, q));
    }
    best
}

/// Area swept by the closed polygon around its centroid: the sum of the
/// absolute triangle areas. Equals the area of a loop that is star-shaped
/// around its centroid, counts both lobes of a figure eight, and is zero for
/// a path that goes out and back along a line.
pub fn swept_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let (su, sv) = poly
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let c = [su / n as f64, sv / n as f64];
    (0..n)
        .map(|k| {
            let a = poly[k];
            let b = poly[(k + 1) % n];
            cross([a[0] - c[0], a[1] - c[1]], [b[0] - c[0], b[1] - c[1]]).abs()
        })
        .sum::<f64>()
        * 0.5
}

/// The loop found in a path: index range (inclusive), gap ratio, diagonal (px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopFit {
    pub i: usize,
    pub j: usize,
    pub gap_ratio: f64,
    pub diag: f64,
}

/// Find the best-closed loop in a path (see the module comment).
pub fn find_loop(pts: &[[f64; 2]], scale: f64, cfg: &Config) -> Option<LoopFit> {
    find_loops(pts, scale, cfg).map(|x| x.0)
}

/// The loop of `find_loop` and the longest stretch closed to within
/// `close_gap_ratio` that encloses area (its superset when the best-closed
/// loop is a sub-loop, e.g. where the raise crosses the circle).
pub fn find_loops(pts: &[[f64; 2]], scale: f64, cfg: &Config) -> Option<(LoopFit, LoopFit)> {
    let n = pts.len();
    if n < 4 {
        return None;
    }
    // Prefix sums of arc length and of the shoelace cross products.
    let mut arc = vec![0.0; n];
    let mut cr = vec![0.0; n];
    for k in 1..n {
        arc[k] = arc[k - 1] + dist(pts[k - 1], pts[k]);
        cr[k] = cr[k - 1] + cross(pts[k - 1], pts[k]);
    }
    let min_diag = cfg.min_extent * scale;
    let min_len = (cfg.min_samples / 2).max(4);
    let min_diag2 = min_diag * min_diag * (1.0 - 1e-9);
    let open2 = cfg.close_gap_ratio * cfg.close_gap_ratio * (1.0 + 1e-9);
    // Best by closure (smallest gap ratio) and, among the well-closed ones,
    // the longest.
    let mut best_gap: Option<(f64, f64, LoopFit)> = None;
    let mut best_long: Option<(f64, LoopFit)> = None;
    let mut best_any: Option<(f64, LoopFit)> = None;
    for i in 0..n {
        let (mut minu, mut maxu, mut minv, mut maxv) = (pts[i][0], pts[i][0], pts[i][1], pts[i][1]);
        for j in (i + 1)..n {
            minu = minu.min(pts[j][0]);
            maxu = maxu.max(pts[j][0]);
            minv = minv.min(pts[j][1]);
            maxv = maxv.max(pts[j][1]);
            if j - i < min_len {
                continue;
            }
            // Pairs clearly too small or too open are passed over without a
            // square root (the margin of 1e-9 leaves every pair near a
            // threshold to the exact tests below, so none is decided
            // differently): most pairs of a gesture end far apart.
            let d2 = (maxu - minu).powi(2) + (maxv - minv).powi(2);
            let g2 = (pts[i][0] - pts[j][0]).powi(2) + (pts[i][1] - pts[j][1]).powi(2);
            if d2 < min_diag2 || g2 > open2 * d2 {
                continue;
            }
            let diag = d2.sqrt();
            if diag < min_diag || diag <= 0.0 {
                continue;
            }
            let gap = dist(pts[i], pts[j]);
            let ratio = gap / diag;
            if ratio > cfg.close_gap_ratio {
                continue;
            }
            let len = arc[j] - arc[i];
            if len < cfg.min_arc_ratio * diag {
                continue;
            }
            let fit = LoopFit {
                i,
                j,
                gap_ratio: ratio,
                diag,
            };
            let better_gap = match &best_gap {
                None => true,
                Some((br, bl, _)) => {
                    ratio < *br - 1e-9 || ((ratio - *br).abs() <= 1e-9 && len > *bl)
                }
            };
            let better_long = ratio <= cfg.well_closed_ratio
                && best_long.as_ref().is_none_or(|(bl, _)| len > *bl);
            let better_any = best_any.as_ref().is_none_or(|(bl, _)| len > *bl);
            if !(better_gap || better_long || better_any) {
                continue;
            }
            // Encloses area: the signed (shoelace) area, or, when lobes of
            // opposite turning cancel it (a figure eight), the area swept
            // around the stretch's centroid.
            let need = cfg.min_area_ratio * diag * diag;
            let area = 0.5 * (cr[j] - cr[i] + cross(pts[j], pts[i]));
            if area.abs() < need && swept_area(&pts[i..=j]) < need {
                continue;
            }
            if better_gap {
                best_gap = Some((ratio, len, fit));
            }
            if better_long {
                best_long = Some((len, fit));
            }
            if better_any {
                best_any = Some((len, fit));
            }
        }
    }
    let first = best_long.map(|b| b.1).or(best_gap.map(|b| b.2))?;
    Some((first, best_any.map_or(first, |b| b.1)))
}

/// Read one gesture as a possible selection, with the default noise (for
/// callers without a face track).
pub fn read_selection(g: &Gesture, face: [f64; 2], cfg: &Config) -> SelectionReading {
    read_selection_with(g, face, &[], cfg.noise_default_px, cfg)
}

/// Read one gesture as a possible selection. `faces` are the face's recent
/// detections (for the hysteresis band of the inside test) and `sigma` the
/// tracker's pixel noise (for the smoother and the outlier limit).
pub fn read_selection_with(
    g: &Gesture,
    face: [f64; 2],
    faces: &[[f64; 2]],
    sigma: f64,
    cfg: &Config,
) -> SelectionReading {
    let scale = g.scale;
    let clean = despike(&g.samples, (cfg.gate_min * scale).max(4.0 * sigma));
    // Missing frames inside the gesture (dropouts, gated detections) are
    // filled with the smoother's estimate, so a long gap is bridged by the
    // hand's own motion rather than a chord (`gap_fill`).
    let aug = fill_gaps(&clean, cfg.gap_fill);
    let pts = crate::track::smooth_path_gaps(&aug, sigma.max(cfg.noise_floor_px), scale, cfg);
    // Index of every point of `pts` in `clean` (the last real sample at or
    // before it): the loop's times and its raw area come from real samples.
    let real_of: Vec<usize> = {
        let mut k = 0usize;
        let mut out = Vec::with_capacity(aug.len());
        for (i, a) in aug.iter().enumerate() {
            if i > 0 && a.1.is_some() {
                k += 1;
            }
            out.push(k);
        }
        out
    };
    let path: f64 = pts.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>() / scale;
    let duration = g.t_end - g.t_start;
    let mut r = SelectionReading {
        is_selection: false,
        failed_rule: None,
        t_start: g.t_start,
        t_end: g.t_end,
        t_loop_end: g.t_end,
        duration,
        samples: clean.len(),
        path,
        extent: 0.0,
        closure_gap: None,
        winding: 0,
        face_inside: false,
        margin: None,
        shrink: None,
    };
    if duration < cfg.min_duration || clean.len() < cfg.min_samples {
        r.failed_rule = Some(format!(
            "1 long enough: {:.2} s and {} samples (need {:.2} s and {})",
            duration,
            clean.len(),
            cfg.min_duration,
            cfg.min_samples
        ));
        return r;
    }
    if path < cfg.min_path {
        r.failed_rule = Some(format!(
            "2 far enough: path {:.2} face sizes (need {:.2})",
            path, cfg.min_path
        ));
        return r;
    }
    let Some((fit0, wide)) = find_loops(&pts, scale, cfg) else {
        r.failed_rule = Some("3 closes its shape: no closed loop in the hand path".into());
        return r;
    };
    let fit = if cfg.wide_loop
        && wide != fit0
        && winding_number(&pts[fit0.i..=fit0.j], face) == 0
        && winding_number(&pts[wide.i..=wide.j], face) != 0
        && boundary_distance(&pts[wide.i..=wide.j], face) >= cfg.wide_loop_margin * scale
    {
        wide
    } else {
        fit0
    };
    let poly = &pts[fit.i..=fit.j];
    r.extent = fit.diag / scale;
    r.closure_gap = Some(fit.gap_ratio);
    // The loop closed when the hand arrived where it ends, not at the end of
    // the hold that may follow (the longest well-closed stretch can run into it).
    let tol = (cfg.well_closed_ratio * fit.diag).max(2.0 * sigma);
    let mut k = fit.j;
    while k > fit.i + 1 && dist(pts[k - 1], pts[fit.j]) <= tol {
        k -= 1;
    }
    r.t_loop_end = clean[real_of[k]].t;
    r.is_selection = true;
    r.winding = winding_number(poly, face);
    let d = boundary_distance(poly, face) / scale;
    let inside = r.winding != 0;
    // The smoother pulls a curved path inwards (more so the heavier the
    // noise, the more it averages), which biases the test towards "outside"
    // for a face near the boundary. The shoelace area of the raw detections
    // is an unbiased estimate of the loop's true area (independent zero-mean
    // noise does not change its expectation), so the shrinkage, as a uniform
    // inward offset, is (raw area - smoothed area) / smoothed perimeter, and
    // the boundary is moved back out by it.
    let shrink = if cfg.shrink_correction {
        // Filled frames have no detection: they count at their smoothed
        // place in both areas, so only real stretches measure the shrinkage.
        let raw: Vec<[f64; 2]> = (fit.i..=fit.j)
            .map(|i| aug[i].1.unwrap_or(pts[i]))
            .collect();
        let perim: f64 = poly.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>()
            + dist(poly[poly.len() - 1], poly[0]);
        let gap = polygon_area(&raw).abs() - polygon_area(poly).abs();
        if perim > 0.0 {
            (gap / perim / scale).max(0.0)
        } else {
            0.0
        }
    } else {
        0.0
    };
    r.shrink = Some(shrink);
    let signed = if inside { d } else { -d };
    r.face_inside = if cfg.inside_margin <= 0.0 || d >= cfg.inside_margin || faces.len() < 3 {
        signed + shrink > 0.0
    } else {
        // Hysteresis band: too close to the boundary to trust one point; the
        // majority of the face's recent detections decides.
        let wound = faces
            .iter()
            .filter(|f| winding_number(poly, **f) != 0)
            .count();
        2 * wound > faces.len()
    };
    r.margin = Some(if inside { d } else { -d });
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::EndReason;

    fn gesture(points: &[(f64, f64)], dt: f64) -> Gesture {
        let samples: Vec<Sample> = points
            .iter()
            .enumerate()
            .map(|(k, &(u, v))| Sample {
                t: k as f64 * dt,
                u,
                v,
            })
            .collect();
        Gesture {
            t_start: 0.0,
            t_end: (points.len() - 1) as f64 * dt,
            samples,
            scale: 30.0,
            ended: EndReason::Slow,
        }
    }

    fn circle(cx: f64, cy: f64, r: f64, turns: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * turns * k as f64 / (n - 1) as f64;
                (cx + r * a.cos(), cy + r * a.sin())
            })
            .collect()
    }

    /// A circle whose detections miss a stretch of a quarter turn and more
    /// (a long dropout): the chord across the gap would cut the face near
    /// that side out; the filled gap follows the hand's motion instead.
    #[test]
    fn a_long_dropout_is_filled_along_the_motion_not_by_a_chord() {
        // 1.05 turns in 36 frames at 15 fps, radius 60 px (2 face sizes).
        let pts = circle(300.0, 200.0, 60.0, 1.05, 36);
        let mut g = gesture(&pts, 1.0 / 15.0);
        // Frames 14-23 (10 frames, 100 degrees) missing.
        g.samples.retain(|s| {
            let k = (s.t * 15.0).round() as usize;
            !(14..24).contains(&k)
        });
        // The face 18 px (0.6 face sizes) in from the middle of the gap is
        // inside the circle, but the chord across a 100-degree gap passes
        // 60 (1 - cos 50 deg) = 21 px in from the circle and cuts it out.
        let a = std::f64::consts::TAU * 1.05 * 18.5 / 35.0;
        let face = [300.0 + 42.0 * a.cos(), 200.0 + 42.0 * a.sin()];
        let chord = Config {
            gap_fill: 0.0,
            ..Config::default()
        };
        let r0 = read_selection(&g, face, &chord);
        assert!(r0.is_selection && !r0.face_inside, "{r0:?}");
        let r1 = read_selection(&g, face, &Config::default());
        assert!(r1.is_selection && r1.face_inside, "{r1:?}");
        // A face outside the circle on that side stays outside.
        let out = [300.0 + 75.0 * a.cos(), 200.0 + 75.0 * a.sin()];
        assert!(!read_selection(&g, out, &Config::default()).face_inside);
    }

    #[test]
    fn fill_gaps_adds_the_missing_frames_only_for_long_gaps() {
        let mk = |ts: &[f64]| -> Vec<Sample> {
            ts.iter().map(|&t| Sample { t, u: t, v: 0.0 }).collect()
        };
        let s = mk(&[0.0, 0.1, 0.2, 0.4, 0.5, 1.0, 1.1]);
        // A one-frame gap (0.2 -> 0.4) is left alone at 3.5 frames; the
        // five-frame one (0.5 -> 1.0) gets its four missing frames.
        let f = fill_gaps(&s, 3.5);
        assert_eq!(f.len(), s.len() + 4);
        assert_eq!(f.iter().filter(|x| x.1.is_none()).count(), 4);
        assert!(f.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(fill_gaps(&s, 0.0).len(), s.len());
        assert_eq!(fill_gaps(&s, 1.5).len(), s.len() + 5);
    }

    #[test]
    fn winding_of_square() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(winding_number(&sq, [0.5, 0.5]).abs(), 1);
        assert_eq!(winding_number(&sq, [1.5, 0.5]), 0);
        let mut rev = sq;
        rev.reverse();
        assert_eq!(
            winding_number(&rev, [0.5, 0.5]),
            -winding_number(&sq, [0.5, 0.5])
        );
    }

    #[test]
    fn closed_circle_selects_centre_not_outside() {
        let g = gesture(&circle(300.0, 200.0, 60.0, 1.0, 60), 1.0 / 30.0);
        let r = read_selection(&g, [300.0, 200.0], &Config::default());
        assert!(r.is_selection && r.face_inside, "{r:?}");
        let r = read_selection(&g, [400.0, 200.0], &Config::default());
        assert!(r.is_selection && !r.face_inside, "{r:?}");
    }

    #[test]
    fn not_quite_closed_and_overshoot() {
        let cfg = Config::default();
        for turns in [0.88, 0.93, 1.15, 1.3, 2.0] {
            let g = gesture(&circle(300.0, 200.0, 60.0, turns, 70), 1.0 / 30.0);
            let r = read_selection(&g, [300.0, 200.0], &cfg);
            assert!(r.is_selection && r.face_inside, "turns {turns}: {r:?}");
        }
        // Half a circle is not a closed shape.
        let g = gesture(&circle(300.0, 200.0, 60.0, 0.5, 40), 1.0 / 30.0);
        assert!(!read_selection(&g, [300.0, 200.0], &cfg).is_selection);
    }

    #[test]
    fn lead_in_and_tail_are_cut_off() {
        // Raise from far below, circle, then a tail off to the right: the face
        // at the tail's end area must not count, the centre must.
        let mut pts: Vec<(f64, f64)> = (0..15).map(|k| (360.0, 400.0 - k as f64 * 10.0)).collect();
        pts.extend(circle(300.0, 200.0, 60.0, 1.0, 60));
        pts.extend((0..15).map(|k| (360.0 + k as f64 * 12.0, 200.0)));
        let g = gesture(&pts, 1.0 / 30.0);
        let r = read_selection(&g, [300.0, 200.0], &Config::default());
        assert!(r.is_selection && r.face_inside, "{r:?}");
        let r = read_selection(&g, [360.0, 330.0], &Config::default());
        assert!(!r.face_inside, "{r:?}");
    }

    #[test]
    fn raise_crossing_a_loop_that_falls_short_still_selects() {
        // A thin ellipse drawn 0.9 of a turn from its top right, reached by a
        // raise from the hip that crosses its bottom: the raise and the
        // circle close a small lobe exactly (gap 0), the real loop only to
        // ~0.2 of its diagonal. The face at the left of the ellipse is
        // inside what the user circled.
        let (cx, cy, a, b) = (340.0, 200.0, 70.0, 22.0);
        let t0 = (-70.0f64).to_radians();
        let start = (cx + a * t0.cos(), cy + b * t0.sin());
        let mut pts: Vec<(f64, f64)> = (0..20)
            .map(|k| {
                let f = k as f64 / 20.0;
                (280.0 + f * (start.0 - 280.0), 360.0 + f * (start.1 - 360.0))
            })
            .collect();
        pts.extend((0..60).map(|k| {
            let t = t0 + std::f64::consts::TAU * 0.9 * k as f64 / 59.0;
            (cx + a * t.cos(), cy + b * t.sin())
        }));
        let g = gesture(&pts, 1.0 / 30.0);
        let cfg = Config::default();
        let r = read_selection(&g, [300.0, 200.0], &cfg);
        assert!(r.is_selection && r.face_inside, "{r:?}");
        // Without the widest loop the best-closed lobe decides: outside.
        let narrow = Config {
            wide_loop: false,
            ..Config::default()
        };
        let r = read_selection(&g, [300.0, 200.0], &narrow);
        assert!(r.is_selection && !r.face_inside, "{r:?}");
        // A face below the ellipse, near the raise, is not added.
        let r = read_selection(&g, [300.0, 260.0], &cfg);
        assert!(!r.face_inside, "{r:?}");
    }

    #[test]
    fn figure_eight_both_lobes_count() {
        let pts: Vec<(f64, f64)> = (0..80)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 79.0;
                (300.0 + 80.0 * a.sin(), 200.0 + 40.0 * (2.0 * a).sin())
            })
            .collect();
        let g = gesture(&pts, 1.0 / 30.0);
        let cfg = Config::default();
        for face in [[340.0, 200.0], [260.0, 200.0]] {
            let r = read_selection(&g, face, &cfg);
            assert!(r.is_selection && r.face_inside, "{face:?} {r:?}");
        }
    }

    #[test]
    fn rules_reject_short_small_and_straight() {
        let cfg = Config::default();
        let short = gesture(&circle(300.0, 200.0, 60.0, 1.0, 8), 1.0 / 30.0);
        assert!(read_selection(&short, [300.0, 200.0], &cfg)
            .failed_rule
            .unwrap()
            .starts_with('1'));
        let tiny = gesture(&circle(300.0, 200.0, 3.0, 1.0, 60), 1.0 / 30.0);
        assert!(read_selection(&tiny, [300.0, 200.0], &cfg)
            .failed_rule
            .unwrap()
            .starts_with('2'));
        let line: Vec<(f64, f64)> = (0..60)
            .map(|k| (200.0 + 5.0 * (k as f64 - 30.0).abs(), 200.0))
            .collect();
        let r = read_selection(&gesture(&line, 1.0 / 30.0), [250.0, 200.0], &cfg);
        assert!(r.failed_rule.unwrap().starts_with('3'));
    }

    #[test]
    fn despike_removes_jump_to_face() {
        let mut s: Vec<Sample> = (0..20)
            .map(|k| Sample {
                t: k as f64,
                u: k as f64,
                v: 0.0,
            })
            .collect();
        s[10].u = 500.0;
        let d = despike(&s, 30.0);
        assert_eq!(d.len(), 19);
        assert!(d.iter().all(|x| x.u < 100.0));
    }
}
