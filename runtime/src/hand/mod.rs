//! Hands: kinematic chains of the fingers, forward kinematics, Jacobians, inverse kinematics (seed 003 §7, seed 001 App. A).
