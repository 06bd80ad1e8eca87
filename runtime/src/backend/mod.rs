//! Backends: the worlds a program runs on (kinematic, rapier, styx) behind one trait (DESIGN.md §5).
