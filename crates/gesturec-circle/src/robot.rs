//! Robot: one robot's full run, frame by frame, against a store; and the
//! drivers that run robots (all in one process in time order, in linear time,
//! optionally paced in real time against a shared store as `circle-fleet`
//! does; or one robot paced in real time against a shared remote store).
//!
//! Takes: a robot's validated frames, the config, and a store. Gives: the
//! robot's timestamped state transitions, its readings (selection loop, command)
//! and its decision for each round, computed from the store's records exactly as
//! every other robot computes it. Never: looks at another robot's frames, trusts
//! records outside the timer intervals, or waits without a bound.
//!
//! Timers (section 4.3.6): the first `selected` record of a round, at time t_s,
//! starts the selection interval; at t_s + `selection_interval` every ready
//! robot moves to read command (selected or another-selected), and the group is
//! every robot whose `selected` record has t <= t_s + `selection_interval`. The
//! first command record, at t_c, starts the command interval; at t_c +
//! `command_interval` every robot in read command takes the weighted vote over
//! the command records with t <= that time. Records carry times of the shared
//! time base, so the decision does not depend on when a robot happens to read.

use crate::command::{read_pointing, vote, CommandReading, Direction};
use crate::config::Config;
use crate::input::{Arena, Face, Frame, RobotInput, Skipped};
use crate::segment::{EndReason, Gesture, Sample, Segmenter};
use crate::selection::{median, read_selection_with, SelectionReading};
use crate::state::{Machine, State, Transition};
use crate::store::{CommandRecord, Decision, SelectionRecord, Store, StoreError};
use crate::track::{FaceTrack, HandTrack, TrackPoint};
use serde::Serialize;
use serde_json::{json, Value};

/// Seconds of filtered hand track a robot keeps (for the command reader).
const TRACK_KEEP: f64 = 15.0;

/// What one robot concluded in one round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub round: u64,
    /// This robot is in the group.
    pub selected: bool,
    pub group: Vec<String>,
    pub command: Option<Direction>,
    /// `work` (selected and commanded) or `idle`.
    pub action: &'static str,
    pub t: f64,
    /// When the selection and command intervals started.
    pub selection_started: Option<f64>,
    pub command_started: Option<f64>,
    /// The command readings that were counted.
    pub votes: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    OtherSelected,
    SelectionOver,
    Decide,
    WorkDone,
}

/// One robot's pipeline.
#[derive(Debug, Clone)]
pub struct Robot {
    pub id: String,
    /// Shared by all robots of a run (one copy stays in cache).
    cfg: std::sync::Arc<Config>,
    m: Machine,
    round: u64,
    faces: FaceTrack,
    last_face_t: Option<f64>,
    hand: HandTrack,
    /// The filtered hand track of the last `TRACK_KEEP` seconds.
    points: Vec<TrackPoint>,
    /// Index of the first point still kept (the older ones are dropped in
    /// batches, so the kept points stay one slice).
    points_from: usize,
    /// Start of the current run of hold frames, and the run already read.
    hold_since: Option<f64>,
    checked_hold: Option<f64>,
    /// The run of hold frames at which the gesture in progress was last
    /// read early as a possible selection (`early_end_hold`).
    early_checked: Option<f64>,
    /// The gesture in progress was read at the end of the selection interval.
    deadline_read: bool,
    seg: Segmenter,
    /// Recent gestures not yet read as a selection (merged on hesitation).
    recent: Vec<Gesture>,
    now: f64,
    started: bool,
    // per round
    my_selection: Option<SelectionReading>,
    posted_selected: bool,
    pending_cmd: Option<CommandReading>,
    posted_cmd: Option<CommandReading>,
    read_since: f64,
    work_until: f64,
    // results
    outcomes: Vec<Outcome>,
    selection_readings: Vec<(u64, SelectionReading)>,
    command_readings: Vec<(u64, CommandReading)>,
    gestures: usize,
    frames: usize,
    /// Reused buffer for the face-confirmation medians.
    scratch: Vec<f64>,
}

impl Robot {
    pub fn new(id: &str, cfg: Config) -> Self {
        Self::with_shared(id, std::sync::Arc::new(cfg))
    }

    /// A robot whose config is shared with the others of its run.
    pub fn with_shared(id: &str, cfg: std::sync::Arc<Config>) -> Self {
        Robot {
            id: id.to_string(),
            cfg,
            m: Machine::new(0.0),
            round: 0,
            faces: FaceTrack::new(),
            last_face_t: None,
            hand: HandTrack::new(),
            points: Vec::new(),
            points_from: 0,
            hold_since: None,
            checked_hold: None,
            early_checked: None,
            deadline_read: false,
            seg: Segmenter::new(),
            recent: Vec::new(),
            now: f64::NEG_INFINITY,
            started: false,
            my_selection: None,
            posted_selected: false,
            pending_cmd: None,
            posted_cmd: None,
            read_since: 0.0,
            work_until: 0.0,
            outcomes: Vec::new(),
            selection_readings: Vec::new(),
            command_readings: Vec::new(),
            gestures: 0,
            frames: 0,
            scratch: Vec::new(),
        }
    }

    pub fn state(&self) -> State {
        self.m.state()
    }

    pub fn transitions(&self) -> &[Transition] {
        self.m.transitions()
    }

    pub fn outcomes(&self) -> &[Outcome] {
        &self.outcomes
    }

