//! Gesture layer: tracked hands in, gesture events out. Filled in by the gesture issue.
