//! The running system: robot + recogniser + agent network, sample by sample.
//!
//! Takes: the initial trajectory, a [`Config`], and stream items (force
//! samples and run-time agent commands) in time order.
//! Gives: the event stream — `nudge`, `filtered`, `shape`, `param`, `agent`,
//! optional `trace`, and a `final` summary — and read access to the robot
//! (the simulated operator watches it).
//! Must never: interpret forces itself (that is the agents' job), or let a bad
//! item stop the run.

use crate::agents::{build, Action, Config, Network};
use crate::blackboard::Blackboard;
use crate::diag::JsonPath;
use crate::forces::{Command, Item, Sample};
use crate::recognise::{Outcome, Recogniser};
use crate::trajectory::{Params, Robot, Shape, V2};
use serde::Serialize;
use std::collections::BTreeMap;

fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}
fn r4v(v: V2) -> V2 {
    [r4(v[0]), r4(v[1])]
}

/// One output event (a JSON line).
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "event", rename_all = "lowercase")]
pub enum Event {
    Nudge {
        t0: f64,
        t1: f64,
        at: V2,
        force: V2,
        features: BTreeMap<String, f64>,
    },
    Filtered {
        t0: f64,
        t1: f64,
        at: V2,
        force: V2,
        filter: String,
    },
    Shape {
        t: f64,
        from: Shape,
        to: Shape,
        confidence: f64,
        agent: String,
        /// Distance from the position on the old path to where the new one starts.
        gap: f64,
    },
    Param {
        t: f64,
        name: String,
        from: f64,
        to: f64,
        agent: String,
    },
    Agent {
        t: f64,
        action: String,
        name: String,
        #[serde(skip_serializing_if = "Option::is_none")]
        error: Option<String>,
    },
    Trace {
        t: f64,
        at: V2,
        confidence: BTreeMap<String, f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        confusion: Option<f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        token: Option<String>,
    },
    Final {
        t: f64,
        shape: Shape,
        width: f64,
        height: f64,
        thickness: f64,
        nudges: usize,
        filtered: usize,
        changes: usize,
        bad_samples: usize,
    },
}

impl Event {
    pub fn to_json(&self) -> String {
        serde_json::to_string(self)
            .unwrap_or_else(|e| format!("{{\"event\":\"error\",\"message\":\"{e}\"}}"))
    }
}

/// Options of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Emit `trace` events (every agent's confidence) at nudges and at this interval (s).
    pub trace: Option<f64>,
}

/// A running session; cloning it snapshots the robot, the recogniser and
/// every agent, and both copies then run on independently.
#[derive(Clone)]
pub struct Session {
    robot: Robot,
    recogniser: Recogniser,
    network: Network,
    options: RunOptions,
    last_trace: Option<f64>,
    pub nudges: usize,
    pub filtered: usize,
    pub changes: usize,
    pub bad_samples: usize,
    last_t: f64,
}