    /// The selection loop this robot read in a round, if it saw one.
    pub fn selection_reading(&self, round: u64) -> Option<&SelectionReading> {
        self.selection_readings
            .iter()
            .find(|(r, _)| *r == round)
            .map(|x| &x.1)
    }

    /// The command reading this robot posted in a round, if any.
    pub fn command_reading(&self, round: u64) -> Option<&CommandReading> {
        self.command_readings
            .iter()
            .find(|(r, _)| *r == round)
            .map(|x| &x.1)
    }

    pub fn now(&self) -> f64 {
        self.now
    }

    /// Median face over recent (gated) detections: (u, v, size).
    pub fn face_estimate(&self) -> Option<Face> {
        self.faces.estimate()
    }

    /// The tracker's pixel noise as estimated from the face's jitter.
    pub fn noise_px(&self) -> f64 {
        self.faces.noise_px(&self.cfg)
    }

    /// Hand and face detections dropped as outliers so far.
    pub fn outliers(&self) -> (usize, usize) {
        (self.hand.outliers, self.faces.outliers)
    }

    fn face_confirmed(&mut self) -> bool {
        let since = self.now - self.cfg.face_confirm_window;
        let n = self.faces.recent().filter(|(t, _)| *t > since).count();
        if n < self.cfg.face_confirm_frames {
            return false;
        }
        // Per-coordinate medians in a reused scratch buffer (no allocation).
        let mut col = std::mem::take(&mut self.scratch);
        let mut med = |g: fn(&Face) -> f64, faces: &FaceTrack| {
            col.clear();
            col.extend(
                faces
                    .recent()
                    .filter(|(t, _)| *t > since)
                    .map(|(_, f)| g(f)),
            );
            median(&mut col)
        };
        let mu = med(|f| f.u, &self.faces);
        let mv = med(|f| f.v, &self.faces);
        let ms = med(|f| f.size, &self.faces);
        self.scratch = col;
        let agree = self
            .faces
            .recent()
            .filter(|(t, _)| *t > since)
            .filter(|(_, f)| {
                ((f.u - mu).powi(2) + (f.v - mv).powi(2)).sqrt()
                    <= self.cfg.face_confirm_spread * ms
            })
            .count();
        agree >= self.cfg.face_confirm_frames
    }

    fn clear_round(&mut self) {
        self.my_selection = None;
        self.posted_selected = false;
        self.deadline_read = false;
        self.pending_cmd = None;
        self.posted_cmd = None;
        self.seg.reset();
        self.recent.clear();
    }

    fn go(&mut self, to: State, t: f64, reason: String) {
        let _ = self.m.go(to, t, reason);
    }

    fn enter_ready(&mut self, t: f64, store: &mut dyn Store) -> Result<(), StoreError> {
        // Skip rounds the others already decided while this robot was away.
        let mut guard = 0;
        while guard < 10_000 && store.decision(self.round)?.is_some() {
            self.round += 1;
            guard += 1;
        }
        self.clear_round();
        let n = self.faces.len();
        self.go(State::Ready, t, format!("face found ({n} detections)"));
        Ok(())
    }

    /// The next timer of this robot, given what the store holds now.
    fn peek(&self, store: &mut dyn Store) -> Result<Option<(f64, Event)>, StoreError> {
        Ok(match self.m.state() {
            State::FaceFinding => None,
            State::Ready => store
                .first_selected_t(self.round)?
                .map(|t| (t, Event::OtherSelected)),
            State::Selected | State::AnotherSelected => store
                .first_selected_t(self.round)?
                .map(|t| (t + self.cfg.selection_interval, Event::SelectionOver)),
            State::ReadCommand => {
                let tc = store.earliest_command(self.round)?;
                Some(match tc {
                    Some(tc) => (tc + self.cfg.command_interval, Event::Decide),
                    None => (self.read_since + self.cfg.command_timeout, Event::Decide),
                })
            }
            State::Work => Some((self.work_until, Event::WorkDone)),
        })
    }

    /// Time of this robot's next timer, if any.
    pub fn next_deadline(&self, store: &mut dyn Store) -> Result<Option<f64>, StoreError> {
        Ok(self.peek(store)?.map(|x| x.0))
    }

    /// Fire every timer due at or before `t`.
    pub fn advance_to(&mut self, t: f64, store: &mut dyn Store) -> Result<(), StoreError> {
        for _ in 0..64 {
            match self.peek(store)? {
                Some((d, ev)) if d <= t => self.fire(ev, d, store)?,
                _ => break,
            }
        }
        Ok(())
    }

    fn post_command(
        &mut self,
        mut c: CommandReading,
        t: f64,
        store: &mut dyn Store,
    ) -> Result<(), StoreError> {
        c.t = t;
        store.post_command(
            self.round,
            &CommandRecord {
                robot: self.id.clone(),
                lateral: c.lateral,
                weight: c.weight,
                direction: c.direction,
                t,
            },
        )?;
        self.command_readings.push((self.round, c));
        self.posted_cmd = Some(c);
        Ok(())
    }

