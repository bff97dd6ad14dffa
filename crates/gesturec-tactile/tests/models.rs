//! Each interpretation agent's fuzzy model on crafted nudges: the bundled
//! configuration's agents, one at a time, each on its own blackboard.

use gesturec_tactile::agents::{build, Agent, AgentConfig, Config};
use gesturec_tactile::blackboard::Blackboard;
use gesturec_tactile::diag::JsonPath;
use gesturec_tactile::features::{compute, FeatureConfig, Impulse, Situation};
use gesturec_tactile::nudge::Nudge;
use gesturec_tactile::trajectory::{norm, Params, Path, Shape, V2};

fn agent(name: &str) -> Box<dyn Agent> {
    let cfg = Config::default_config();
    let c: &AgentConfig = cfg
        .agents
        .iter()
        .find(|a| a.name() == name)
        .expect("agent in bundled config");
    build(c, &JsonPath::default()).unwrap()
}

/// A nudge of `force` when the robot is at arc `s` of `shape`.
fn nudge(shape: Shape, s: f64, force: V2, duration: f64) -> Nudge {
    let path = Path::new(shape, Params::default());
    let pose = path.pose(s);
    let features = compute(
        &Impulse {
            force,
            peak: norm(force) * 1.5,
            duration,
        },
        &Situation { path: &path, pose },
        &FeatureConfig::default(),
    );
    Nudge {
        t0: 1.0,
        t1: 1.0 + duration,
        at: pose.pos,
        force,
        features,
    }
}

/// Confidence of the agent right after the nudges, 2 s apart.
fn after(name: &str, shape: Shape, nudges: &[Nudge]) -> f64 {
    after_dt(name, shape, nudges, 2.0)
}

/// Confidence of the agent right after the nudges, `dt` seconds apart.
fn after_dt(name: &str, shape: Shape, nudges: &[Nudge], dt: f64) -> f64 {
    let mut a = agent(name);
    let mut b = Blackboard::new(shape, Params::default(), 0.05);
    let mut t = 1.0;
    a.step(0.0, None, &mut b);
    for n in nudges {
        t += dt;
        a.step(t, Some(n), &mut b);
    }
    a.confidence().unwrap()
}

// Rectangle 0.30 x 0.20 at the origin: BR corner at arc 0.3, TR 0.5, TL 0.8;
// right side middle 0.4, left side middle 0.9, bottom middle 0.15.
// Triangle: hypotenuse from arc 0.3 to 0.3 + 0.3606.
const HYP_MID: f64 = 0.3 + 0.1803;

