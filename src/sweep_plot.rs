//! `dexl sweep --plot FILE`: per derived area a grid of panels, one row per wrench
//! component and one column per swept axis, each run a pair of points at its
//! offset: the largest (red) and smallest (blue) value it measured. SVG via
//! plotters, like `dexl plot`.

use dexl_lang::program::Program;
use dexl_runtime::sweep::{self, SweepRuns, COMPONENTS};
use plotters::prelude::*;
use std::path::Path;

/// Draws every area of `runs` into one SVG picture at `out`.
pub fn draw(
    program: &Program,
    runs: &SweepRuns,
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let ids = sweep::swept_areas(program);
    let cols = ids
        .iter()
        .map(|id| crate::sweep::axis_names(program, *id).len())
        .max()
        .unwrap_or(1)
        .max(1);
    let rows = 6 * runs.areas.len().max(1);
    let root =
        SVGBackend::new(out, (320 * cols as u32 + 40, 200 * rows as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((rows, cols));
    for (ai, (id, area)) in ids.iter().zip(&runs.areas).enumerate() {
        let axes = crate::sweep::axis_names(program, *id);
        for (k, c) in COMPONENTS.iter().enumerate() {
            let (scale, unit) = if k < 3 { (1e3, "mN") } else { (1e6, "mN*mm") };
            for (j, axis) in axes.iter().enumerate() {
                let panel = &panels[(ai * 6 + k) * cols + j];
                let xs = |o: &[f64; 6]| {
                    let v = o[axis.index()];
                    if axis.is_rotation() {
                        v.to_degrees()
                    } else {
                        v * 1e3
                    }
                };
                let pts: Vec<(f64, f64, f64)> = area
                    .results
                    .iter()
                    .filter_map(|r| {
                        r.extremes
                            .as_ref()
                            .map(|e| (xs(&r.offset), e.lo[k] * scale, e.hi[k] * scale))
                    })
                    .collect();
                let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
                    (
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    ),
                    |(a, b, c, d), (x, lo, hi)| (a.min(*x), b.max(*x), c.min(*lo), d.max(*hi)),
                );
                if !x0.is_finite() {
                    (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
                }
                let px = ((x1 - x0) * 0.05).max(1e-9);
                let py = ((y1 - y0) * 0.08).max(1e-9);
                let mut chart = ChartBuilder::on(panel)
                    .caption(format!("{} {c}", area.area), ("sans-serif", 14))
                    .margin(8)
                    .x_label_area_size(30)
                    .y_label_area_size(56)
                    .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)?;
                chart
                    .configure_mesh()
                    .x_desc(if axis.is_rotation() {
                        format!("{} (deg)", axis.name())
                    } else {
                        format!("{} (mm)", axis.name())
                    })
                    .y_desc(unit)
                    .light_line_style(WHITE)
                    .draw()?;
                chart.draw_series(
                    pts.iter()
                        .map(|(x, _, hi)| Circle::new((*x, *hi), 3, RED.filled())),
                )?;
                chart.draw_series(
                    pts.iter()
                        .map(|(x, lo, _)| Circle::new((*x, *lo), 3, BLUE.filled())),
                )?;
            }
        }
    }
    root.present()?;
    Ok(())
}
