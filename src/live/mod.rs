//! Live teaching: the incremental compiler, frame by frame (`docs/live.md`).
//!
//! Takes: landmark frames one at a time ([`Live::push_frame`], from any
//! source) or a whole session stream read as it arrives ([`Live::run`]), or
//! tokens pushed directly ([`Live::push_token`]); a pose classifier; a scene
//! (optional).
//! Gives: [`Event`]s (plain serde data, `event::*`): `pose` per hand (at most
//! one per [`LiveOptions::pose_interval`] per hand, and on every change of
//! label or dwell state), `token`, `undo`, `unexpected`, `expect`, `program`,
//! `resolved`, `diagnostic`, `reset`, `finished`.
//! The stages are the batch compiler's: `hands::pipeline::FramePipeline`
//! (session reader, tracker, normaliser, classifier, dwell filter, one frame at
//! a time) and [`teach::Teacher`] (LALRPOP parser over the token prefix,
//! semantics). For a session whose tokens parse, the final program equals
//! `gesturec compile`'s.
//! Must never: buffer frames beyond the one being processed, or print.

pub mod event;
pub mod teach;

pub use event::*;
pub use teach::Teacher;

use crate::diagnostics::{Diagnostics, Error};
use crate::hands::classify::argmax;
use crate::hands::dwell::{Emitted, Phase};
use crate::hands::landmarks::{Frame, FrameKind};
use crate::hands::pipeline::{FramePipeline, PipelineOptions};
use crate::hands::pose::{PoseClassifier, PoseLabel};
use crate::hands::session::{ReadStep, SessionReader, SessionReport};
use crate::language::token::Token;
use crate::world::scene::Scene;
use std::io::BufRead;

/// Options of live teaching.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// Reader, tracker and dwell settings (the batch size is ignored: one frame at a time).
    pub pipeline: PipelineOptions,
    /// Least time between two `pose` events of one hand when nothing changes, seconds.
    pub pose_interval: f64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            pipeline: PipelineOptions::default(),
            pose_interval: 0.1,
        }
    }
}

#[derive(Clone, Debug)]
struct HandSeen {
    uid: u64,
    id: u64,
    last_t: f64,
    label: PoseLabel,
    phase: Phase,
    dwell_label: Option<PoseLabel>,
}

/// The live compiler over frames (see the module docs).
///
/// ```
/// use gesturec::live::{Live, LiveOptions, Event};
/// let clf = gesturec::hands::classify::OnnxClassifier::embedded()?;
/// let mut live = Live::new(Box::new(clf), &LiveOptions::default(), None)?;
/// let session = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/sessions/task1.jsonl"))?;
/// let mut tokens = 0;
/// live.run(session.as_bytes(), "task1.jsonl", |e| {
///     if matches!(e, Event::Token(_)) { tokens += 1; }
///     Ok(())
/// })?;
/// assert!(tokens > 0);
/// assert!(live.teacher().complete());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Live {
    clf: Box<dyn PoseClassifier>,
    frames: FramePipeline,
    teacher: Teacher,
    opts: LiveOptions,
    hands: Vec<HandSeen>,
    emitted: Vec<Emitted>,
    frames_pushed: u64,
    scene: bool,
}

impl Live {
    /// A live compiler; with a scene, `resolved` events are given. Fails on
    /// invalid dwell options (E0700) or a model of another feature layout (E0702).
    pub fn new(
        clf: Box<dyn PoseClassifier>,
        opts: &LiveOptions,
        scene: Option<Scene>,
    ) -> Result<Live, Error> {
        let frames = FramePipeline::new(clf.as_ref(), &opts.pipeline)?;
        let has_scene = scene.is_some();
        Ok(Live {
            clf,
            frames,
            teacher: Teacher::new(scene),
            opts: opts.clone(),
            hands: Vec::new(),
            emitted: Vec::new(),
            frames_pushed: 0,
            scene: has_scene,
        })
    }

    /// The token-level state (tokens, completeness, the `.gest` text).
    pub fn teacher(&self) -> &Teacher {
        &self.teacher
    }

    /// The `started` event and the empty program's `expect` and `program`.
    pub fn start(&mut self, input: &str, frame_kind: Option<FrameKind>) -> Vec<Event> {
        let mut out = vec![Event::Started(Started {
            version: EVENTS_VERSION,
            input: input.to_string(),
            frame_kind,
            scene: self.scene,
        })];
        out.extend(self.teacher.state_events());
        out
    }