    /// The group (every `selected` record inside the selection interval
    /// from `ts`), the command vote over the records up to the deadline `d`,
    /// the start of the command interval, and the number of votes.
    #[allow(clippy::type_complexity)]
    fn decide(
        &self,
        ts: Option<f64>,
        d: f64,
        store: &mut dyn Store,
    ) -> Result<(Vec<String>, Option<Direction>, Option<f64>, usize), StoreError> {
        let sels = store.selections(self.round)?;
        let mut group: Vec<String> = match ts {
            Some(ts) => sels
                .iter()
                .filter(|s| s.selected && s.t <= ts + self.cfg.selection_interval)
                .map(|s| s.robot.clone())
                .collect(),
            None => Vec::new(),
        };
        group.sort();
        let cmds: Vec<CommandRecord> = store
            .commands(self.round)?
            .into_iter()
            .filter(|c| c.t <= d && ts.is_none_or(|ts| c.t >= ts))
            .collect();
        let tc = cmds.iter().map(|c| c.t).min_by(|a, b| a.total_cmp(b));
        let readings: Vec<CommandReading> = cmds
            .iter()
            .filter(|c| c.weight.is_finite() && c.weight >= 0.0)
            .map(|c| CommandReading {
                lateral: c.lateral,
                displacement: 0.0,
                confidence: 0.0,
                weight: c.weight,
                direction: c.direction,
                t: c.t,
            })
            .collect();
        Ok((group, vote(&readings), tc, readings.len()))
    }

    fn fire(&mut self, ev: Event, d: f64, store: &mut dyn Store) -> Result<(), StoreError> {
        let t = d.max(self.m.since());
        match ev {
            Event::OtherSelected => {
                let who = store
                    .earliest_selected(self.round)?
                    .map(|s| s.1)
                    .unwrap_or_default();
                self.go(
                    State::AnotherSelected,
                    t.max(self.now),
                    format!("{who} posted selected at {d:.3}"),
                );
            }
            Event::SelectionOver => {
                self.go(State::ReadCommand, t, "selection interval over".into());
                self.read_since = t;
                if let (Some(c), None) = (self.pending_cmd.take(), self.posted_cmd) {
                    self.post_command(c, t, store)?;
                }
            }
            Event::Decide => {
                // Every robot deciding at this deadline computes the same
                // decision from the same records: a decision already in the
                // store for this round and deadline (first writer wins) is
                // taken as it is, instead of each of N robots reading all N
                // records again (quadratic in a fleet).
                let known = store
                    .decision(self.round)?
                    .filter(|k| k.t == t && k.votes.is_some());
                let ts = store.first_selected_t(self.round)?;
                let (group, command, tc, votes) = match known {
                    Some(k) => (
                        k.selected,
                        k.command,
                        k.command_started,
                        k.votes.unwrap_or(0),
                    ),
                    None => self.decide(ts, d, store)?,
                };
                let selected = group.iter().any(|g| g == &self.id);
                store.post_decision(&Decision {
                    round: self.round,
                    selected: group.clone(),
                    command,
                    t,
                    decided_by: self.id.clone(),
                    votes: Some(votes),
                    command_started: tc,
                })?;
                let action = if selected && command.is_some() {
                    "work"
                } else {
                    "idle"
                };
                self.outcomes.push(Outcome {
                    round: self.round,
                    selected,
                    group: group.clone(),
                    command,
                    action,
                    t,
                    selection_started: ts,
                    command_started: tc,
                    votes,
                });
                let cmd_s = command.map(|c| c.as_str()).unwrap_or("none");
                if action == "work" {
                    self.work_until = t + self.cfg.work_time;
                    self.go(
                        State::Work,
                        t,
                        format!("command {cmd_s} ({votes} votes), going to the user's {cmd_s}"),
                    );
                } else if selected {
                    self.go(
                        State::FaceFinding,
                        t,
                        "selected but no command was read".into(),
                    );
                } else {
                    self.go(
                        State::FaceFinding,
                        t,
                        format!("not in the group; command {cmd_s}"),
                    );
                }
                self.round += 1;
                self.clear_round();
                self.faces.clear();
            }
            Event::WorkDone => {
                self.go(State::FaceFinding, t, "work done".into());
                self.faces.clear();
            }
        }
        Ok(())
    }

    fn on_gesture(&mut self, g: Gesture, store: &mut dyn Store) -> Result<(), StoreError> {
        self.gestures += 1;
        self.read_gesture(g, store)
    }

