//! gesturec: hand-gesture landmark streams to robot programs.
