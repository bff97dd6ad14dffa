//! Config: every threshold and timer interval of the per-robot pipeline in one
//! place, with the defaults documented in docs/circle.md.
//!
//! Takes: nothing (defaults) or CLI overrides. Gives: a plain value shared by
//! the segmenter, the selection and command readers and the state machine.
//! Never: holds hidden state or reads the environment.

use serde::Serialize;

/// All tunables. Distances and speeds are in *face sizes* (the face box size in
/// the robot's own image), so they do not depend on the robot's distance to
/// the user; times are in seconds of the shared time base.
#[derive(Debug, Clone, Serialize)]
pub struct Config {
    // --- face finding ---
    /// Face detections needed within `face_confirm_window` to leave face finding.
    pub face_confirm_frames: usize,
    pub face_confirm_window: f64,
    /// The detections must agree to within this many face sizes.
    pub face_confirm_spread: f64,
    /// In `ready`, no face for this long sends the robot back to face finding.
    pub face_lost_after: f64,
    /// Number of recent face detections whose median is the face estimate.
    pub face_median_frames: usize,

    // --- segmentation (section 4.3.3) ---
    /// Hand speed is the slope of a least-squares line through the hand samples
    /// of the last `speed_window` seconds.
    pub speed_window: f64,
    /// A gesture starts when the hand speed reaches this (face sizes / s) ...
    pub speed_high: f64,
    /// ... and ends after `slow_frames` hand frames in a row below this.
    pub speed_low: f64,
    pub slow_frames: usize,
    /// A gesture also ends when the hand is lost for longer than this ...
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
    /// Centred moving-average window (samples) applied to the hand path.
    pub smooth_window: usize,
    /// A hand sample farther than this (face sizes) from the median of its
    /// neighbours is a tracker outlier and is dropped from the path.
    pub spike_distance: f64,

    // --- command (section 4.3.4) ---
    /// Lateral distance of the hand from the face (face sizes) that counts as
    /// pointing to one side.
    pub min_lateral: f64,
    /// ... at the end of a motion of at least this many face sizes (start to end).
    pub min_command_motion: f64,
    /// The command reading is the median over this many last samples of the
    /// gesture (the hold at the pointing position).
    pub command_end_samples: usize,
    /// A command gesture must start after the selection interval began
    /// (t_s) minus this slack; earlier motion is the circle itself.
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
            face_confirm_window: 0.5,
            face_confirm_spread: 0.75,
            face_lost_after: 3.0,
            face_median_frames: 45,
            speed_window: 0.4,
            speed_high: 1.2,
            speed_low: 0.6,
            slow_frames: 6,
            max_gap: 0.6,
            max_gesture: 10.0,
            min_duration: 0.6,
            min_samples: 12,
            min_path: 2.0,
            min_extent: 0.5,
            close_gap_ratio: 0.35,
            well_closed_ratio: 0.15,
            min_arc_ratio: 1.7,
            min_area_ratio: 0.08,
            smooth_window: 5,
            spike_distance: 1.0,
            min_lateral: 1.0,
            min_command_motion: 1.0,
            command_end_samples: 6,
            command_start_slack: 0.2,
            selection_interval: 1.0,
            command_interval: 1.5,
            command_timeout: 6.0,
            work_time: 3.0,
        }
    }
}
