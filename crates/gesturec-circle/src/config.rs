//! Config: every threshold and timer interval of the per-robot pipeline in one
//! place, with the defaults documented in docs/circle.md.
//!
//! Takes: nothing (defaults) or CLI overrides. Gives: a plain value shared by
//! the segmenter, the selection and command readers and the state machine.
//! Never: holds hidden state or reads the environment.

use serde::{Deserialize, Serialize};

/// All tunables. Distances and speeds are in *face sizes* (the face box size in
/// the robot's own image), so they do not depend on the robot's distance to
/// the user; times are in seconds of the shared time base.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Config {
    // --- face finding ---
    /// Face detections needed within `face_confirm_window` to leave face
    /// finding. The window must hold more frames than that at the lowest
    /// frame rate (10 Hz: 0.7 s is 7 frames, so 2 may be dropped or wrong).
    pub face_confirm_frames: usize,
    pub face_confirm_window: f64,
    /// The detections must agree to within this many face sizes.
    pub face_confirm_spread: f64,
    /// In `ready`, no face for this long sends the robot back to face finding.
    pub face_lost_after: f64,
    /// Number of recent face detections whose median is the face estimate.
    pub face_median_frames: usize,

    /// Face detections farther than this many face sizes from the median,
    /// or with a size off by more than the factor `face_size_gate`, are
    /// outliers (dropped and counted).
    pub face_gate: f64,
    pub face_size_gate: f64,

    // --- tracking (robust tracks: Kalman filter, gating, dropout bridging) ---
    /// Process noise of the constant-velocity hand filters: white
    /// acceleration with spectral density (accel x face size)^2 px^2/s^3.
    /// `track_accel`: the slow filter whose speed finds motion and holds;
    /// `gate_accel`: the fast filter that follows the circling hand and gates
    /// outliers (16: a circle of 3 face sizes radius in 0.8-1.2 s at 15 fps
    /// moves a face size a frame and accelerates by ~100 face sizes/s^2;
    /// with 4 the filter lagged it and gated most of its detections, see
    /// docs/circle.md, "Sixth session"); `path_accel`: the zero-lag smoother
    /// of a selection path.
    pub track_accel: f64,
    pub gate_accel: f64,
    pub path_accel: f64,
    /// A hand detection is an outlier when it is farther from the prediction
    /// than `gate_sigma` standard deviations and `gate_min` face sizes.
    pub gate_sigma: f64,
    pub gate_min: f64,
    /// This many consecutive outliers that agree with each other re-start the
    /// track there (the hand really is somewhere else).
    pub reacquire_frames: usize,
    /// Also re-acquire on a run of rejected detections that move steadily
    /// (each inner one within max(3 sigma, half a face size) of the
    /// constant-velocity line through the run's ends): a fast raise.
    pub reacquire_moving: bool,
    /// A hand detection that is better explained by the face than by the
    /// hand's prediction is an outlier (hand trackers jump to the face, and
    /// from a high camera the held hand is close to the face, inside the
    /// `gate_min` floor): within `face_outlier_z` standard deviations of the
    /// face estimate, where the face's spread is the pixel noise and
    /// `face_outlier_spread` face sizes, and nearer to it (in standard
    /// deviations) than to the prediction.
    pub face_outlier_z: f64,
    pub face_outlier_spread: f64,
    /// The pixel noise is estimated from the face's jitter (scaled MAD); never
    /// below this floor, and this value until enough faces are seen.
    pub noise_floor_px: f64,
    pub noise_default_px: f64,

    /// The hold test: the hand holds still when the least-squares line through
    /// its detections of the last `hold_window` s moves less than
    /// max(`hold_speed` x `hold_window` face sizes, `hold_z` standard
    /// deviations of that displacement under the measured noise and the
    /// actual sample times).
    pub hold_window: f64,
    pub hold_speed: f64,
    pub hold_z: f64,

    // --- segmentation (section 4.3.3) ---
    /// A gesture starts when the filtered hand speed reaches `speed_high`
    /// (face sizes / s) and `start_z` standard deviations of a still hand's
    /// speed noise ...
    pub speed_high: f64,
    pub start_z: f64,
    /// ... and ends when the hand holds still (the hold test) for `slow_time` s.
    pub slow_time: f64,
    /// A starting gesture includes the detections of this many seconds
    /// before (the filter lags the onset).
    pub start_lookback: f64,
    /// Gestures that follow each other within this many seconds are read
    /// together as one selection path (a user who hesitates mid-circle).
    pub merge_gap: f64,
    /// A gesture also ends when the hand is lost for longer than this
    /// (1 s: a tracker that loses the hand for 5-10 frames at 10-15 fps
    /// is bridged; the gap is then filled along the motion, `gap_fill`) ...
    pub max_gap: f64,
    /// ... or when it has lasted this long.
    pub max_gesture: f64,

    // --- selection rules (section 4.3.3, the three rules) ---
    /// Rule 1, long enough: seconds and hand samples in the gesture.
    pub min_duration: f64,
    pub min_samples: usize,
    /// Rule 2, far enough: path length and bounding-box diagonal of the loop.
    pub min_path: f64,
    pub min_extent: f64,
    /// Rule 3, closes its shape: gap between the loop's ends at most this
    /// fraction of the loop's bounding-box diagonal ...
    pub close_gap_ratio: f64,
    /// ... and among loops closed to within this (tighter) fraction, the
    /// longest is taken, so a second turn or a second lobe stays in the loop.
    pub well_closed_ratio: f64,
    /// ... the loop's path at least this many diagonals long ...
    pub min_arc_ratio: f64,
    /// ... and enclosing at least this fraction of the squared diagonal.
    pub min_area_ratio: f64,
    /// The selection path is smoothed by the tracker's Kalman filter and a
    /// Rauch-Tung-Striebel pass (see `track`), not by a moving average.
    /// The face is inside when the loop winds around the face estimate (the
    /// median of its recent detections). With `inside_margin` > 0, a face
    /// closer than that many face sizes to the boundary is instead decided by
    /// the majority of the face's recent detections. Off by default: on a
    /// convex loop, less than half of a noise cloud round a point just
    /// inside lies inside, so that vote is biased to "outside" as the noise
    /// grows (measured: hard arenas at 15 fps, 8 px, 460 -> 490 of 500
    /// exact groups without it; docs/circle.md).
    pub inside_margin: f64,
    /// Move the smoothed loop's boundary out by the smoother's measured
    /// shrinkage before the inside test (`selection::read_selection_with`).
    pub shrink_correction: bool,
    /// Gaps in a gesture's detections longer than this many typical frame
    /// intervals (the median interval of the gesture) are filled, before
    /// the loop is searched, with the smoother's estimate at the missing
    /// frame times (the constant-velocity RTS smoother interpolates a gap
    /// with a cubic that follows the hand's velocity at both ends), instead
    /// of a straight chord that cuts into the loop. 0 turns it off.
    pub gap_fill: f64,
    /// Stamp a selection record with the time its loop closed (true) or
    /// with the time the robot recognised it, at the end of the gesture.
    pub stamp_loop_close: bool,
    /// The face is also inside when the *widest* loop (the longest stretch
    /// closed to within `close_gap_ratio`) winds around it by at least
    /// `wide_loop_margin` face sizes. The best-closed loop can be a sub-loop:
    /// where the raise of the hand crosses the circle, or where noise or a
    /// turn a little short of a full one leaves the real loop's ends apart
    /// while an early crossing closes exactly. The margin keeps the thin
    /// wedge between a lead-in and the chord from adding neighbours.
    pub wide_loop: bool,
    pub wide_loop_margin: f64,
    /// Once another robot has posted `selected` (the circle is over in its
    /// view), a gesture in progress whose hand has held still this long
    /// (seconds) is read at once and ends if it already holds a loop,
    /// instead of waiting for the `slow_time` hold. 0 turns it off. Not in
    /// `ready`: there the first view that ends a circle early (a stretch
    /// that looks slow from there) would start the selection interval.
    pub early_end_hold: f64,
    /// At the end of the selection interval, a gesture still in progress
    /// (the hold after the circle not yet seen, e.g. at 10 fps) is read as
    /// it is; its record counts if its loop closed inside the interval.
    pub read_at_deadline: bool,

    // --- command (section 4.3.4) ---
    /// Lateral distance of the hand from the face (face sizes) that counts as
    /// pointing to one side (full confidence) ...
    pub min_lateral: f64,
    /// ... after a lateral displacement of at least this many face sizes from
    /// the hold where the circle ended to the pointing hold.
    pub min_command_motion: f64,
    /// A hold for the command is the hold test passing for this long (s).
    pub command_hold: f64,
    /// The pointing displacement must be at least this fraction lateral
    /// (|du| >= ratio x |dv|): a drop to the hip is not a command.
    pub command_lateral_ratio: f64,
    /// Pointing is read from the first hold at or after the selection
    /// interval began (t_s) minus this slack.
    pub command_start_slack: f64,

    // --- timers (section 4.3.6) ---
    /// From the first "selected" record: how long robots wait for others to
    /// declare themselves selected.
    pub selection_interval: f64,
    /// From the first command record: how long robots wait for other readings.
    pub command_interval: f64,
    /// In read command, give up after this long without any command reading.
    pub command_timeout: f64,
    /// Duration of the (simulated) work task before returning to face finding.
    pub work_time: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            face_confirm_frames: 5,
            face_confirm_window: 0.7,
            face_confirm_spread: 0.75,
            face_lost_after: 3.0,
            face_median_frames: 45,
            face_gate: 1.5,
            face_size_gate: 1.6,
            track_accel: 0.32,
            gate_accel: 16.0,
            path_accel: 5.0,
            gate_sigma: 4.0,
            gate_min: 1.0,
            reacquire_frames: 3,
            reacquire_moving: true,
            face_outlier_z: 3.0,
            face_outlier_spread: 0.15,
            noise_floor_px: 0.5,
            noise_default_px: 3.0,
            hold_window: 0.8,
            hold_speed: 1.25,
            hold_z: 2.5,
            speed_high: 1.2,
            start_z: 3.5,
            slow_time: 0.8,
            start_lookback: 0.8,
            merge_gap: 1.0,
            max_gap: 1.0,
            max_gesture: 10.0,
            min_duration: 0.6,
            min_samples: 12,
            min_path: 2.0,
            min_extent: 0.5,
            close_gap_ratio: 0.35,
            well_closed_ratio: 0.15,
            min_arc_ratio: 1.7,
            min_area_ratio: 0.08,
            inside_margin: 0.0,
            shrink_correction: true,
            gap_fill: 5.5,
            stamp_loop_close: false,
            wide_loop: true,
            wide_loop_margin: 0.1,
            early_end_hold: 0.25,
            read_at_deadline: true,
            min_lateral: 1.0,
            min_command_motion: 1.0,
            command_hold: 0.25,
            command_lateral_ratio: 0.7,
            command_start_slack: 0.2,
            selection_interval: 1.0,
            command_interval: 1.5,
            command_timeout: 6.0,
            work_time: 3.0,
        }
    }
}