#[test]
fn rectangle_model() {
    let pull = nudge(Shape::Triangle, HYP_MID, [10.0, 10.0], 0.4);
    let one = after("rectangle", Shape::Triangle, std::slice::from_ref(&pull));
    assert!(one > 0.3 && one < 0.6, "one pull is not enough: {one}");
    assert!(after("rectangle", Shape::Triangle, &[pull.clone(), pull]) >= 0.6);
    // tug out at a corner (pick-and-place's top-right corner)
    assert!(
        after(
            "rectangle",
            Shape::Pickplace,
            &[nudge(Shape::Pickplace, 0.5, [8.0, 8.0], 0.4)]
        ) > 0.3
    );
    // inward forces are inhibitory
    assert_eq!(
        after(
            "rectangle",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.5, [-8.0, -6.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn triangle_model() {
    let collapse = nudge(Shape::Rectangle, 0.5, [-9.0, -6.0], 0.4);
    let along_hyp = nudge(Shape::Rectangle, 0.3, [-9.0, 6.0], 0.4);
    assert!(
        after(
            "triangle",
            Shape::Rectangle,
            std::slice::from_ref(&collapse)
        ) > 0.3
    );
    assert!(after("triangle", Shape::Rectangle, &[collapse, along_hyp]) >= 0.6);
    // the bottom-left corner is the cross's, not the triangle's
    assert_eq!(
        after(
            "triangle",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.0, [9.0, 6.0], 0.4)]
        ),
        0.0
    );
    // tugging out is not a triangle gesture
    assert_eq!(
        after(
            "triangle",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.5, [9.0, 6.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn cross_model() {
    let notch = nudge(Shape::Rectangle, 0.0, [9.0, 6.0], 0.4);
    assert!(after("cross", Shape::Rectangle, &[notch.clone(), notch]) >= 0.6);
    assert_eq!(
        after(
            "cross",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.5, [-9.0, -6.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn pickplace_model() {
    // on the bottom side moving right, push back to the left
    let back = nudge(Shape::Rectangle, 0.15, [-10.0, 0.0], 0.4);
    assert!(after("pickplace", Shape::Rectangle, &[back.clone(), back]) >= 0.6);
    // pushing along the motion is not a reversal
    assert_eq!(
        after(
            "pickplace",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.15, [10.0, 0.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn null_model() {
    let hold = nudge(Shape::Rectangle, 0.15, [-10.0, 0.0], 2.2);
    assert!(after("null", Shape::Rectangle, std::slice::from_ref(&hold)) >= 0.6);
    let short = nudge(Shape::Rectangle, 0.15, [-10.0, 0.0], 0.5);
    assert_eq!(after("null", Shape::Rectangle, &[short]), 0.0);
    // a long hold is nothing else
    assert_eq!(
        after("pickplace", Shape::Rectangle, std::slice::from_ref(&hold)),
        0.0
    );
    assert_eq!(after("width", Shape::Rectangle, &[hold]), 0.0);
}

#[test]
fn width_model_alternation() {
    let right = nudge(Shape::Rectangle, 0.4, [12.0, 0.0], 0.4);
    let left = nudge(Shape::Rectangle, 0.9, [-12.0, 0.0], 0.4);
    let one = after("width", Shape::Rectangle, std::slice::from_ref(&right));
    // the same side once a lap (10 s) vs the two sides half a lap apart
    let same = after_dt(
        "width",
        Shape::Rectangle,
        &[right.clone(), right.clone()],
        10.0,
    );
    let alt = after_dt("width", Shape::Rectangle, &[right, left], 5.0);
    assert!(one < 0.6 && same < 0.6, "one {one} same side twice {same}");
    assert!(alt >= 0.6, "alternate {alt}");
    // force A: push further along the bottom side
    let a = nudge(Shape::Rectangle, 0.15, [12.0, 0.0], 0.4);
    assert!(after("width", Shape::Rectangle, &[a.clone(), a]) >= 0.6);
    // vertical gestures discredit width
    assert_eq!(
        after(
            "width",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.65, [0.0, 12.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn height_model() {
    let top = nudge(Shape::Rectangle, 0.65, [0.0, 12.0], 0.4);
    let bottom = nudge(Shape::Rectangle, 0.15, [0.0, -12.0], 0.4);
    assert!(after("height", Shape::Rectangle, &[top, bottom]) >= 0.6);
    assert_eq!(
        after(
            "height",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.4, [12.0, 0.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn thickness_model() {
    // cross, 0.30 x 0.20, t = 0.06: the right arm's bottom edge is segment 2
    // from (0.03,-0.03) to (0.15,-0.03), arc 0.06 + 0.07 .. + 0.12
    let s = 0.06 + 0.07 + 0.06;
    let pull_down = nudge(Shape::Cross, s, [0.0, -10.0], 0.4);
    assert!(
        after(
            "thickness",
            Shape::Cross,
            &[pull_down.clone(), pull_down.clone()]
        ) >= 0.6
    );
    assert!(
        after(
            "height",
            Shape::Cross,
            &[pull_down.clone(), pull_down.clone()]
        ) < 0.3
    );
    // thickness means nothing on a rectangle
    assert_eq!(
        after(
            "thickness",
            Shape::Rectangle,
            &[nudge(Shape::Rectangle, 0.15, [0.0, -10.0], 0.4)]
        ),
        0.0
    );
}

#[test]
fn parameter_agents_defer_to_shape_confusion() {
    let right = nudge(Shape::Rectangle, 0.4, [12.0, 0.0], 0.4);
    let mut calm = agent("width");
    let mut confused = agent("width");
    let mut b0 = Blackboard::new(Shape::Rectangle, Params::default(), 0.05);
    let mut b1 = Blackboard::new(Shape::Rectangle, Params::default(), 0.05);
    b1.sensors.insert("confusion".into(), 1.0);
    calm.step(1.0, Some(&right), &mut b0);
    confused.step(1.0, Some(&right), &mut b1);
    let (c0, c1) = (calm.confidence().unwrap(), confused.confidence().unwrap());
    assert!(c1 < c0 - 0.2, "calm {c0} confused {c1}");
}
