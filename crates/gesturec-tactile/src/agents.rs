//! Agents, their configuration file, and the network that hosts them.
//!
//! Takes: a configuration (JSON; see `config/agents.json` and docs/tactile.md)
//! listing agents of three kinds — `interpretation` (a fuzzy model of
//! weighted feature expressions feeding a [`Neuron`], acting on a shape or a
//! parameter), `confusion` and `contact` — plus the recogniser settings and
//! the blackboard hysteresis; at run time, nudges and time steps.
//! Gives: a [`Network`] whose agents can be added and removed while it runs;
//! each step every agent reads and posts on the [`Blackboard`], the token
//! holder arbitrates, and the winner's [`Action`] is returned.
//! Must never: let an agent refer to another agent (each reads only the
//! nudge, the robot state, sensors, and its own posting), or panic on a bad
//! configuration (it is rejected with a message).

use crate::blackboard::{Award, Blackboard};
use crate::confusion::{ConfusionAgent, ConfusionConfig};
use crate::contact::ContactAgent;
use crate::diag::{strict_json, utf8, Code, Diagnostic, Invalid, JsonPath};
use crate::fuzzy::{self, Expr};
use crate::neuron::{Neuron, NeuronConfig};
use crate::nudge::{ContactFilter, Nudge};
use crate::recognise::RecogniserConfig;
use crate::trajectory::Shape;
use serde::{Deserialize, Serialize};

/// What a winning interpretation agent does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ActionConfig {
    /// Switch the trajectory to this family.
    Shape { shape: Shape },
    /// Change a parameter by `step` (metres) in the direction of the gestures, kept within [min, max].
    Param {
        param: ParamName,
        step: f64,
        #[serde(default = "default_min")]
        min: f64,
        #[serde(default = "default_max")]
        max: f64,
    },
}

fn default_min() -> f64 {
    0.02
}
fn default_max() -> f64 {
    2.0
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamName {
    Width,
    Height,
    Thickness,
}

impl ParamName {
    pub fn name(self) -> &'static str {
        match self {
            ParamName::Width => "width",
            ParamName::Height => "height",
            ParamName::Thickness => "thickness",
        }
    }
}

/// An executed decision.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    SetShape(Shape),
    SetParam { name: ParamName, value: f64 },
}

/// One weighted feature of a fuzzy model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TermConfig {
    /// Fuzzy expression over feature memberships (and sensors such as `confusion`).
    pub when: String,
    /// Signed weight: > 0 reinforces, < 0 discredits the hypothesis.
    pub weight: f64,
    /// For parameter agents: +1 to grow, -1 to shrink the parameter.
    #[serde(default)]
    pub direction: f64,
    /// `"x"` or `"z"`: the term only counts when this nudge is on the opposite
    /// side of the centre (along that axis) from the previous nudge that
    /// matched it (alternating pulls on opposite sides).
    #[serde(default)]
    pub alternate: Option<String>,
    /// Optional note for readers of the config.
    #[serde(default)]
    pub note: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InterpretationConfig {
    pub name: String,
    /// Posting group: `shape` agents are the ones `confusion` watches.
    #[serde(default = "default_group")]
    pub group: String,
    pub action: ActionConfig,
    #[serde(default)]
    pub neuron: NeuronConfig,
    pub terms: Vec<TermConfig>,
    /// How long an alternation partner is remembered (s).
    #[serde(default = "default_alt_window")]
    pub alternate_window: f64,
}

fn default_group() -> String {
    "shape".into()
}
fn default_alt_window() -> f64 {
    15.0
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum AgentConfig {
    Interpretation(InterpretationConfig),
    Confusion {
        name: String,
        #[serde(flatten)]
        config: ConfusionConfig,
    },
    Contact {
        name: String,
        #[serde(default)]
        filters: Vec<ContactFilter>,
    },
}

impl AgentConfig {
    pub fn name(&self) -> &str {
        match self {
            AgentConfig::Interpretation(c) => &c.name,
            AgentConfig::Confusion { name, .. } | AgentConfig::Contact { name, .. } => name,
        }
    }
}

/// The whole configuration file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Config {
    #[serde(default = "default_hyst")]
    pub hysteresis: f64,
    /// See [`Blackboard::token_memory`].
    #[serde(default)]
    pub token_memory: f64,
    #[serde(default)]
    pub recogniser: RecogniserConfig,
    pub agents: Vec<AgentConfig>,
}

fn default_hyst() -> f64 {
    0.05
}

/// The bundled default configuration.
pub const DEFAULT_CONFIG: &str = include_str!("../config/agents.json");

