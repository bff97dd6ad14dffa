//! Track: robust filtering of one robot's hand and face detections.
//!
//! Takes: raw per-frame detections in pixels (a hand point or none, a face box
//! or none), the current face size (the unit of every threshold) and the
//! tracker's pixel noise as estimated from the face's own jitter. Gives: a
//! constant-velocity Kalman filter of the hand (position, velocity and the
//! velocity's variance, so that the segmenter can ask whether a motion is
//! significant given the noise and the actual sample times), outlier gating by
//! distance (a detection too far from the prediction is dropped; a run of
//! consistent detections re-acquires the track), dropout bridging (missing
//! frames only predict), a zero-lag Rauch-Tung-Striebel smoother for a whole
//! gesture, and a robust face estimate (median, gated by distance and size,
//! with the noise as a scaled median absolute deviation). Never: looks at
//! other robots, reads the store, or decides what a motion means.
//!
//! Why a Kalman filter with the measured noise: the measurement variance R is
//! the tracker's own jitter, so at high noise the filter averages over a longer
//! time and at low noise it follows the hand closely. The velocity noise of a
//! still hand grows only as sigma^(1/4) (steady state of the constant-velocity
//! filter: P_vv = sqrt(2) q^(3/4) (sigma^2 dt)^(1/4)), instead of linearly as
//! for a fixed-window slope.

use crate::config::Config;
use crate::input::Face;
use crate::segment::Sample;
use std::collections::VecDeque;

/// One filtered hand state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    pub t: f64,
    /// Filtered position (px; the fast filter).
    pub u: f64,
    pub v: f64,
    /// Filtered velocity (px/s; the slow filter).
    pub vu: f64,
    pub vv: f64,
    /// Variance of each velocity component (px^2/s^2).
    pub var_vel: f64,
    /// The accepted measurement of this frame, if any (gated raw detection).
    pub meas: Option<[f64; 2]>,
    /// The hold test: displacement (px) of the least-squares line through
    /// the accepted detections of the last `hold_window` s, and whether it is
    /// below max(`hold_speed` x `hold_window` face sizes, `hold_z` x its
    /// noise sd). None when
    /// the window holds fewer than 3 detections.
    pub disp: f64,
    pub hold: Option<bool>,
}

impl TrackPoint {
    /// Speed in face sizes per second.
    pub fn speed(&self, scale: f64) -> f64 {
        (self.vu * self.vu + self.vv * self.vv).sqrt() / scale
    }
    /// Standard deviation of the speed of a still hand, in face sizes per
    /// second (a Rayleigh variable with this sigma per axis).
    pub fn speed_sd(&self, scale: f64) -> f64 {
        self.var_vel.max(0.0).sqrt() / scale
    }
}

/// What happened to one hand detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gate {
    Accepted,
    /// Too far from the prediction: an outlier (counted, not used).
    Rejected,
    /// No detection in this frame: prediction only.
    Missing,
    /// The track was (re-)started at this detection.
    Started,
}

/// Two constant-velocity Kalman filters on the same gated detections, both
/// axes sharing one covariance (same sample times, same noise): a *fast* one
/// (process noise `gate_accel`) that follows the circling hand and gates
/// outliers against its prediction, and a *slow* one (`track_accel`) whose
/// velocity is the noise-robust speed used to find motion and holds.
#[derive(Debug, Clone, Default)]
pub struct HandTrack {
    x: [[f64; 2]; 2],
    p: [[f64; 2]; 2],
    xs: [[f64; 2]; 2],
    ps: [[f64; 2]; 2],
    t: f64,
    live: bool,
    last_meas_t: f64,
    rejected: Vec<(f64, [f64; 2])>,
    window: VecDeque<(f64, [f64; 2])>,
    hold: (f64, Option<bool>),
    pub outliers: usize,
}