    /// Read a gesture (ended, or still in progress at a deadline) as a
    /// possible selection and post what it says.
    fn read_gesture(&mut self, g: Gesture, store: &mut dyn Store) -> Result<(), StoreError> {
        let Some(face) = self.face_estimate() else {
            return Ok(());
        };
        let state = self.m.state();
        let late = state == State::ReadCommand && !self.posted_selected;
        if !matches!(state, State::Ready | State::AnotherSelected) && !late {
            return Ok(());
        }
        // Gestures that follow each other closely are one path (a user who
        // hesitates mid-circle); the loop finder cuts off what is not a loop.
        self.recent
            .retain(|r| r.t_end >= g.t_start - self.cfg.max_gesture);
        let mut merged = g.clone();
        if let Some(prev) = self.recent.last() {
            if g.t_start - prev.t_end <= self.cfg.merge_gap {
                // The chain of gestures, each within `merge_gap` of the next.
                let mut from = prev.t_start;
                for w in self.recent.windows(2).rev() {
                    if w[1].t_start - w[0].t_end <= self.cfg.merge_gap {
                        from = w[0].t_start;
                    } else {
                        break;
                    }
                }
                from = from.max(g.t_end - self.cfg.max_gesture);
                // Every accepted detection of the chain, including those of
                // the pauses between its gestures.
                let samples: Vec<Sample> = self.points[self.points_from..]
                    .iter()
                    .filter(|p| p.t >= from && p.t <= g.t_end)
                    .filter_map(|p| p.meas.map(|[u, v]| Sample { t: p.t, u, v }))
                    .collect();
                if samples.len() > g.samples.len() {
                    merged = Gesture {
                        t_start: samples[0].t,
                        t_end: g.t_end,
                        samples,
                        scale: g.scale,
                        ended: g.ended,
                    };
                }
            }
        }
        let faces: Vec<[f64; 2]> = self.faces.recent().map(|(_, f)| [f.u, f.v]).collect();
        let sel = read_selection_with(
            &merged,
            [face.u, face.v],
            &faces,
            self.noise_px(),
            &self.cfg,
        );
        if !sel.is_selection {
            self.recent.push(g);
            return Ok(());
        }
        self.recent.clear();
        let t = if self.cfg.stamp_loop_close {
            sel.t_loop_end.min(self.now)
        } else {
            self.now
        };
        if late {
            // This robot recognised its loop only after the selection interval
            // ran out (its view ended the gesture later than the first
            // robot's did: the end of a circle is seen as a hold 1-2 s after
            // the hand stops, and one view may end it early on a stretch that
            // looks slow from there). Whether the loop belongs to this
            // selection is a property of the gesture, not of the latency of
            // its recognition: the record counts if the loop *closed* inside
            // the interval. It is stamped with that time, but never before
            // t_s, so the timers that every robot started stay where they are.
            let ts = store.earliest_selected(self.round)?.map(|x| x.0);
            let closed = sel.t_loop_end.min(t);
            let bound = ts.map(|ts| (ts, ts + self.cfg.selection_interval));
            let inside = bound.is_some_and(|(_, end)| closed <= end);
            let t = bound.map_or(t, |(ts, _)| closed.max(ts));
            if sel.face_inside && inside {
                self.selection_readings.push((self.round, sel.clone()));
                store.post_selection(
                    self.round,
                    &SelectionRecord {
                        robot: self.id.clone(),
                        selected: true,
                        t,
                    },
                )?;
                self.posted_selected = true;
            }
            return Ok(());
        }
        self.selection_readings.push((self.round, sel.clone()));
        self.my_selection = Some(sel.clone());
        if sel.face_inside {
            store.post_selection(
                self.round,
                &SelectionRecord {
                    robot: self.id.clone(),
                    selected: true,
                    t,
                },
            )?;
            self.posted_selected = true;
            self.go(
                State::Selected,
                self.now,
                format!(
                    "face inside the hand loop (winding {}, margin {:.2} face sizes, loop closed at {:.3})",
                    sel.winding,
                    sel.margin.unwrap_or(0.0),
                    t
                ),
            );
        } else if !self.posted_selected {
            store.post_selection(
                self.round,
                &SelectionRecord {
                    robot: self.id.clone(),
                    selected: false,
                    t,
                },
            )?;
        }
        Ok(())
    }

    /// Another robot has posted `selected` and the hand has held still for
    /// `early_end_hold` seconds inside a gesture: if the gesture so far
    /// already holds a selection loop, it ends here (a gesture still waiting
    /// for the `slow_time` hold at a low frame rate ran on into the pointing
    /// when the user's hold after the circle was short). A gesture without a
    /// loop (a hesitation mid-circle) goes on.
    fn early_end(&mut self, scale: f64) -> Option<Gesture> {
        if self.cfg.early_end_hold <= 0.0 || !self.seg.in_gesture() {
            return None;
        }
        let since = self.hold_since?;
        if self.now - since < self.cfg.early_end_hold || self.early_checked == Some(since) {
            return None;
        }
        let state = self.m.state();
        let late = state == State::ReadCommand && !self.posted_selected;
        if state != State::AnotherSelected && !late {
            return None;
        }
        self.early_checked = Some(since);
        let face = self.face_estimate()?;
        let g = self.seg.peek(scale)?;
        let sel = read_selection_with(&g, [face.u, face.v], &[], self.noise_px(), &self.cfg);
        if !sel.is_selection {
            return None;
        }
        self.seg.flush(scale).map(|mut g| {
            g.ended = EndReason::Slow;
            g
        })
    }

    /// Look for the pointing command in the track since the selection began.
    fn look_for_command(&mut self, store: &mut dyn Store) -> Result<(), StoreError> {
        if self.pending_cmd.is_some() || self.posted_cmd.is_some() {
            return Ok(());
        }
        let state = self.m.state();
        if !matches!(
            state,
            State::Selected | State::AnotherSelected | State::ReadCommand
        ) {
            return Ok(());
        }
        // Only when the hand is holding still can a new hold have completed.
        let Some(last) = self.points.last() else {
            return Ok(());
        };
        let Some(face) = self.face_estimate() else {
            return Ok(());
        };
        if last.t < self.now - 1e-9 || last.hold != Some(true) {
            return Ok(());
        }
        // A new pointing hold completes only once per run of hold frames.
        let Some(since) = self.hold_since else {
            return Ok(());
        };
        if self.now - since < self.cfg.command_hold || self.checked_hold == Some(since) {
            return Ok(());
        }
        let Some(ts) = store.first_selected_t(self.round)? else {
            return Ok(());
        };
        self.checked_hold = Some(since);
        // The pointing follows the circle: it is read from the hold where
        // the circle ended, which is in progress just before the selection
        // interval began, or before this robot recognised its own loop of
        // this round if that was earlier (the view that started the interval
        // may have recognised the circle late, e.g. run it on into the
        // pointing).
        let own_end = self
            .selection_readings
            .iter()
            .rev()
            .find(|(r, _)| *r == self.round)
            .map(|x| x.1.t_end);
        let from = own_end.map_or(ts, |te| te.min(ts)) - self.cfg.command_start_slack;
        let reading = read_pointing(
            &self.points[self.points_from..],
            from,
            face,
            self.noise_px(),
            &self.cfg,
        );
        if let Some(c) = reading {
            if state == State::ReadCommand {
                let t = self.now;
                self.post_command(c, t, store)?;
            } else {
                self.pending_cmd = Some(c);
            }
        }
        Ok(())
    }