/// Most agents a network hosts (configured plus added at run time).
pub const MAX_AGENTS: usize = 64;
/// Most terms in one agent's fuzzy model.
pub const MAX_TERMS: usize = 256;
/// Longest agent name (characters).
pub const MAX_NAME: usize = 64;

impl Config {
    /// Reads a configuration from JSON text: duplicate keys, shape errors and
    /// out-of-range values are all rejected with their line and column.
    pub fn from_json(text: &str) -> Result<Config, Diagnostic> {
        let c: Config = strict_json(text, Code::Json)?;
        c.validate().map_err(|inv| inv.locate_in(text, 0))?;
        Ok(c)
    }
    /// The same from bytes (invalid UTF-8 is located too).
    pub fn from_bytes(bytes: &[u8]) -> Result<Config, Diagnostic> {
        Config::from_json(utf8(bytes)?)
    }
    pub fn default_config() -> Config {
        // The bundled file is checked by a unit test; fall back to no agents
        // rather than panic should it ever be broken.
        Config::from_json(DEFAULT_CONFIG).unwrap_or(Config {
            hysteresis: default_hyst(),
            token_memory: 0.0,
            recogniser: RecogniserConfig::default(),
            agents: Vec::new(),
        })
    }
    pub fn validate(&self) -> Result<(), Invalid> {
        let root = JsonPath::default();
        if !(self.hysteresis.is_finite() && (0.0..=1.0).contains(&self.hysteresis)) {
            return Err(Invalid::new(
                Code::BadValue,
                &root.clone().key("hysteresis"),
                "hysteresis must be in [0, 1]",
            ));
        }
        if !(self.token_memory.is_finite() && (0.0..=3600.0).contains(&self.token_memory)) {
            return Err(Invalid::new(
                Code::BadValue,
                &root.clone().key("token_memory"),
                "token_memory must be in [0, 3600] s",
            ));
        }
        self.recogniser.validate(&root.clone().key("recogniser"))?;
        if self.agents.len() > MAX_AGENTS {
            return Err(Invalid::new(
                Code::TooManyAgents,
                &root.clone().key("agents").index(MAX_AGENTS),
                format!(
                    "{} agents configured; at most {MAX_AGENTS}",
                    self.agents.len()
                ),
            ));
        }
        let mut names = Vec::new();
        for (i, a) in self.agents.iter().enumerate() {
            let path = root.clone().key("agents").index(i);
            if names.contains(&a.name()) {
                return Err(Invalid::new(
                    Code::DuplicateAgent,
                    &path.key("name"),
                    format!("agent '{}' is configured twice", a.name()),
                ));
            }
            names.push(a.name());
            build(a, &path)?;
        }
        Ok(())
    }
}

/// The interface every agent offers the network.
pub trait Agent {
    fn name(&self) -> &str;
    /// Advances to time `t`, takes in the nudge (if one ended now), reads and
    /// posts on the blackboard.
    fn step(&mut self, t: f64, nudge: Option<&Nudge>, board: &mut Blackboard);
    /// Called when this agent was handed (or kept) the token; returns what to do.
    fn on_award(&mut self, _board: &Blackboard) -> Option<Action> {
        None
    }
    /// Confidence for traces, if the agent has one.
    fn confidence(&self) -> Option<f64> {
        None
    }
    /// A copy in the same state (for snapshots of a running network).
    fn clone_agent(&self) -> Box<dyn Agent>;
}

#[derive(Clone)]
struct Term {
    expr: Expr,
    weight: f64,
    direction: f64,
    alternate: Option<usize>,
    last_side: Option<(f64, f64)>,
}

/// An interpretation agent: fuzzy model + neuron + action.
#[derive(Clone)]
pub struct InterpretationAgent {
    name: String,
    group: String,
    action: ActionConfig,
    neuron: Neuron,
    terms: Vec<Term>,
    alt_window: f64,
    /// Signed, decaying evidence for the direction of a parameter change.
    direction: f64,
}

/// Checks an agent's name (`path` locates the agent).
fn check_name(name: &str, path: &JsonPath) -> Result<(), Invalid> {
    if name.trim().is_empty()
        || name.chars().count() > MAX_NAME
        || name.chars().any(char::is_control)
    {
        return Err(Invalid::new(
            Code::BadValue,
            &path.clone().key("name"),
            format!("an agent name must be 1 to {MAX_NAME} characters without control characters"),
        ));
    }
    Ok(())
}