/// Displacement over the window of the least-squares line through the
/// points, and its noise sd per axis for pixel noise `sigma`.
fn window_displacement(w: &VecDeque<(f64, [f64; 2])>, span: f64, sigma: f64) -> Option<(f64, f64)> {
    let n = w.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let t0 = w[0].0;
    let mt = w.iter().map(|x| x.0 - t0).sum::<f64>() / nf;
    let mu = w.iter().map(|x| x.1[0]).sum::<f64>() / nf;
    let mv = w.iter().map(|x| x.1[1]).sum::<f64>() / nf;
    let (mut stt, mut stu, mut stv) = (0.0, 0.0, 0.0);
    for x in w {
        let dt = x.0 - t0 - mt;
        stt += dt * dt;
        stu += dt * (x.1[0] - mu);
        stv += dt * (x.1[1] - mv);
    }
    if stt <= 0.0 {
        return None;
    }
    let d = ((stu / stt).powi(2) + (stv / stt).powi(2)).sqrt() * span;
    Some((d, sigma * span / stt.sqrt()))
}

fn predict(p: &mut [[f64; 2]; 2], x: &mut [[f64; 2]; 2], dt: f64, q: f64) {
    for ax in x.iter_mut() {
        ax[0] += dt * ax[1];
    }
    let (p00, p01, p11) = (p[0][0], p[0][1], p[1][1]);
    let n00 = p00 + 2.0 * dt * p01 + dt * dt * p11 + q * dt * dt * dt / 3.0;
    let n01 = p01 + dt * p11 + q * dt * dt / 2.0;
    let n11 = p11 + q * dt;
    *p = [[n00, n01], [n01, n11]];
}

fn update(p: &mut [[f64; 2]; 2], x: &mut [[f64; 2]; 2], z: [f64; 2], r: f64) {
    let s = p[0][0] + r;
    let k0 = p[0][0] / s;
    let k1 = p[0][1] / s;
    for (ax, zi) in x.iter_mut().zip(z) {
        let y = zi - ax[0];
        ax[0] += k0 * y;
        ax[1] += k1 * y;
    }
    let (p00, p01, p11) = (p[0][0], p[0][1], p[1][1]);
    *p = [
        [(1.0 - k0) * p00, (1.0 - k0) * p01],
        [(1.0 - k0) * p01, p11 - k1 * p01],
    ];
}

/// Process noise spectral density (px^2/s^3) for a face of `scale` px and a
/// white acceleration of `accel` face sizes / s^1.5.
fn q_of(scale: f64, accel: f64) -> f64 {
    (accel * scale).powi(2)
}

impl HandTrack {
    /// Prefetch what the next step works on (see `Robot::prefetch`).
    #[inline]
    pub(crate) fn prefetch(&self) {
        let (a, b) = self.window.as_slices();
        prefetch_slice(a);
        prefetch_slice(b);
    }

    pub fn new() -> Self {
        Self::default()
    }

    pub fn is_live(&self) -> bool {
        self.live
    }

    fn start(&mut self, t: f64, z: [f64; 2], sigma: f64, scale: f64) {
        self.x = [[z[0], 0.0], [z[1], 0.0]];
        // Unknown velocity: a hand moves at up to a few face sizes per second.
        let vs = 3.0 * scale;
        self.p = [[sigma * sigma, 0.0], [0.0, vs * vs]];
        self.xs = self.x;
        self.ps = self.p;
        self.t = t;
        self.live = true;
        self.last_meas_t = t;
        self.rejected.clear();
        self.window.clear();
        self.window.push_back((t, z));
        self.hold = (0.0, None);
    }

    fn push_window(&mut self, t: f64, z: [f64; 2], sigma: f64, scale: f64, cfg: &Config) {
        self.window.push_back((t, z));
        while self
            .window
            .front()
            .is_some_and(|f| f.0 <= t - cfg.hold_window)
        {
            self.window.pop_front();
        }
        self.hold = match window_displacement(&self.window, cfg.hold_window, sigma) {
            Some((d, sd)) => (
                d,
                Some(d <= (cfg.hold_speed * cfg.hold_window * scale).max(cfg.hold_z * sd)),
            ),
            None => (0.0, None),
        };
    }