    /// Feeds one frame: its `pose` / `hand_lost` events, then the events of
    /// every token it decided.
    pub fn push_frame(&mut self, frame: Frame) -> Result<Vec<Event>, Error> {
        let mut out = Vec::new();
        self.frames_pushed += 1;
        let (hands, interval) = (&mut self.hands, self.opts.pose_interval);
        self.frames
            .push(self.clf.as_mut(), frame, &mut self.emitted, |c, dwell| {
                for uid in c.ended {
                    if let Some(i) = hands.iter().position(|h| h.uid == *uid) {
                        let h = hands.remove(i);
                        out.push(Event::HandLost(HandLost {
                            hand: h.id,
                            t: c.frame.t,
                        }));
                    }
                }
                for (a, probs) in c.tracks.iter().zip(c.probs) {
                    let label = argmax(probs);
                    let p = dwell.progress(a.uid);
                    let phase = p.map(|p| p.phase).unwrap_or(Phase::Armed);
                    let dwell_label = p.and_then(|p| p.label);
                    let t = c.frame.t;
                    let slot = hands.iter().position(|h| h.uid == a.uid);
                    let due = match slot.map(|i| &hands[i]) {
                        None => true,
                        Some(h) => {
                            h.label != label
                                || h.phase != phase
                                || h.dwell_label != dwell_label
                                || t - h.last_t >= interval - 1e-9
                        }
                    };
                    if !due {
                        continue;
                    }
                    let seen = HandSeen {
                        uid: a.uid,
                        id: a.id as u64,
                        last_t: t,
                        label,
                        phase,
                        dwell_label,
                    };
                    match slot {
                        Some(i) => hands[i] = seen,
                        None => hands.push(seen),
                    }
                    out.push(Event::Pose(Pose {
                        hand: a.id as u64,
                        frame: c.frame.index,
                        t,
                        label: label.name().to_string(),
                        probability: probs[label.index()],
                        terminal: label.terminal(),
                        dwell: match phase {
                            Phase::Armed => DwellState::Armed,
                            Phase::Holding => DwellState::Holding,
                            Phase::Pending => DwellState::Pending,
                            Phase::Fired => DwellState::Fired,
                        },
                        dwell_label: dwell_label.map(|l| l.name().to_string()),
                        progress: p.map(|p| p.progress).unwrap_or(0.0),
                    }));
                }
            })?;
        self.decided(&mut out);
        Ok(out)
    }

    fn decided(&mut self, out: &mut Vec<Event>) {
        for e in std::mem::take(&mut self.emitted) {
            out.extend(self.teacher.push(
                e.token,
                Some(Decided {
                    frame: e.at_frame,
                    t: e.at_t,
                }),
            ));
        }
    }

    /// Adds a token directly (a front end other than landmarks, or a test).
    pub fn push_token(&mut self, token: Token) -> Vec<Event> {
        self.teacher.push(token, None)
    }

    /// Discards every token and any pose still being held; tracks start afresh.
    pub fn reset(&mut self) -> Vec<Event> {
        let mut discard = Vec::new();
        let _ = self.frames.finish(&mut discard);
        self.hands.clear();
        self.teacher.reset()
    }

    /// End of teaching: poses still pending are decided, then `diagnostic`s of
    /// the stream and `finished`. Afterwards the compiler may be reset and reused.
    pub fn end(&mut self) -> Vec<Event> {
        self.end_with(None, Diagnostics::default())
    }

    fn end_with(
        &mut self,
        report: Option<&SessionReport>,
        reader_diags: Diagnostics,
    ) -> Vec<Event> {
        let mut out = Vec::new();
        let warnings = self.frames.finish(&mut self.emitted);
        self.decided(&mut out);
        for d in reader_diags.0.into_iter().chain(warnings.0) {
            out.push(Event::Diagnostic(DiagnosticEvent { diagnostic: d }));
        }
        self.hands.clear();
        out.push(Event::Finished(Finished {
            tokens: self.teacher.tokens().len(),
            complete: self.teacher.complete(),
            dropped: self.teacher.dropped(),
            frames: report.map(|r| r.frames_read).unwrap_or(self.frames_pushed),
            frames_skipped: report.map(|r| r.frames_skipped()).unwrap_or(0),
            gest: self.teacher.gest(),
        }));
        out
    }

    /// Reads a session stream (gesturec-session or MediaPipe lines) as it
    /// arrives, one line at a time, and hands every event to `sink` as soon as
    /// it exists: `started`, then per frame, then the end of teaching at the end
    /// of the input. A `sink` error stops reading (E0901).
    pub fn run<R: BufRead>(
        &mut self,
        reader: R,
        name: &str,
        mut sink: impl FnMut(&Event) -> std::io::Result<()>,
    ) -> Result<SessionReport, Error> {
        let mut reader = SessionReader::open(reader, name, &self.opts.pipeline.session)?;
        let io = |e: std::io::Error| Error::io("the event output", &e);
        for e in self.start(name, Some(reader.kind())) {
            sink(&e).map_err(io)?;
        }
        // The header's own warnings, before any frame.
        for d in reader.take_diagnostics().0 {
            sink(&Event::Diagnostic(DiagnosticEvent { diagnostic: d })).map_err(io)?;
        }
        while let Some(read) = reader.next_read() {
            if let ReadStep::Frame(frame) = read {
                for e in self.push_frame(frame)? {
                    sink(&e).map_err(io)?;
                }
            }
            // What the reader has to say (a skipped line, an ignored field, a wrong image
            // size) when it is read, not at the end: a skipped line is said before the
            // next line arrives.
            for d in reader.take_diagnostics().0 {
                sink(&Event::Diagnostic(DiagnosticEvent { diagnostic: d })).map_err(io)?;
            }
        }
        let (report, diags) = reader.finish()?;
        for e in self.end_with(Some(&report), diags) {
            sink(&e).map_err(io)?;
        }
        Ok(report)
    }
}
