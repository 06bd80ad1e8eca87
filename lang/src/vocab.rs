//! Words the checked program and the runtime's computation modules share, plain
//! enums with no behaviour beyond naming: one definition each, so the program's
//! `fz > 300 mN` and the task force area of the Karlsruhe paper §5 speak of the same
//! component, and a script's `prismatic` joint is the hand model's.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One component of a wrench `[f; m]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WrenchComponent {
    /// Force along x (N).
    Fx,
    /// Force along y (N).
    Fy,
    /// Force along z (N).
    Fz,
    /// Moment about x (N·m).
    Mx,
    /// Moment about y (N·m).
    My,
    /// Moment about z (N·m).
    Mz,
}

impl WrenchComponent {
    /// All six, in `[f; m]` order.
    pub const ALL: [WrenchComponent; 6] = [
        WrenchComponent::Fx,
        WrenchComponent::Fy,
        WrenchComponent::Fz,
        WrenchComponent::Mx,
        WrenchComponent::My,
        WrenchComponent::Mz,
    ];

    /// Index in the stacked `[f; m]` vector.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for WrenchComponent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = ["fx", "fy", "fz", "mx", "my", "mz"][self.index()];
        f.write_str(s)
    }
}

/// Kind of a one-degree-of-freedom joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the joint axis; `q` in rad, effort in N·m.
    Revolute,
    /// Translation along the joint axis; `q` in m, effort in N.
    Prismatic,
}
