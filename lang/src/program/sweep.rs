//! A force area derived from physics (`forces A from sweep TASK(…) on rapier { … }`):
//! the checked sweep the runtime executes — the task's statements, the body whose
//! initial pose is offset, the tolerance box of offsets and the number of samples.

use super::{Backend, BodyRef, Span, Statement};
use serde::{Deserialize, Serialize};

/// One axis of an initial pose offset: a translation along or a rotation about a
/// world axis through the body's origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OffsetAxis {
    /// Translation along world x (m).
    X,
    /// Translation along world y (m).
    Y,
    /// Translation along world z (m).
    Z,
    /// Rotation about world x through the body's origin (rad).
    Rx,
    /// Rotation about world y through the body's origin (rad).
    Ry,
    /// Rotation about world z through the body's origin (rad).
    Rz,
}

impl OffsetAxis {
    /// Every axis with its name as written in scripts.
    pub const ALL: [(OffsetAxis, &'static str); 6] = [
        (OffsetAxis::X, "x"),
        (OffsetAxis::Y, "y"),
        (OffsetAxis::Z, "z"),
        (OffsetAxis::Rx, "rx"),
        (OffsetAxis::Ry, "ry"),
        (OffsetAxis::Rz, "rz"),
    ];

    /// The axis written `name`.
    pub fn from_name(name: &str) -> Option<OffsetAxis> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(a, _)| *a)
    }

    /// Its name as written in scripts.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(a, _)| *a == self)
            .map_or("x", |(_, n)| n)
    }

    /// Index into an offset `[x, y, z, rx, ry, rz]`.
    pub fn index(self) -> usize {
        Self::ALL.iter().position(|(a, _)| *a == self).unwrap_or(0)
    }

    /// Whether the axis is a rotation.
    pub fn is_rotation(self) -> bool {
        self.index() >= 3
    }
}

/// One swept axis with its tolerance interval (m or rad, `lo < hi`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepAxis {
    /// The axis.
    pub axis: OffsetAxis,
    /// Lower end (m or rad).
    pub lo: f64,
    /// Upper end (m or rad).
    pub hi: f64,
    /// Span of the line.
    pub span: Span,
}

/// The sweep that derives a force area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The swept task's name.
    pub task: String,
    /// The backend the runs use (a physical one).
    pub backend: Backend,
    /// The body whose initial pose is offset.
    pub offset: BodyRef,
    /// The swept axes, in the order written (at least one, each once).
    pub axes: Vec<SweepAxis>,
    /// Runs: the 2^d corners of the box, then interior samples.
    pub samples: usize,
    /// Each bound is widened by this fraction of the component's range.
    pub margin: f64,
    /// Whether the steps of a failed run count toward the box (`failed = include`);
    /// by default (`exclude`) failed runs are listed but their wrenches left out.
    #[serde(default)]
    pub count_failed: bool,
    /// What one run executes: the grasp active where the area is declared, then the
    /// task's statements. Moves that plan `optimal over` the area being derived plan
    /// with the sweep's `force` method instead (`min_normal` when none is given).
    pub statements: Vec<Statement>,
    /// Span of the call `TASK(…)`.
    pub call_span: Span,
    /// Span of `from sweep … }`.
    pub span: Span,
    /// Whether the runtime has filled in the area's bounds from the sweep's result.
    #[serde(default)]
    pub derived: bool,
}

/// The most runs one sweep may ask for.
pub const MAX_SAMPLES: usize = 100_000;