    /// Feed one frame. `sigma` is the pixel noise, `scale` the face size (px).
    pub fn step(
        &mut self,
        t: f64,
        hand: Option<[f64; 2]>,
        sigma: f64,
        scale: f64,
        cfg: &Config,
    ) -> (Gate, Option<TrackPoint>) {
        self.step_near_face(t, hand, None, sigma, scale, cfg)
    }

    /// As `step`, knowing where the face is (`face`: the face estimate's
    /// centre), so that a detection of the face instead of the hand is gated
    /// even when the hand is within the `gate_min` floor of the face.
    pub fn step_near_face(
        &mut self,
        t: f64,
        hand: Option<[f64; 2]>,
        face: Option<[f64; 2]>,
        sigma: f64,
        scale: f64,
        cfg: &Config,
    ) -> (Gate, Option<TrackPoint>) {
        let r = sigma * sigma;
        if self.live && t - self.last_meas_t > cfg.max_gap {
            // Bridged as long as it could be; now the track is lost.
            self.live = false;
        }
        let Some(z) = hand else {
            if !self.live {
                return (Gate::Missing, None);
            }
            let dt = (t - self.t).max(0.0);
            predict(&mut self.p, &mut self.x, dt, q_of(scale, cfg.gate_accel));
            predict(&mut self.ps, &mut self.xs, dt, q_of(scale, cfg.track_accel));
            self.t = t;
            return (Gate::Missing, Some(self.point(None)));
        };
        if !self.live {
            self.start(t, z, sigma, scale);
            return (Gate::Started, Some(self.point(Some(z))));
        }
        let dt = (t - self.t).max(0.0);
        let mut p = self.p;
        let mut x = self.x;
        predict(&mut p, &mut x, dt, q_of(scale, cfg.gate_accel));
        predict(&mut self.ps, &mut self.xs, dt, q_of(scale, cfg.track_accel));
        let d2 = (z[0] - x[0][0]).powi(2) + (z[1] - x[1][0]).powi(2);
        let s = p[0][0] + r;
        let gate = (cfg.gate_sigma * cfg.gate_sigma * 2.0 * s).max((cfg.gate_min * scale).powi(2));
        // While the hand holds still, a detection is the face rather than the
        // hand when it is close to the face (within `face_outlier_z` of its
        // noise), far from the held hand (more than as many standard
        // deviations of the prediction), and nearer to the face than to the
        // hand. Only in a hold: there the prediction is sharp, and one such
        // detection would break the hold test and run the gesture on into
        // the next one; in motion (a small fast circle round the face at a
        // low frame rate) the prediction lags and real detections near the
        // face would be lost. Under heavy noise, where the two cannot be told
        // apart, nothing is dropped.
        let at_face = self.hold.1 == Some(true)
            && face.is_some_and(|f| {
                let df2 = (z[0] - f[0]).powi(2) + (z[1] - f[1]).powi(2);
                let sf = r + (cfg.face_outlier_spread * scale).powi(2);
                let k2 = cfg.face_outlier_z.powi(2);
                df2 <= k2 * sf && d2 > k2 * s && df2 / sf < d2 / s
            });
        if d2 > gate || at_face {
            // An outlier, unless the hand really is somewhere else now: a run
            // of detections that agree with each other re-acquires the track.
            self.outliers += 1;
            self.rejected.push((t, z));
            let near = cfg.gate_min * scale;
            let last = self.rejected.len();
            let consistent = last >= cfg.reacquire_frames.max(1)
                && self.rejected[last - cfg.reacquire_frames.max(1)..]
                    .windows(2)
                    .all(|w| {
                        ((w[0].1[0] - w[1].1[0]).powi(2) + (w[0].1[1] - w[1].1[1]).powi(2)).sqrt()
                            <= near
                    });
            let k = cfg.reacquire_frames.max(2);
            let moving = cfg.reacquire_moving && last >= k && {
                let run = &self.rejected[last - k..];
                let (a, b) = (run[0], run[k - 1]);
                let tol = (3.0 * sigma).max(0.5 * near);
                b.0 > a.0
                    && run[1..k - 1].iter().all(|m| {
                        let f = (m.0 - a.0) / (b.0 - a.0);
                        let pu = a.1[0] + f * (b.1[0] - a.1[0]);
                        let pv = a.1[1] + f * (b.1[1] - a.1[1]);
                        ((m.1[0] - pu).powi(2) + (m.1[1] - pv).powi(2)).sqrt() <= tol
                    })
            };
            if consistent || moving {
                self.start(t, z, sigma, scale);
                return (Gate::Started, Some(self.point(Some(z))));
            }
            self.p = p;
            self.x = x;
            self.t = t;
            return (Gate::Rejected, Some(self.point(None)));
        }
        update(&mut p, &mut x, z, r);
        update(&mut self.ps, &mut self.xs, z, r);
        self.p = p;
        self.x = x;
        self.t = t;
        self.last_meas_t = t;
        self.rejected.clear();
        self.push_window(t, z, sigma, scale, cfg);
        (Gate::Accepted, Some(self.point(Some(z))))
    }

