//! dexl-runtime: turns a checked dexl `Program` into object motion, contact
//! kinematics, finger joint trajectories and grasp forces, and runs it on a backend.
//!
//! Module map (one physical role per module, see `ARCHITECTURE.md`):
//! - [`math`]: SE(3) poses, twists, wrenches, adjoints, screw motions, time profiles.
//! - [`geometry`]: analytic surfaces with Gauss frames, curvature, torsion and metric.
//! - [`hand`]: kinematic chains of the fingers: FK, Jacobians, IK, dynamics.
//! - [`contact`]: contact models P / PF / SF, grip and null matrices, rolling kinematics.
//! - [`grasp`]: force closure and grasp force optimisation.
//! - [`control`]: stiffness and admittance control.
//! - [`backend`]: the worlds a program runs on, behind one trait.
//! - [`interp`]: the interpreter, stop conditions, traces and reports.
//! - [`sweep`]: task force areas derived from physics runs over a tolerance box.
#![warn(missing_docs)]

pub mod backend;
pub mod contact;
pub mod control;
pub mod geometry;
pub mod grasp;
pub mod hand;
pub mod interp;
pub mod math;
pub mod sweep;
