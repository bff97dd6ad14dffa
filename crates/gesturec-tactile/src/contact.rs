//! The `contact` agent: tells the recognisers which impulses the task itself causes.
//!
//! Takes: from its configuration, a list of task contacts, each a region of
//! the plane (a circle `{"center":[x,z],"radius":r}` or a box
//! `{"min":[x,z],"max":[x,z]}`) and/or an impulse vector (`{"direction":[fx,fz],
//! "tolerance_deg":a}`, optional `min_force`/`max_force` in N).
//! Gives: those filters, posted on the blackboard under its own name at every
//! step; the recognisers drop matching impulses (reported as `filtered`).
//! Must never: interpret gestures, or know which other agents exist. Removing
//! it simply stops the filtering.

use crate::blackboard::Blackboard;
use crate::nudge::ContactFilter;

/// The contact agent.
#[derive(Debug, Clone)]
pub struct ContactAgent {
    pub name: String,
    pub filters: Vec<ContactFilter>,
}

impl ContactAgent {
    pub fn step(&mut self, board: &mut Blackboard) {
        board.post_filters(&self.name, self.filters.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nudge::Region;
    use crate::trajectory::{Params, Shape};

    #[test]
    fn posts_its_filters_under_its_name() {
        let f = ContactFilter {
            region: Some(Region::Circle {
                center: [0.0, 0.0],
                radius: 0.05,
            }),
            vector: None,
        };
        let mut a = ContactAgent {
            name: "contact".into(),
            filters: vec![f.clone()],
        };
        let mut b = Blackboard::new(Shape::Rectangle, Params::default(), 0.05);
        a.step(&mut b);
        assert_eq!(b.filters(), vec![("contact".to_string(), f)]);
        b.forget("contact");
        assert!(b.filters().is_empty());
    }
}