    fn point(&self, meas: Option<[f64; 2]>) -> TrackPoint {
        TrackPoint {
            t: self.t,
            u: self.x[0][0],
            v: self.x[1][0],
            vu: self.xs[0][1],
            vv: self.xs[1][1],
            var_vel: self.ps[1][1],
            meas,
            disp: self.hold.0,
            hold: self.hold.1,
        }
    }
}

/// Zero-lag smoothing of a whole gesture: forward constant-velocity Kalman
/// filter with the measured noise, then the Rauch-Tung-Striebel backward pass.
/// Returns one smoothed point per sample.
pub fn smooth_path(samples: &[Sample], sigma: f64, scale: f64, cfg: &Config) -> Vec<[f64; 2]> {
    let pts: Vec<(f64, Option<[f64; 2]>)> =
        samples.iter().map(|s| (s.t, Some([s.u, s.v]))).collect();
    smooth_path_gaps(&pts, sigma, scale, cfg)
}

/// As `smooth_path`, on samples of which some have no detection (`None`:
/// a missing frame): the filter only predicts there, and the smoothed point
/// is the RTS estimate at that time (in a gap, a cubic that follows the
/// velocity at both ends). The first sample must have a detection.
pub fn smooth_path_gaps(
    samples: &[(f64, Option<[f64; 2]>)],
    sigma: f64,
    scale: f64,
    cfg: &Config,
) -> Vec<[f64; 2]> {
    let n = samples.len();
    if n == 0 {
        return Vec::new();
    }
    let Some(z0) = samples[0].1 else {
        return Vec::new();
    };
    let r = (sigma * sigma).max(1e-6);
    let q = q_of(scale, cfg.path_accel);
    let mut xs = Vec::with_capacity(n);
    let mut ps = Vec::with_capacity(n);
    let mut xps = Vec::with_capacity(n);
    let mut pps = Vec::with_capacity(n);
    let vs = 3.0 * scale;
    let mut x = [[z0[0], 0.0], [z0[1], 0.0]];
    let mut p = [[r, 0.0], [0.0, vs * vs]];
    xps.push(x);
    pps.push(p);
    xs.push(x);
    ps.push(p);
    for k in 1..n {
        let dt = (samples[k].0 - samples[k - 1].0).max(0.0);
        predict(&mut p, &mut x, dt, q);
        xps.push(x);
        pps.push(p);
        if let Some(z) = samples[k].1 {
            update(&mut p, &mut x, z, r);
        }
        xs.push(x);
        ps.push(p);
    }
    // Backward pass.
    let mut out = vec![[0.0; 2]; n];
    let mut xn = xs[n - 1];
    let mut pn = ps[n - 1];
    out[n - 1] = [xn[0][0], xn[1][0]];
    for k in (0..n - 1).rev() {
        let dt = (samples[k + 1].0 - samples[k].0).max(0.0);
        let pf = ps[k];
        let pp = pps[k + 1];
        // C = Pf F^T Pp^-1, F = [[1, dt], [0, 1]]
        let a00 = pf[0][0] + dt * pf[0][1];
        let a01 = pf[0][1];
        let a10 = pf[0][1] + dt * pf[1][1];
        let a11 = pf[1][1];
        let det = pp[0][0] * pp[1][1] - pp[0][1] * pp[0][1];
        if det.abs() < 1e-12 {
            xn = xs[k];
            pn = pf;
            out[k] = [xn[0][0], xn[1][0]];
            continue;
        }
        let i00 = pp[1][1] / det;
        let i01 = -pp[0][1] / det;
        let i11 = pp[0][0] / det;
        let c = [
            [a00 * i00 + a01 * i01, a00 * i01 + a01 * i11],
            [a10 * i00 + a11 * i01, a10 * i01 + a11 * i11],
        ];
        let mut nx = xs[k];
        for ax in 0..2 {
            let d0 = xn[ax][0] - xps[k + 1][ax][0];
            let d1 = xn[ax][1] - xps[k + 1][ax][1];
            nx[ax][0] += c[0][0] * d0 + c[0][1] * d1;
            nx[ax][1] += c[1][0] * d0 + c[1][1] * d1;
        }
        // Covariance is not needed for the path; keep pn for symmetry.
        let _ = pn;
        pn = pf;
        xn = nx;
        out[k] = [xn[0][0], xn[1][0]];
    }
    out
}