impl Config {
    /// Override one parameter by name (`key=value`, value as JSON), e.g.
    /// `track_accel=0.5`: the sweeps of docs/circle.md use this.
    /// The defaults with every `KEY=VALUE` of the comma-separated environment
    /// variable `var` applied (for the diagnostics; unset: the defaults).
    pub fn from_env_sets(var: &str) -> Result<Config, String> {
        let mut cfg = Config::default();
        if let Ok(sets) = std::env::var(var) {
            for kv in sets.split(',').filter(|kv| !kv.is_empty()) {
                cfg.set(kv)?;
            }
        }
        Ok(cfg)
    }

    pub fn set(&mut self, spec: &str) -> Result<(), String> {
        let (k, v) = spec
            .split_once('=')
            .ok_or_else(|| format!("--set expects KEY=VALUE, got {spec:?}"))?;
        let mut all = serde_json::to_value(&*self).map_err(|e| e.to_string())?;
        let obj = all
            .as_object_mut()
            .ok_or_else(|| "config is not an object".to_string())?;
        if !obj.contains_key(k) {
            return Err(format!("--set: unknown parameter {k:?}"));
        }
        let val: serde_json::Value =
            serde_json::from_str(v).map_err(|e| format!("--set {k}: bad value {v:?}: {e}"))?;
        obj.insert(k.to_string(), val);
        *self = serde_json::from_value(all).map_err(|e| format!("--set {k}: {e}"))?;
        Ok(())
    }
}