impl InterpretationAgent {
    /// Builds the agent, rejecting any setting out of range (`path` locates
    /// the agent's configuration in its document).
    pub fn new(c: &InterpretationConfig, path: &JsonPath) -> Result<InterpretationAgent, Invalid> {
        check_name(&c.name, path)?;
        let bad = |p: JsonPath, m: &str| {
            Err(Invalid::new(
                Code::BadValue,
                &p,
                format!("agent '{}': {m}", c.name),
            ))
        };
        let n = c.neuron;
        let np = path.clone().key("neuron");
        if !(n.tau.is_finite() && n.tau > 0.0 && n.tau <= 1e6) {
            return bad(np.key("tau"), "neuron tau must be in (0, 1e6] s");
        }
        if !(n.threshold.is_finite() && (0.0..=1.0).contains(&n.threshold)) {
            return bad(np.key("threshold"), "neuron threshold must be in [0, 1]");
        }
        if !(n.max_stimulus.is_finite() && n.max_stimulus > 0.0 && n.max_stimulus <= 1e3) {
            return bad(
                np.key("max_stimulus"),
                "neuron max_stimulus must be in (0, 1000]",
            );
        }
        if let ActionConfig::Param { step, min, max, .. } = c.action {
            let ap = path.clone().key("action");
            if !(step.is_finite() && step > 0.0 && step <= 10.0) {
                return bad(ap.key("step"), "a parameter step must be in (0, 10] m");
            }
            if !(min.is_finite() && max.is_finite() && min > 0.0 && min < max && max <= 100.0) {
                return bad(ap, "a parameter action needs 0 < min < max <= 100 m");
            }
        }
        if !(c.alternate_window.is_finite() && (0.0..=1e6).contains(&c.alternate_window)) {
            return bad(
                path.clone().key("alternate_window"),
                "alternate_window must be in [0, 1e6] s",
            );
        }
        if c.terms.len() > MAX_TERMS {
            return bad(
                path.clone().key("terms").index(MAX_TERMS),
                &format!("at most {MAX_TERMS} terms"),
            );
        }
        let mut terms = Vec::new();
        for (i, t) in c.terms.iter().enumerate() {
            let tp = path.clone().key("terms").index(i);
            let expr = fuzzy::parse(&t.when).map_err(|e| {
                Invalid::new(
                    e.code,
                    &tp.clone().key("when"),
                    format!("agent '{}': {e}", c.name),
                )
            })?;
            let mut vars = Vec::new();
            expr.vars(&mut vars);
            for v in &vars {
                if !crate::features::MEMBERSHIPS.contains(&v.as_str()) && v != "confusion" {
                    return Err(Invalid::new(
                        Code::ExprUnknown,
                        &tp.key("when"),
                        format!(
                            "agent '{}': unknown feature '{v}' (see docs/tactile.md for the names)",
                            c.name
                        ),
                    ));
                }
            }
            if !(t.weight.is_finite() && t.weight.abs() <= 1e3) {
                return bad(
                    tp.key("weight"),
                    "a weight must be finite, within [-1000, 1000]",
                );
            }
            if !(t.direction.is_finite() && t.direction.abs() <= 1e3) {
                return bad(
                    tp.key("direction"),
                    "a direction must be finite, within [-1000, 1000]",
                );
            }
            let alternate = match t.alternate.as_deref() {
                None => None,
                Some("x") => Some(0),
                Some("z") => Some(1),
                Some(o) => {
                    return bad(
                        tp.key("alternate"),
                        &format!("alternate must be \"x\" or \"z\", not '{o}'"),
                    )
                }
            };
            terms.push(Term {
                expr,
                weight: t.weight,
                direction: t.direction,
                alternate,
                last_side: None,
            });
        }
        Ok(InterpretationAgent {
            name: c.name.clone(),
            group: c.group.clone(),
            action: c.action.clone(),
            neuron: Neuron::new(c.neuron),
            terms,
            alt_window: c.alternate_window,
            direction: 0.0,
        })
    }

    /// The stimulus a nudge gives this agent (Σ weight · membership) and the
    /// signed direction evidence of its positive terms.
    fn evidence(&mut self, t: f64, n: &Nudge, board: &Blackboard) -> (f64, f64) {
        let lookup = |name: &str| -> Option<f64> {
            if name == "confusion" {
                board.sensor("confusion")
            } else {
                n.features.get(name).copied()
            }
        };
        let center = board.params.center;
        let mut total = 0.0;
        let mut dir = 0.0;
        for term in &mut self.terms {
            let mut mu = term.expr.eval(&lookup);
            if let Some(axis) = term.alternate {
                let rel = n.at[axis] - center[axis];
                let side = if rel >= 0.0 { 1.0 } else { -1.0 };
                let opposite = match term.last_side {
                    Some((s, lt)) => s != side && t - lt <= self.alt_window,
                    None => false,
                };
                if mu >= 0.3 {
                    term.last_side = Some((side, t));
                }
                if !opposite {
                    mu = 0.0;
                }
            }
            total += term.weight * mu;
            if term.weight > 0.0 {
                dir += term.weight * mu * term.direction;
            }
        }
        (total, dir)
    }
}