/// Robust face track: the median of recent accepted detections, gated by
/// distance and size, and the pixel noise as a scaled MAD of their jitter.
#[derive(Debug, Clone, Default)]
pub struct FaceTrack {
    faces: VecDeque<(f64, Face)>,
    gated_run: usize,
    pub outliers: usize,
    /// Median face and MAD noise, recomputed once per accepted detection.
    cache: Option<(Face, Option<f64>)>,
    pushes: usize,
    /// The window's u, v and size, each kept sorted (`total_cmp`): the
    /// medians are read off in O(1) and updated in O(window) per detection,
    /// with no allocation.
    sorted: [Vec<f64>; 3],
    /// Scratch for the absolute deviations of the noise estimate.
    dev: Vec<f64>,
}

/// Insert `x` into the sorted `v`.
fn sorted_insert(v: &mut Vec<f64>, x: f64) {
    let i = v.partition_point(|y| y.total_cmp(&x).is_lt());
    v.insert(i, x);
}

/// Remove one element equal to `x` from the sorted `v`.
fn sorted_remove(v: &mut Vec<f64>, x: f64) {
    let i = v.partition_point(|y| y.total_cmp(&x).is_lt());
    if v.get(i).is_some_and(|y| y.total_cmp(&x).is_eq()) {
        v.remove(i);
    }
}