    /// Prefetch the memory this robot's next frame works on: the driver
    /// calls it a few events ahead (after `prefetch_struct` a few more
    /// ahead). Frames of many robots interleave in time, so every event works
    /// on another robot's state, long out of the cache; fetched early, the
    /// misses overlap with the work of the events in between instead of
    /// stalling each event in turn. A hint only: changes nothing.
    #[inline]
    fn prefetch(&self) {
        self.faces.prefetch();
        self.hand.prefetch();
        self.seg.prefetch();
        if let Some(p) = self.points.last() {
            crate::track::prefetch_bytes(p as *const _ as *const u8, 128);
        }
    }

    /// Prefetch the robot itself (see `prefetch`).
    #[inline]
    fn prefetch_struct(&self) {
        crate::track::prefetch_bytes(self as *const _ as *const u8, std::mem::size_of::<Robot>());
    }

    /// Process one frame (frames must come in increasing time).
    pub fn on_frame(&mut self, f: &Frame, store: &mut dyn Store) -> Result<(), StoreError> {
        if !self.started {
            self.started = true;
            self.m = Machine::new(f.t);
        }
        self.advance_to(f.t, store)?;
        self.now = f.t;
        self.frames += 1;
        if let Some(face) = f.face {
            if self.faces.push(f.t, face, &self.cfg) {
                self.last_face_t = Some(f.t);
            }
        }
        match self.m.state() {
            State::FaceFinding => {
                if self.face_confirmed() {
                    self.enter_ready(f.t, store)?;
                }
            }
            State::Work => {}
            state => {
                let lost = self
                    .last_face_t
                    .is_none_or(|lt| f.t - lt > self.cfg.face_lost_after);
                if state == State::Ready && lost && !self.seg.in_gesture() {
                    self.go(State::FaceFinding, f.t, "face lost".into());
                    self.seg.reset();
                    self.faces.clear();
                    return Ok(());
                }
                let face = self.face_estimate();
                let scale = face.map(|x| x.size).unwrap_or(0.0);
                if scale > 0.0 {
                    let sigma = self.noise_px();
                    let at = face.map(|x| [x.u, x.v]);
                    let (_, point) = self
                        .hand
                        .step_near_face(f.t, f.hand, at, sigma, scale, &self.cfg);
                    if let Some(p) = point {
                        match (p.hold, self.hold_since) {
                            (Some(true), None) => self.hold_since = Some(p.t),
                            (Some(true), Some(_)) => {}
                            _ => self.hold_since = None,
                        }
                        self.points.push(p);
                        while self
                            .points
                            .get(self.points_from)
                            .is_some_and(|q| q.t < f.t - TRACK_KEEP)
                        {
                            self.points_from += 1;
                        }
                        if self.points_from > 256 && self.points_from * 2 > self.points.len() {
                            self.points.drain(..self.points_from);
                            self.points_from = 0;
                        }
                    }
                    if let Some(g) = self.seg.feed(f.t, point, scale, &self.cfg) {
                        self.on_gesture(g, store)?;
                    } else if let Some(g) = self.early_end(scale) {
                        self.on_gesture(g, store)?;
                    } else if self.cfg.read_at_deadline
                        && self.m.state() == State::ReadCommand
                        && !self.posted_selected
                        && !self.deadline_read
                        && self.seg.in_gesture()
                    {
                        // The selection interval is over and this robot's
                        // gesture is still going on (its view has not seen
                        // the hold after the circle yet: at a low frame rate
                        // the hold test needs most of the user's wait): what
                        // it has seen by now is read as it is. The record
                        // counts only if its loop closed inside the interval.
                        self.deadline_read = true;
                        if let Some(g) = self.seg.peek(scale) {
                            self.read_gesture(g, store)?;
                        }
                    }
                    self.look_for_command(store)?;
                }
                self.advance_to(f.t, store)?;
            }
        }
        Ok(())
    }

    /// The input ended: a gesture in progress ends at the last frame.
    pub fn end_of_input(&mut self, store: &mut dyn Store) -> Result<(), StoreError> {
        let scale = self.face_estimate().map(|x| x.size).unwrap_or(0.0);
        if let Some(g) = self.seg.flush(scale) {
            self.on_gesture(g, store)?;
        }
        Ok(())
    }

    /// The robot's report as JSON.
    pub fn report(&self, skipped: &[Skipped]) -> Value {
        let first = self.outcomes.first();
        json!({
            "id": self.id,
            "decision": first,
            "reading": {
                "selection": self.selection_readings.iter().find(|(r, _)| *r == 0).map(|x| &x.1),
                "command": self.command_readings.iter().find(|(r, _)| *r == 0).map(|x| &x.1),
            },
            "transitions": self.m.transitions(),
            "skipped_frames": skipped.len(),
            "skipped": skipped,
            "frames": self.frames,
            "gestures": self.gestures,
            "noise_px": self.noise_px(),
            "outliers": {"hand": self.hand.outliers, "face": self.faces.outliers},
            "final_state": self.m.state(),
            "rounds": self.outcomes,
        })
    }
}

