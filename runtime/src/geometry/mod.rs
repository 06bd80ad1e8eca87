//! Geometry: analytic surfaces with Gauss frames, curvature K, torsion T and metric M (seed 004 §2).