/// The median of a sorted slice, as `selection::median` computes it.
fn sorted_median(v: &[f64]) -> f64 {
    let n = v.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Ask the CPU to fetch the cache lines of `bytes` bytes from `p` (see
/// `Robot::prefetch`). A hint only: no effect on any result.
#[inline(always)]
pub(crate) fn prefetch_bytes(p: *const u8, bytes: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let mut off = 0;
        while off < bytes {
            // SAFETY: a prefetch never faults, whatever the address (it is
            // computed with wrapping arithmetic and never dereferenced), and
            // reads or writes nothing the program can observe.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off) as *const i8) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, bytes);
}

/// `prefetch_bytes` over a slice.
#[inline(always)]
pub(crate) fn prefetch_slice<T>(xs: &[T]) {
    prefetch_bytes(xs.as_ptr() as *const u8, std::mem::size_of_val(xs));
}

impl FaceTrack {
    pub fn new() -> Self {
        Self::default()
    }

    /// Prefetch what the next `push` works on (see `Robot::prefetch`).
    #[inline]
    pub(crate) fn prefetch(&self) {
        for v in &self.sorted {
            prefetch_slice(v);
        }
        let (a, b) = self.faces.as_slices();
        for s in [a, b] {
            if let (Some(x), Some(y)) = (s.first(), s.last()) {
                prefetch_bytes(x as *const _ as *const u8, 1);
                prefetch_bytes(y as *const _ as *const u8, 64);
            }
        }
    }

    pub fn clear(&mut self) {
        self.faces.clear();
        self.gated_run = 0;
        self.cache = None;
        for v in &mut self.sorted {
            v.clear();
        }
    }

    pub fn len(&self) -> usize {
        self.faces.len()
    }

    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    pub fn recent(&self) -> impl Iterator<Item = &(f64, Face)> {
        self.faces.iter()
    }

    /// Offer one detection; returns whether it was accepted.
    pub fn push(&mut self, t: f64, f: Face, cfg: &Config) -> bool {
        if self.faces.len() >= cfg.face_confirm_frames.max(3) {
            if let Some(m) = self.estimate() {
                let d = ((f.u - m.u).powi(2) + (f.v - m.v).powi(2)).sqrt();
                let ratio = f.size / m.size;
                let bad = d > cfg.face_gate * m.size
                    || !(1.0 / cfg.face_size_gate..=cfg.face_size_gate).contains(&ratio);
                if bad {
                    self.outliers += 1;
                    self.gated_run += 1;
                    if self.gated_run > cfg.face_median_frames.max(1) / 3 {
                        // The face really moved (or the first lock was wrong).
                        self.clear();
                    } else {
                        return false;
                    }
                }
            }
        }
        self.gated_run = 0;
        self.faces.push_back((t, f));
        for (v, x) in self.sorted.iter_mut().zip([f.u, f.v, f.size]) {
            sorted_insert(v, x);
        }
        while self.faces.len() > cfg.face_median_frames.max(1) {
            if let Some((_, old)) = self.faces.pop_front() {
                for (v, x) in self.sorted.iter_mut().zip([old.u, old.v, old.size]) {
                    sorted_remove(v, x);
                }
            }
        }
        self.pushes += 1;
        // The noise changes slowly: its MAD is recomputed every 8th detection.
        let noise_due = self.pushes % 8 == 1 || self.cache.is_none_or(|c| c.1.is_none());
        let old_noise = self.cache.and_then(|c| c.1);
        self.cache = self.compute(noise_due);
        if !noise_due {
            if let Some(c) = self.cache.as_mut() {
                c.1 = old_noise;
            }
        }
        true
    }

    pub fn estimate(&self) -> Option<Face> {
        self.cache.map(|c| c.0)
    }

    fn compute(&mut self, with_noise: bool) -> Option<(Face, Option<f64>)> {
        if self.faces.is_empty() {
            return None;
        }
        let m = Face {
            u: sorted_median(&self.sorted[0]),
            v: sorted_median(&self.sorted[1]),
            size: sorted_median(&self.sorted[2]),
        };
        let noise = (with_noise && self.faces.len() >= 8).then(|| {
            self.dev.clear();
            self.dev.extend(
                self.faces
                    .iter()
                    .flat_map(|(_, f)| [(f.u - m.u).abs(), (f.v - m.v).abs()]),
            );
            1.4826 * crate::selection::median(&mut self.dev)
        });
        Some((m, noise))
    }

    /// Pixel noise (sigma, px) from the face's jitter: 1.4826 x the median
    /// absolute deviation of both coordinates, at least `noise_floor_px`.
    pub fn noise_px(&self, cfg: &Config) -> f64 {
        match self.cache.and_then(|c| c.1) {
            Some(n) => n.max(cfg.noise_floor_px),
            None => cfg.noise_floor_px.max(cfg.noise_default_px),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn face_medians_kept_sorted_equal_the_selection_medians() {
        // The incremental sorted windows give exactly the medians of the
        // window as `selection::median` computes them (odd and even counts,
        // repeated values, gating and re-locks on the way).
        let cfg = Config::default();
        let mut rng = Rng::new(9);
        let mut ft = FaceTrack::new();
        for k in 0..2000 {
            let jump = if k % 500 > 480 { 80.0 } else { 0.0 };
            let f = Face {
                u: (300.0 + jump + rng.gauss(3.0)).round(),
                v: 120.0 + rng.gauss(3.0),
                size: 30.0 + rng.gauss(1.0),
            };
            ft.push(k as f64 / 30.0, f, &cfg);
            let col = |g: fn(&Face) -> f64| {
                let mut xs: Vec<f64> = ft.recent().map(|(_, f)| g(f)).collect();
                crate::selection::median(&mut xs)
            };
            let m = ft.estimate().unwrap();
            assert_eq!(m.u.to_bits(), col(|f| f.u).to_bits(), "frame {k}");
            assert_eq!(m.v.to_bits(), col(|f| f.v).to_bits(), "frame {k}");
            assert_eq!(m.size.to_bits(), col(|f| f.size).to_bits(), "frame {k}");
        }
    }

    #[test]
    fn still_hand_velocity_noise_is_small_and_grows_slowly_with_noise() {
        let cfg = Config::default();
        let mut sds = Vec::new();
        for sigma in [2.0, 8.0] {
            let mut rng = Rng::new(3);
            let mut tr = HandTrack::new();
            let mut speeds = Vec::new();
            for k in 0..300 {
                let t = k as f64 / 15.0;
                let z = [300.0 + rng.gauss(sigma), 200.0 + rng.gauss(sigma)];
                let (_, p) = tr.step(t, Some(z), sigma, 34.0, &cfg);
                if k > 60 {
                    speeds.push(p.unwrap().speed(34.0));
                }
            }
            let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
            sds.push(mean);
        }
        // Four times the noise, much less than four times the speed noise.
        assert!(sds[1] < 2.2 * sds[0], "{sds:?}");
        assert!(sds[1] < 0.6, "{sds:?}");
    }

    #[test]
    fn jump_to_face_is_gated_and_real_jump_reacquired() {
        let cfg = Config::default();
        let mut tr = HandTrack::new();
        let mut gates = Vec::new();
        for k in 0..40 {
            let t = k as f64 / 15.0;
            let z = if k == 20 {
                [500.0, 100.0]
            } else if k >= 30 {
                [100.0, 400.0]
            } else {
                [300.0, 200.0]
            };
            gates.push(tr.step(t, Some(z), 3.0, 34.0, &cfg).0);
        }
        assert_eq!(gates[20], Gate::Rejected);
        assert_eq!(gates[21], Gate::Accepted);
        assert!(gates[30..].contains(&Gate::Started), "{gates:?}");
        assert_eq!(*gates.last().unwrap(), Gate::Accepted);
    }

    /// A fast raise from rest at 10 Hz (1.5 face sizes a frame): every
    /// detection is farther than the gate from the held hand's prediction,
    /// and consecutive ones are more than a face size apart; they move
    /// steadily, so the track re-acquires the hand after three of them (it
    /// used to wait until the hand slowed down or the track was lost).
    #[test]
    fn fast_raise_from_rest_is_reacquired() {
        let run = |cfg: &Config| {
            let mut tr = HandTrack::new();
            let mut gates = Vec::new();
            for k in 0..20 {
                let t = k as f64 / 10.0;
                let z = if k < 10 {
                    [300.0, 400.0]
                } else {
                    [300.0, 400.0 - 50.0 * (k - 9) as f64]
                };
                gates.push(tr.step(t, Some(z), 2.0, 34.0, cfg).0);
            }
            gates
        };
        // With the fast filter's former acceleration (4 face sizes/s^1.5) the
        // raise is gated and the moving run re-acquires it.
        let slow_gate = Config {
            gate_accel: 4.0,
            ..Config::default()
        };
        let gates = run(&slow_gate);
        assert_eq!(gates[10..12], [Gate::Rejected, Gate::Rejected]);
        assert_eq!(gates[12], Gate::Started, "{gates:?}");
        assert_eq!(gates[13], Gate::Accepted, "{gates:?}");
        // With the default the track is following the hand by then too.
        let gates = run(&Config::default());
        assert!(
            gates[12..].iter().all(|g| *g != Gate::Rejected),
            "{gates:?}"
        );
        let still_only = Config {
            reacquire_moving: false,
            ..slow_gate
        };
        let gates = run(&still_only);
        assert!(!gates[12..15].contains(&Gate::Started), "{gates:?}");
    }

    #[test]
    fn dropouts_are_bridged_then_lost() {
        let cfg = Config::default();
        let mut tr = HandTrack::new();
        for k in 0..10 {
            tr.step(
                k as f64 / 15.0,
                Some([300.0 + k as f64, 200.0]),
                3.0,
                34.0,
                &cfg,
            );
        }
        let (g, p) = tr.step(0.8, None, 3.0, 34.0, &cfg);
        assert_eq!(g, Gate::Missing);
        assert!(p.is_some() && tr.is_live());
        let (_, p) = tr.step(0.6 + cfg.max_gap + 0.2, None, 3.0, 34.0, &cfg);
        assert!(p.is_none() && !tr.is_live());
    }

    #[test]
    fn smoother_reduces_noise_on_a_circle() {
        let cfg = Config::default();
        let mut rng = Rng::new(9);
        let truth: Vec<[f64; 2]> = (0..45)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 45.0;
                [300.0 + 80.0 * a.cos(), 200.0 + 60.0 * a.sin()]
            })
            .collect();
        let samples: Vec<Sample> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| Sample {
                t: k as f64 / 15.0,
                u: p[0] + rng.gauss(8.0),
                v: p[1] + rng.gauss(8.0),
            })
            .collect();
        let sm = smooth_path(&samples, 8.0, 34.0, &cfg);
        let err = |a: &[[f64; 2]]| -> f64 {
            a.iter()
                .zip(&truth)
                .map(|(p, q)| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2))
                .sum::<f64>()
                / truth.len() as f64
        };
        let raw: Vec<[f64; 2]> = samples.iter().map(|s| [s.u, s.v]).collect();
        assert!(err(&sm) < 0.5 * err(&raw), "{} {}", err(&sm), err(&raw));
    }

    #[test]
    fn face_noise_estimate_and_gating() {
        let cfg = Config::default();
        let mut ft = FaceTrack::new();
        let mut rng = Rng::new(4);
        for k in 0..60 {
            let f = Face {
                u: 320.0 + rng.gauss(5.0),
                v: 120.0 + rng.gauss(5.0),
                size: 34.0,
            };
            ft.push(k as f64 / 15.0, f, &cfg);
        }
        let s = ft.noise_px(&cfg);
        assert!(s > 3.5 && s < 7.0, "{s}");
        let far = Face {
            u: 100.0,
            v: 400.0,
            size: 34.0,
        };
        assert!(!ft.push(5.0, far, &cfg));
        let big = Face {
            u: 320.0,
            v: 120.0,
            size: 90.0,
        };
        assert!(!ft.push(5.1, big, &cfg));
    }
}