impl Session {
    pub fn new(
        shape: Shape,
        params: Params,
        config: &Config,
        options: RunOptions,
    ) -> Result<Session, String> {
        params.validate_for(shape)?;
        let mut board = Blackboard::new(shape, params, config.hysteresis);
        board.token_memory = config.token_memory;
        let network = Network::from_config(config, board)?;
        Ok(Session {
            robot: Robot::new(shape, params),
            recogniser: Recogniser::new(config.recogniser.clone()),
            network,
            options,
            last_trace: None,
            nudges: 0,
            filtered: 0,
            changes: 0,
            bad_samples: 0,
            last_t: 0.0,
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    pub fn network(&self) -> &Network {
        &self.network
    }
    pub fn network_mut(&mut self) -> &mut Network {
        &mut self.network
    }
    pub fn in_impulse(&self) -> bool {
        self.recogniser.in_impulse()
    }

    pub fn push_item(&mut self, item: &Item, out: &mut Vec<Event>) {
        match item {
            Item::Sample(s) => self.push_sample(s, out),
            Item::Command { t, command } => self.command(*t, command, out),
        }
    }

    pub fn command(&mut self, t: f64, c: &Command, out: &mut Vec<Event>) {
        match c {
            Command::RemoveAgent(name) => {
                let ok = self.network.remove(name);
                out.push(Event::Agent {
                    t,
                    action: "removed".into(),
                    name: name.clone(),
                    error: if ok {
                        None
                    } else {
                        Some("no such agent".into())
                    },
                });
            }
            Command::AddAgent(cfg) => {
                let name = cfg.name().to_string();
                let res = build(cfg, &JsonPath::default().key("add_agent"))
                    .map_err(|inv| format!("[{}] {}: {}", inv.code.as_str(), inv.path, inv.message))
                    .and_then(|a| self.network.add(a));
                out.push(Event::Agent {
                    t,
                    action: "added".into(),
                    name,
                    error: res.err(),
                });
            }
        }
    }

    pub fn push_sample(&mut self, s: &Sample, out: &mut Vec<Event>) {
        self.robot.advance_to(s.t);
        self.last_t = self.last_t.max(s.t);
        let filters = self.network.board.filters();
        let pose = self.robot.pose();
        let outcome = self.recogniser.push(s, pose, self.robot.path(), &filters);
        self.after(s.t, outcome, out);
    }

    fn after(&mut self, t: f64, outcome: Option<Outcome>, out: &mut Vec<Event>) {
        let nudge = match outcome {
            Some(Outcome::Nudge(n)) => {
                self.nudges += 1;
                out.push(Event::Nudge {
                    t0: r4(n.t0),
                    t1: r4(n.t1),
                    at: r4v(n.at),
                    force: r4v(n.force),
                    features: n
                        .features
                        .iter()
                        .map(|(k, v)| (k.clone(), r4(*v)))
                        .collect(),
                });
                Some(n)
            }
            Some(Outcome::Filtered { nudge, filter }) => {
                self.filtered += 1;
                out.push(Event::Filtered {
                    t0: r4(nudge.t0),
                    t1: r4(nudge.t1),
                    at: r4v(nudge.at),
                    force: r4v(nudge.force),
                    filter,
                });
                None
            }
            _ => None,
        };
        self.network.board.shape = self.robot.shape();
        self.network.board.params = *self.robot.params();
        let decision = self.network.step(t, nudge.as_ref());
        if let Some(d) = decision {
            if let Some(action) = d.action {
                self.apply(t, action, d.award.confidence, &d.award.winner, out);
            }
        }
        if let Some(every) = self.options.trace {
            let due = nudge.is_some() || self.last_trace.is_none_or(|l| t - l >= every);
            if due {
                self.last_trace = Some(t);
                out.push(Event::Trace {
                    t: r4(t),
                    at: r4v(self.robot.pose().pos),
                    confidence: self
                        .network
                        .confidences()
                        .into_iter()
                        .map(|(k, v)| (k, r4(v)))
                        .collect(),
                    confusion: self.network.board.sensor("confusion").map(r4),
                    token: self.network.board.token_holder().map(|s| s.to_string()),
                });
            }
        }
    }

    fn apply(
        &mut self,
        t: f64,
        action: Action,
        confidence: f64,
        agent: &str,
        out: &mut Vec<Event>,
    ) {
        let shape = self.robot.shape();
        let params = *self.robot.params();
        match action {
            Action::SetShape(to) => {
                if to != shape {
                    // a cross needs its arms to fit: shrink the thickness if they would not
                    let mut params = params;
                    let fit = params.fitting_thickness();
                    if to == Shape::Cross && fit != params.thickness {
                        out.push(Event::Param {
                            t: r4(t),
                            name: "thickness".into(),
                            from: r4(params.thickness),
                            to: r4(fit),
                            agent: agent.to_string(),
                        });
                        params.thickness = fit;
                    }
                    let j = self.robot.change(to, params);
                    self.changes += 1;
                    out.push(Event::Shape {
                        t: r4(t),
                        from: shape,
                        to,
                        confidence: r4(confidence),
                        agent: agent.to_string(),
                        gap: r4(j.gap),
                    });
                }
            }
            Action::SetParam { name, value } => {
                let mut p = params;
                let from = match name {
                    crate::agents::ParamName::Width => std::mem::replace(&mut p.width, value),
                    crate::agents::ParamName::Height => std::mem::replace(&mut p.height, value),
                    crate::agents::ParamName::Thickness => {
                        std::mem::replace(&mut p.thickness, value)
                    }
                };
                // keep the cross drawable: thickness stays below width and height
                if p.validate_for(shape).is_err() || (value - from).abs() < 1e-12 {
                    return;
                }
                self.robot.change(shape, p);
                self.changes += 1;
                out.push(Event::Param {
                    t: r4(t),
                    name: name.name().to_string(),
                    from: r4(from),
                    to: r4(value),
                    agent: agent.to_string(),
                });
            }
        }
        self.network.board.shape = self.robot.shape();
        self.network.board.params = *self.robot.params();
    }

    /// Ends the stream: flushes an impulse in progress and writes `final`.
    pub fn finish(&mut self, out: &mut Vec<Event>) {
        let filters = self.network.board.filters();
        let outcome = self.recogniser.flush(self.robot.path(), &filters);
        let t = self.last_t;
        if outcome.is_some() {
            self.after(t, outcome, out);
        }
        let p = *self.robot.params();
        out.push(Event::Final {
            t: r4(t),
            shape: self.robot.shape(),
            width: r4(p.width),
            height: r4(p.height),
            thickness: r4(p.thickness),
            nudges: self.nudges,
            filtered: self.filtered,
            changes: self.changes,
            bad_samples: self.bad_samples,
        });
    }
}

/// Runs a whole stream of items; `bad` is the number of rejected lines.
pub fn run_items(
    shape: Shape,
    params: Params,
    config: &Config,
    options: RunOptions,
    items: &[Item],
    bad: usize,
) -> Result<Vec<Event>, String> {
    let mut s = Session::new(shape, params, config, options)?;
    s.bad_samples = bad;
    let mut out = Vec::new();
    for i in items {
        s.push_item(i, &mut out);
    }
    s.finish(&mut out);
    Ok(out)
}