/// Result of running a whole arena in one process.
#[derive(Debug, Clone)]
pub struct ArenaRun {
    pub robots: Vec<Robot>,
    pub skipped: Vec<Vec<Skipped>>,
}

impl ArenaRun {
    /// Group and command of round 0 as decided by the robots; `agreed` is
    /// false if two robots that decided disagree.
    pub fn decision(&self) -> (Vec<String>, Option<Direction>, bool) {
        let mut decided = self.robots.iter().filter_map(|r| r.outcomes.first());
        match decided.next() {
            None => (Vec::new(), None, true),
            Some(o) => {
                let agreed = decided.all(|x| x.group == o.group && x.command == o.command);
                (o.group.clone(), o.command, agreed)
            }
        }
    }

    pub fn report(&self) -> Value {
        let (selected, command, agreed) = self.decision();
        let skipped: usize = self.skipped.iter().map(|s| s.len()).sum();
        // Every round any robot decided, in order (round 0 is the top level).
        let mut rounds: Vec<Value> = Vec::new();
        for k in 0..10_000u64 {
            let decided: Vec<&Outcome> = self
                .robots
                .iter()
                .filter_map(|r| r.outcomes.iter().find(|o| o.round == k))
                .collect();
            let Some(first) = decided.first() else { break };
            let agreed = decided
                .iter()
                .all(|o| o.group == first.group && o.command == first.command);
            rounds.push(
                json!({"round": k, "selected": first.group, "command": first.command,
                               "t": first.t, "agreed": agreed}),
            );
        }
        json!({
            "selected": selected,
            "command": command,
            "agreed": agreed,
            "skipped_frames": skipped,
            "rounds": rounds,
            "robots": self.robots.iter().zip(&self.skipped).map(|(r, s)| r.report(s)).collect::<Vec<_>>(),
        })
    }
}

/// Run every robot of an arena in one process, in the order of the shared
/// time base (a discrete-event simulation: frames and timers are processed in
/// time order across all robots).
pub fn run_arena(
    arena: &Arena,
    cfg: &Config,
    store: &mut dyn Store,
) -> Result<ArenaRun, StoreError> {
    run_robots(&arena.robots, cfg, store)
}

pub fn run_robots(
    inputs: &[RobotInput],
    cfg: &Config,
    store: &mut dyn Store,
) -> Result<ArenaRun, StoreError> {
    run_robots_paced(inputs, cfg, store, None, &[]).map(|x| x.0)
}

/// Wall-clock facts of a paced run (`circle-fleet`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct FleetTiming {
    /// Per robot that decided round 0: wall-clock ms from the moment its
    /// decision was due (epoch + decision time / speed) to when it knew the
    /// group and the command.
    pub lag_ms: Vec<f64>,
    /// Wall-clock ms from the first robot's round-0 decision to the last.
    pub spread_ms: f64,
    /// Wall-clock ms from the last frame before the decision was due to the
    /// moment every live robot knew the group and the command.
    pub last_frame_to_all_ms: f64,
    /// Events (frames and timers) processed, and how many were processed
    /// more than 100 ms late.
    pub events: usize,
    pub late_events: usize,
}

/// The driver's "after a robot ran" step, passed to the timer loop.
type AfterFn<'a> = dyn FnMut(
        &mut [Robot],
        &mut [Slot],
        &mut std::collections::BinaryHeap<Due>,
        usize,
        &mut dyn Store,
        &mut Option<u64>,
    ) -> Result<(), StoreError>
    + 'a;

/// A robot's entry in the driver's heap: the generation of its live entry
/// (older ones are stale) and that entry's deadline. A timer recomputed to
/// the same deadline keeps its entry (every frame of every robot
/// recomputes it), so the heap holds about one entry per robot.
#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    gen: u64,
    live: Option<f64>,
}

