//! State: the per-robot states of section 4.3.5/4.3.6 and their transitions.
//!
//! Takes: requests to move from one state to another at a time, with a reason.
//! Gives: the current state and the full timestamped list of transitions, and
//! refuses transitions the thesis's state diagram does not have. Never: decides
//! *when* to move (that is `robot`), reads frames or the store.

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Looking for the user's face (LEDs flash amber).
    FaceFinding,
    /// Face found, watching for a selection gesture (solid orange).
    Ready,
    /// This robot saw its face inside the loop and said so (solid green).
    Selected,
    /// Another robot is selected and this one is not (solid red).
    AnotherSelected,
    /// Watching for the lateral command gesture.
    ReadCommand,
    /// Performing the commanded task (solid blue).
    Work,
}

impl State {
    pub fn as_str(self) -> &'static str {
        match self {
            State::FaceFinding => "face_finding",
            State::Ready => "ready",
            State::Selected => "selected",
            State::AnotherSelected => "another_selected",
            State::ReadCommand => "read_command",
            State::Work => "work",
        }
    }
}

/// Whether the state diagram has an edge from `a` to `b`.
pub fn allowed(a: State, b: State) -> bool {
    use State::*;
    matches!(
        (a, b),
        (FaceFinding, Ready)
            | (Ready, FaceFinding)
            | (Ready, Selected)
            | (Ready, AnotherSelected)
            | (AnotherSelected, Selected)
            | (Selected, ReadCommand)
            | (AnotherSelected, ReadCommand)
            | (ReadCommand, Work)
            | (ReadCommand, FaceFinding)
            | (Work, FaceFinding)
    )
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    pub t: f64,
    pub from: State,
    pub to: State,
    pub reason: String,
}

#[derive(Debug, Clone)]
pub struct Machine {
    state: State,
    since: f64,
    transitions: Vec<Transition>,
}

impl Machine {
    pub fn new(t0: f64) -> Self {
        Machine {
            state: State::FaceFinding,
            since: t0,
            transitions: Vec::new(),
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Time the current state was entered.
    pub fn since(&self) -> f64 {
        self.since
    }

    pub fn transitions(&self) -> &[Transition] {
        &self.transitions
    }

    /// Move to `to` at time `t` (never earlier than the last transition).
    /// Returns false, changing nothing, if the diagram has no such edge.
    pub fn go(&mut self, to: State, t: f64, reason: impl Into<String>) -> bool {
        if !allowed(self.state, to) {
            return false;
        }
        let t = t.max(self.since);
        self.transitions.push(Transition {
            t,
            from: self.state,
            to,
            reason: reason.into(),
        });
        self.state = to;
        self.since = t;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_cycle_is_allowed_and_timestamped() {
        let mut m = Machine::new(0.0);
        assert!(m.go(State::Ready, 1.0, "face"));
        assert!(m.go(State::Selected, 3.0, "inside"));
        assert!(m.go(State::ReadCommand, 4.0, "interval"));
        assert!(m.go(State::Work, 6.0, "left"));
        assert!(m.go(State::FaceFinding, 9.0, "done"));
        assert_eq!(m.transitions().len(), 5);
        assert!(m.transitions().windows(2).all(|w| w[0].t <= w[1].t));
        assert!(!m.go(State::Work, 10.0, "no such edge"));
        assert_eq!(m.state(), State::FaceFinding);
    }
}