impl Agent for InterpretationAgent {
    fn name(&self) -> &str {
        &self.name
    }
    fn step(&mut self, t: f64, nudge: Option<&Nudge>, board: &mut Blackboard) {
        let k = self.neuron.decay_factor(t);
        self.direction *= k;
        self.neuron.decay_to(t);
        if let Some(n) = nudge {
            let (x, d) = self.evidence(t, n, board);
            self.neuron.stimulate(x);
            self.direction += d;
        }
        board.post(
            &self.name,
            &self.group,
            self.neuron.confidence(),
            self.neuron.fires(),
        );
    }
    fn on_award(&mut self, board: &Blackboard) -> Option<Action> {
        match self.action {
            ActionConfig::Shape { shape } => Some(Action::SetShape(shape)),
            ActionConfig::Param {
                param,
                step,
                min,
                max,
            } => {
                let dir = self.direction;
                // an incremental action consumes the evidence that caused it
                self.neuron.reset();
                self.direction = 0.0;
                if dir.abs() < 1e-9 {
                    return None;
                }
                let cur = match param {
                    ParamName::Width => board.params.width,
                    ParamName::Height => board.params.height,
                    ParamName::Thickness => board.params.thickness,
                };
                let value = (cur + step * dir.signum()).clamp(min, max);
                Some(Action::SetParam { name: param, value })
            }
        }
    }
    fn confidence(&self) -> Option<f64> {
        Some(self.neuron.confidence())
    }
    fn clone_agent(&self) -> Box<dyn Agent> {
        Box::new(self.clone())
    }
}

impl Agent for ConfusionAgent {
    fn name(&self) -> &str {
        &self.name
    }
    fn step(&mut self, t: f64, _nudge: Option<&Nudge>, board: &mut Blackboard) {
        ConfusionAgent::step(self, t, board)
    }
    fn clone_agent(&self) -> Box<dyn Agent> {
        Box::new(self.clone())
    }
}

impl Agent for ContactAgent {
    fn name(&self) -> &str {
        &self.name
    }
    fn step(&mut self, _t: f64, _nudge: Option<&Nudge>, board: &mut Blackboard) {
        ContactAgent::step(self, board)
    }
    fn clone_agent(&self) -> Box<dyn Agent> {
        Box::new(self.clone())
    }
}

/// Builds an agent from its configuration, rejecting settings out of range
/// (`path` locates the configuration in its document).
pub fn build(c: &AgentConfig, path: &JsonPath) -> Result<Box<dyn Agent>, Invalid> {
    Ok(match c {
        AgentConfig::Interpretation(ic) => Box::new(InterpretationAgent::new(ic, path)?),
        AgentConfig::Confusion { name, config } => {
            check_name(name, path)?;
            config.validate(path)?;
            Box::new(ConfusionAgent::new(name, config.clone()))
        }
        AgentConfig::Contact { name, filters } => {
            check_name(name, path)?;
            for (i, f) in filters.iter().enumerate() {
                f.validate(&path.clone().key("filters").index(i))?;
            }
            Box::new(ContactAgent {
                name: name.clone(),
                filters: filters.clone(),
            })
        }
    })
}

/// A decision taken in a step.
pub struct Decision {
    pub award: Award,
    pub action: Option<Action>,
}

/// The hosted agents and their blackboard.
pub struct Network {
    agents: Vec<Box<dyn Agent>>,
    pub board: Blackboard,
}

/// A snapshot: every agent in its current state, and the blackboard.
impl Clone for Network {
    fn clone(&self) -> Network {
        Network {
            agents: self.agents.iter().map(|a| a.clone_agent()).collect(),
            board: self.board.clone(),
        }
    }
}

impl Network {
    pub fn new(board: Blackboard) -> Network {
        Network {
            agents: Vec::new(),
            board,
        }
    }

    pub fn from_config(cfg: &Config, board: Blackboard) -> Result<Network, String> {
        let mut n = Network::new(board);
        for (i, a) in cfg.agents.iter().enumerate() {
            let path = JsonPath::default().key("agents").index(i);
            let agent = build(a, &path).map_err(|inv| inv.message)?;
            n.add(agent)?;
        }
        Ok(n)
    }

    pub fn names(&self) -> Vec<String> {
        self.agents.iter().map(|a| a.name().to_string()).collect()
    }

