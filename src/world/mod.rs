//! The world the robot acts in: the scene and its geometry.
//!
//! Takes: scene JSON (gesturec-scene, `docs/scene.md`) and rays, table points, boxes.
//! Gives: a validated [`scene::Scene`] (E03xx) and the only ray / box / table-plane /
//! footprint / stacking code of the project ([`geometry`]), and the world as a
//! program leaves it with the robot's pick and place rules ([`state`]).
//! Must never: know about gestures or programs.

pub mod geometry;
pub mod scene;
pub mod state;