/// A min-heap entry: (deadline, robot, generation).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Due(f64, usize, u64);
impl Eq for Due {}
impl PartialOrd for Due {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Due {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        // Reversed: BinaryHeap is a max-heap.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// The discrete-event driver: frames and timers of every robot in the order
/// of the shared time base, in O((frames + timers + posts x robots) log n):
/// each robot's next timer sits in a heap and is recomputed only for that
/// robot after its own frame, or for every robot after a write to the store.
/// With `pace`, each event waits for its wall-clock time (epoch + t / speed),
/// so a shared remote store sees the robots as live tasks; `kills` stops a
/// robot (no more frames or timers) at a time of the shared time base.
pub fn run_robots_paced(
    inputs: &[RobotInput],
    cfg: &Config,
    store: &mut dyn Store,
    pace: Option<&Pacing>,
    kills: &[(usize, f64)],
) -> Result<(ArenaRun, FleetTiming), StoreError> {
    use std::collections::BinaryHeap;
    let mut robots: Vec<Robot> = inputs
        .iter()
        .map({
            let shared = std::sync::Arc::new(cfg.clone());
            move |r| {
                let mut robot = Robot::with_shared(&r.id, shared.clone());
                // The track of a robot's frames (kept for TRACK_KEEP s):
                // one allocation, not a doubling as the frames come in.
                robot.points.reserve(r.frames.len().min(4096));
                robot
            }
        })
        .collect();
    let killed_at = |ri: usize| -> f64 {
        kills
            .iter()
            .filter(|k| k.0 == ri)
            .map(|k| k.1)
            .fold(f64::INFINITY, f64::min)
    };
    let kill: Vec<f64> = (0..robots.len()).map(killed_at).collect();
    // (time, robot, frame index or usize::MAX for end of input)
    let mut events: Vec<(f64, usize, usize)> =
        Vec::with_capacity(inputs.iter().map(|r| r.frames.len() + 1).sum());
    for (ri, r) in inputs.iter().enumerate() {
        for (fi, f) in r.frames.iter().enumerate() {
            if f.t < kill[ri] {
                events.push((f.t, ri, fi));
            }
        }
        if let Some(last) = r.frames.last() {
            if last.t < kill[ri] {
                events.push((last.t, ri, usize::MAX));
            }
        }
    }
    // A stable sort finds the robots' runs (each robot's frames are in time
    // order) and merges them; the keys are distinct, so the order is the one
    // any sort gives.
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut gen = vec![Slot::default(); robots.len()];
    let mut heap: BinaryHeap<Due> = BinaryHeap::new();
    let mut timing = FleetTiming::default();
    let speed = pace.map(|p| if p.speed > 0.0 { p.speed } else { 1.0 });
    let wall_at = |t: f64| -> f64 {
        match (pace, speed) {
            (Some(p), Some(sp)) => p.epoch_ms as f64 + t.max(0.0) * 1000.0 / sp,
            _ => 0.0,
        }
    };
    let wait = |t: f64, timing: &mut FleetTiming| {
        if pace.is_some() {
            let due = wall_at(t);
            let now = wall_ms() as f64;
            if due > now {
                std::thread::sleep(std::time::Duration::from_micros(
                    ((due - now) * 1000.0).min(3.6e9) as u64,
                ));
            } else if now - due > 100.0 {
                timing.late_events += 1;
            }
            timing.events += 1;
        }
    };
    fn push(
        robots: &[Robot],
        gen: &mut [Slot],
        heap: &mut BinaryHeap<Due>,
        i: usize,
        store: &mut dyn Store,
        kill: &[f64],
    ) -> Result<(), StoreError> {
        let d = robots[i].next_deadline(store)?.filter(|d| *d < kill[i]);
        if d.is_some() && d == gen[i].live {
            // The robot's entry in the heap is still its next timer.
            return Ok(());
        }
        gen[i].gen += 1;
        gen[i].live = d;
        if let Some(d) = d {
            heap.push(Due(d, i, gen[i].gen));
        }
        Ok(())
    }
    for i in 0..robots.len() {
        push(&robots, &mut gen, &mut heap, i, store, &kill)?;
    }
    let mut version = store.timer_version();
    let mut decided_wall: Vec<Option<f64>> = vec![None; robots.len()];
    let mut last_frame_wall = 0.0f64;
    let decided = std::cell::Cell::new(0usize);
    // After a robot ran: its own timer, or every robot's if the store changed.
    let mut after = |robots: &mut [Robot],
                     gen: &mut [Slot],
                     heap: &mut BinaryHeap<Due>,
                     i: usize,
                     store: &mut dyn Store,
                     version: &mut Option<u64>|
     -> Result<(), StoreError> {
        let v = store.timer_version();
        if v.is_none() || v != *version {
            for k in 0..robots.len() {
                push(robots, gen, heap, k, store, &kill)?;
            }
            *version = v;
        } else {
            push(robots, gen, heap, i, store, &kill)?;
        }
        if decided_wall[i].is_none() && !robots[i].outcomes.is_empty() {
            decided_wall[i] = Some(wall_ms() as f64);
            decided.set(decided.get() + 1);
        }
        Ok(())
    };
    let limit = events.len() * 4 + 100_000;
    let mut guard = 0usize;
    let mut run_timers = |upto: f64,
                          robots: &mut Vec<Robot>,
                          gen: &mut Vec<Slot>,
                          heap: &mut BinaryHeap<Due>,
                          store: &mut dyn Store,
                          version: &mut Option<u64>,
                          timing: &mut FleetTiming,
                          after: &mut AfterFn|
     -> Result<(), StoreError> {
        while let Some(&Due(d, i, g)) = heap.peek() {
            if d > upto || guard > limit {
                break;
            }
            heap.pop();
            if g != gen[i].gen {
                continue;
            }
            gen[i].live = None;
            guard += 1;
            wait(d, timing);
            robots[i].advance_to(d, store)?;
            after(robots, gen, heap, i, store, version)?;
        }
        Ok(())
    };
    // How many events ahead a robot and what it works on are prefetched.
    const PREFETCH_STRUCT: usize = 16;
    const PREFETCH_HEAP: usize = 6;
    for (k, &(t, ri, fi)) in events.iter().enumerate() {
        if let Some(&(_, rj, _)) = events.get(k + PREFETCH_STRUCT) {
            robots[rj].prefetch_struct();
        }
        if let Some(&(_, rj, fj)) = events.get(k + PREFETCH_HEAP) {
            robots[rj].prefetch();
            if let Some(f) = inputs[rj].frames.get(fj) {
                crate::track::prefetch_bytes(f as *const Frame as *const u8, 1);
            }
        }
        run_timers(
            t,
            &mut robots,
            &mut gen,
            &mut heap,
            store,
            &mut version,
            &mut timing,
            &mut after,
        )?;
        wait(t, &mut timing);
        if fi == usize::MAX {
            robots[ri].end_of_input(store)?;
        } else {
            robots[ri].on_frame(&inputs[ri].frames[fi], store)?;
            if pace.is_some() && decided.get() == 0 {
                last_frame_wall = wall_ms() as f64;
            }
        }
        after(&mut robots, &mut gen, &mut heap, ri, store, &mut version)?;
    }
    // After the last frame: let every pending timer run out.
    run_timers(
        f64::INFINITY,
        &mut robots,
        &mut gen,
        &mut heap,
        store,
        &mut version,
        &mut timing,
        &mut after,
    )?;
    if pace.is_some() {
        for (i, r) in robots.iter().enumerate() {
            if let (Some(o), Some(w)) = (r.outcomes.first(), decided_wall[i]) {
                timing.lag_ms.push(w - wall_at(o.t));
            }
        }
        let ws: Vec<f64> = decided_wall.iter().flatten().copied().collect();
        if let (Some(lo), Some(hi)) = (
            ws.iter().copied().reduce(f64::min),
            ws.iter().copied().reduce(f64::max),
        ) {
            timing.spread_ms = hi - lo;
            timing.last_frame_to_all_ms = hi - last_frame_wall;
        }
    }
    Ok((
        ArenaRun {
            robots,
            skipped: inputs.iter().map(|r| r.skipped.clone()).collect(),
        },
        timing,
    ))
}

/// Real-time pacing of one robot process against a shared store.
#[derive(Debug, Clone, Copy)]
pub struct Pacing {
    /// Wall-clock milliseconds (Unix) of time 0 of the shared time base.
    pub epoch_ms: u64,
    /// Replay speed: frame time t is processed at epoch + t / speed.
    pub speed: f64,
    /// Extra wall-clock wait before a timer reads the store, so records that
    /// other robots posted just before the deadline have arrived.
    pub grace_ms: u64,
    /// After the input ends, keep listening this long (time-base seconds) for
    /// a round that others may still be deciding.
    pub linger: f64,
}

pub fn wall_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(0)
}

fn sleep_until(ms: u64) {
    let now = wall_ms();
    if ms > now {
        // Bounded: never more than an hour in one call.
        std::thread::sleep(std::time::Duration::from_millis((ms - now).min(3_600_000)));
    }
}

/// Run one robot in real time against a (shared) store: frames are processed
/// at their time on the shared time base, timers fire at theirs (plus the
/// grace), and after the input ends the robot keeps listening for at most
/// `linger` so that a round in progress is still decided.
pub fn run_live(
    input: &RobotInput,
    cfg: &Config,
    store: &mut dyn Store,
    p: &Pacing,
) -> Result<Robot, StoreError> {
    run_live_stream(&input.id, &mut input.frames.iter().copied(), cfg, store, p)
}

/// As `run_live`, for frames that arrive one by one (e.g. a tracker writing
/// JSON lines to standard input): each frame is processed as soon as it is
/// read and due. Timers that fall due while no frame arrives fire with the
/// next frame, or after the stream ends.
pub fn run_live_stream(
    id: &str,
    frames: &mut dyn Iterator<Item = Frame>,
    cfg: &Config,
    store: &mut dyn Store,
    p: &Pacing,
) -> Result<Robot, StoreError> {
    let speed = if p.speed.is_finite() && p.speed > 0.0 {
        p.speed
    } else {
        1.0
    };
    let wall_at = |t: f64| -> u64 { (p.epoch_ms as f64 + (t.max(0.0) * 1000.0 / speed)) as u64 };
    let mut robot = Robot::new(id, cfg.clone());
    let mut end_t: f64 = 0.0;
    for f in frames {
        end_t = f.t;
        for _ in 0..64 {
            match robot.next_deadline(store)? {
                Some(d) if d <= f.t => {
                    sleep_until(wall_at(d) + p.grace_ms);
                    robot.advance_to(d, store)?;
                }
                _ => break,
            }
        }
        sleep_until(wall_at(f.t));
        robot.on_frame(&f, store)?;
    }
    robot.end_of_input(store)?;
    let listen_until = wall_at(end_t + p.linger.max(0.0));
    let hard_limit = wall_at(
        end_t
            + p.linger.max(0.0)
            + cfg.selection_interval
            + cfg.command_timeout
            + cfg.command_interval
            + cfg.work_time,
    );
    for _ in 0..1_000_000 {
        match robot.next_deadline(store)? {
            Some(d) => {
                if wall_at(d) > hard_limit {
                    break;
                }
                sleep_until(wall_at(d) + p.grace_ms);
                robot.advance_to(d, store)?;
            }
            None => {
                if !robot.outcomes.is_empty() || wall_ms() > listen_until {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
    }
    Ok(robot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::MemoryStore;

    /// At 10 Hz with one face detection in four missing, the face is found
    /// within a second (a 0.5 s window holds 5 frames, so 5 detections in it
    /// needed every frame: the robot stayed in face finding).
    #[test]
    fn face_found_at_ten_hertz_with_dropped_detections() {
        let mut robot = Robot::new("r1", Config::default());
        let mut store = MemoryStore::new();
        let mut found = None;
        for k in 0..30 {
            let t = k as f64 * 0.1;
            let face = (k % 4 != 3).then_some(Face {
                u: 320.0 + (k % 3) as f64,
                v: 200.0 - (k % 2) as f64,
                size: 32.0,
            });
            robot
                .on_frame(
                    &Frame {
                        t,
                        face,
                        hand: None,
                    },
                    &mut store,
                )
                .unwrap();
            if found.is_none() && robot.state() == State::Ready {
                found = Some(t);
            }
        }
        let t = found.expect("the face is found");
        assert!(t <= 1.0, "found at {t} s");
    }
}