    /// Adds an agent at run time (names must be unique, at most [`MAX_AGENTS`]).
    pub fn add(&mut self, agent: Box<dyn Agent>) -> Result<(), String> {
        if self.agents.len() >= MAX_AGENTS {
            return Err(format!(
                "[{}] the network already hosts {MAX_AGENTS} agents",
                Code::TooManyAgents.as_str()
            ));
        }
        if self.agents.iter().any(|a| a.name() == agent.name()) {
            return Err(format!(
                "an agent named '{}' is already running",
                agent.name()
            ));
        }
        self.agents.push(agent);
        Ok(())
    }

    /// Removes an agent at run time; its postings leave the blackboard.
    pub fn remove(&mut self, name: &str) -> bool {
        let before = self.agents.len();
        self.agents.retain(|a| a.name() != name);
        self.board.forget(name);
        before != self.agents.len()
    }

    /// Confidences of all agents that have one.
    pub fn confidences(&self) -> Vec<(String, f64)> {
        self.agents
            .iter()
            .filter_map(|a| a.confidence().map(|c| (a.name().to_string(), c)))
            .collect()
    }

    /// One step: every agent steps, then the token holder arbitrates.
    pub fn step(&mut self, t: f64, nudge: Option<&Nudge>) -> Option<Decision> {
        self.board.time = t;
        for a in self.agents.iter_mut() {
            a.step(t, nudge, &mut self.board);
        }
        let award = self.board.arbitrate()?;
        let action = self
            .agents
            .iter_mut()
            .find(|a| a.name() == award.winner)
            .and_then(|a| a.on_award(&self.board));
        Some(Decision { award, action })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_config_is_valid() {
        let c = Config::from_json(DEFAULT_CONFIG).unwrap();
        let names: Vec<&str> = c.agents.iter().map(|a| a.name()).collect();
        for n in [
            "rectangle",
            "triangle",
            "cross",
            "pickplace",
            "null",
            "width",
            "height",
            "thickness",
            "contact",
            "confusion",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
    }

    #[test]
    fn rejects_bad_configs() {
        let bad = [
            r#"{"agents":[{"kind":"interpretation","name":"a","action":{"shape":"rectangle"},"terms":[{"when":"nosuch","weight":1}]}]}"#,
            r#"{"agents":[{"kind":"interpretation","name":"a","action":{"shape":"rectangle"},"terms":[{"when":"corner &","weight":1}]}]}"#,
            r#"{"agents":[{"kind":"confusion","name":"a"},{"kind":"confusion","name":"a"}]}"#,
            r#"{"agents":[{"kind":"interpretation","name":"a","action":{"param":"width","step":-1},"terms":[]}]}"#,
            r#"{"agents":[{"kind":"interpretation","name":"a","neuron":{"tau":0},"action":{"shape":"null"},"terms":[]}]}"#,
            r#"{"agents":[{"kind":"robot","name":"a"}]}"#,
        ];
        for b in bad {
            assert!(Config::from_json(b).is_err(), "{b}");
        }
    }

    #[test]
    fn rejections_are_located_and_coded() {
        let text = "{\"recogniser\": {\"off_threshold\": -1},\n \"agents\": []}";
        let e = Config::from_json(text).unwrap_err();
        assert_eq!(
            (e.code, e.line, e.column),
            (Code::BadValue, Some(1), Some(34)),
            "{e}"
        );
        assert!(e.message.starts_with("recogniser.off_threshold:"), "{e}");
        let text = "{\"agents\": [\n {\"kind\": \"interpretation\", \"name\": \"a\", \"action\": {\"shape\": \"null\"},\n  \"terms\": [{\"when\": \"corner & (q1 | \", \"weight\": 1}]}]}";
        let e = Config::from_json(text).unwrap_err();
        assert_eq!(
            (e.code, e.line, e.column),
            (Code::ExprSyntax, Some(3), Some(22)),
            "{e}"
        );
        let e = Config::from_json("{\"agents\": [], \"agents\": []}").unwrap_err();
        assert_eq!((e.code, e.line), (Code::DuplicateKey, Some(1)), "{e}");
        let e = Config::from_json("{\"recogniser\": {\"max_duration\": 0}, \"agents\": []}")
            .unwrap_err();
        assert_eq!(e.code, Code::BadValue, "{e}");
        let e = Config::from_bytes(b"{\"agents\": [\"\xff\"]}").unwrap_err();
        assert_eq!(
            (e.code, e.line, e.column),
            (Code::Utf8, Some(1), Some(14)),
            "{e}"
        );
    }
}
