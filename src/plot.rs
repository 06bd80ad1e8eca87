//! `dexl plot TRACE` and `dexl run --plot`: a trace as an SVG picture (plotters'
//! SVG backend, no system library, text as SVG `<text>`): one panel per quantity
//! with time on the x axis, one series per finger (or coordinate) with a legend,
//! and the move boundaries marked with the reason each move stopped.

use dexl_runtime::interp::report::MoveSummary;
use plotters::prelude::*;
use std::path::Path;

/// What a picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum What {
    /// Normal and tangential force of every finger (N).
    Forces,
    /// Every finger's distance to its friction cone's boundary (N).
    Margins,
    /// The object's position (mm).
    Pose,
    /// Every finger's joint positions.
    Joints,
    /// Which fingers slip (1) or hold (0).
    Slip,
}

impl What {
    /// The quantity named `s` (`forces`, `margins`, `pose`, `joints`, `slip`).
    pub fn parse(s: &str) -> Result<What, String> {
        <What as clap::ValueEnum>::from_str(s, true)
    }
}

/// A move's end in a picture: when it ended and why.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveMark {
    /// End time (s).
    pub end_s: f64,
    /// `move 2 GUARDED_MOVE: contact(peg, table)`.
    pub label: String,
}

impl MoveMark {
    /// The mark of a move as it ran.
    pub fn of(m: &MoveSummary) -> MoveMark {
        MoveMark {
            end_s: m.end_s,
            label: format!("move {}: {}", m.index + 1, m.stop),
        }
    }
}

/// One step of a trace, as much as the pictures need.
struct Step {
    t: f64,
    step_move: u64,
    position: [f64; 3],
    fingers: Vec<Finger>,
}

struct Finger {
    name: String,
    normal_n: f64,
    tangential_n: f64,
    margin: f64,
    slipping: bool,
    q: Vec<f64>,
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    [num(&v[0]), num(&v[1]), num(&v[2])]
}

fn step_of(v: &serde_json::Value) -> Option<Step> {
    let fingers = v["fingers"]
        .as_array()?
        .iter()
        .map(|f| {
            let force = vec3(&f["force"]);
            let n = vec3(&f["normal"]);
            // The outward object normal: a finger pushes along −n.
            let fn_ = -(force[0] * n[0] + force[1] * n[1] + force[2] * n[2]);
            let tx = force[0] + fn_ * n[0];
            let ty = force[1] + fn_ * n[1];
            let tz = force[2] + fn_ * n[2];
            Finger {
                name: f["name"].as_str().unwrap_or("?").to_string(),
                normal_n: fn_,
                tangential_n: (tx * tx + ty * ty + tz * tz).sqrt(),
                margin: num(&f["margin"]),
                slipping: f["mode"] == "slipping",
                q: f["q"]
                    .as_array()
                    .map(|a| a.iter().map(num).collect())
                    .unwrap_or_default(),
            }
        })
        .collect();
    Some(Step {
        t: v["t"].as_f64()?,
        step_move: v["step_move"].as_u64()?,
        position: vec3(&v["position"]),
        fingers,
    })
}

/// A panel: a title, the y axis' name and its series.
struct Panel {
    title: String,
    y: &'static str,
    series: Vec<(String, Vec<(f64, f64)>)>,
}

fn per_finger(
    steps: &[Step],
    value: impl Fn(&Finger) -> Option<f64>,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for s in steps {
        for f in &s.fingers {
            let Some(v) = value(f) else { continue };
            match out.iter_mut().find(|(n, _)| *n == f.name) {
                Some((_, pts)) => pts.push((s.t, v)),
                None => out.push((f.name.clone(), vec![(s.t, v)])),
            }
        }
    }
    out
}

fn panels(steps: &[Step], what: What) -> Vec<Panel> {
    match what {
        What::Forces => vec![
            Panel {
                title: "normal force".into(),
                y: "N",
                series: per_finger(steps, |f| Some(f.normal_n)),
            },
            Panel {
                title: "tangential force".into(),
                y: "N",
                series: per_finger(steps, |f| Some(f.tangential_n)),
            },
        ],
        What::Margins => vec![Panel {
            title: "friction-cone margin".into(),
            y: "N",
            series: per_finger(steps, |f| Some(f.margin)),
        }],
        What::Slip => vec![Panel {
            title: "slip".into(),
            y: "slipping (1) / holding (0)",
            series: per_finger(steps, |f| Some(if f.slipping { 1.0 } else { 0.0 })),
        }],
        What::Pose => vec![Panel {
            title: "object position".into(),
            y: "mm",
            series: ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    (
                        n.to_string(),
                        steps.iter().map(|s| (s.t, s.position[i] * 1e3)).collect(),
                    )
                })
                .collect(),
        }],
        What::Joints => {
            let names: Vec<String> = steps
                .first()
                .map(|s| s.fingers.iter().map(|f| f.name.clone()).collect())
                .unwrap_or_default();
            names
                .iter()
                .map(|name| {
                    let n = steps
                        .iter()
                        .flat_map(|s| s.fingers.iter().filter(|f| &f.name == name))
                        .map(|f| f.q.len())
                        .max()
                        .unwrap_or(0);
                    Panel {
                        title: format!("joints of {name}"),
                        y: "rad or m",
                        series: (0..n)
                            .map(|j| {
                                (
                                    format!("{name} q{}", j + 1),
                                    steps
                                        .iter()
                                        .flat_map(|s| s.fingers.iter().filter(|f| &f.name == name))
                                        .zip(steps.iter().map(|s| s.t))
                                        .filter_map(|(f, t)| f.q.get(j).map(|q| (t, *q)))
                                        .collect(),
                                )
                            })
                            .collect(),
                    }
                })
                .collect()
        }
    }
}

/// Reads the JSON-lines trace at `trace` and draws `what` to the SVG `out`, the
/// moves marked with `marks` (stop reasons) or, without them, where the trace's
/// move index changes. Returns the number of steps plotted.
pub fn plot_file(
    trace: &Path,
    marks: &[MoveMark],
    what: &[What],
    out: &Path,
) -> Result<usize, String> {
    let text = std::fs::read_to_string(trace)
        .map_err(|e| format!("cannot read {}: {e}", trace.display()))?;
    let mut steps = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| {
            format!(
                "{}:{}: not a JSON-lines trace record ({e}); plot a .jsonl trace",
                trace.display(),
                i + 1
            )
        })?;
        steps.push(step_of(&v).ok_or_else(|| {
            format!(
                "{}:{}: a record without t, step_move or fingers",
                trace.display(),
                i + 1
            )
        })?);
    }
    if steps.is_empty() {
        return Err(format!("{} holds no step", trace.display()));
    }
    let marks: Vec<MoveMark> = if marks.is_empty() {
        boundaries(&steps)
    } else {
        marks.to_vec()
    };
    let all: Vec<Panel> = what.iter().flat_map(|w| panels(&steps, *w)).collect();
    draw(&all, &steps, &marks, out).map_err(|e| format!("cannot draw {}: {e}", out.display()))?;
    Ok(steps.len())
}

/// Move ends where the trace's move index changes, and at its last step.
fn boundaries(steps: &[Step]) -> Vec<MoveMark> {
    let mut out = Vec::new();
    for w in steps.windows(2) {
        if w[0].step_move != w[1].step_move {
            out.push(MoveMark {
                end_s: w[0].t,
                label: format!("move {} ends", w[0].step_move + 1),
            });
        }
    }
    if let Some(last) = steps.last() {
        out.push(MoveMark {
            end_s: last.t,
            label: format!("move {} ends", last.step_move + 1),
        });
    }
    out
}

fn draw(
    panels: &[Panel],
    steps: &[Step],
    marks: &[MoveMark],
    out: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let t0 = steps.first().map_or(0.0, |s| s.t);
    let mut t1 = steps.last().map_or(1.0, |s| s.t);
    if t1 <= t0 {
        t1 = t0 + 1e-3;
    }
    let height = 260 * panels.len().max(1) as u32;
    let root = SVGBackend::new(out, (900, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(panels) {
        let (mut lo, mut hi) = p
            .series
            .iter()
            .flat_map(|(_, pts)| pts.iter().map(|(_, y)| *y))
            .filter(|y| y.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1e-9);
        let (lo, hi) = (lo - pad, hi + pad * 2.5);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1, lo..hi)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(p.y)
            .light_line_style(WHITE)
            .draw()?;
        for (i, (name, pts)) in p.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            // At most about 1000 points a series (the last one kept): the picture
            // stays small and looks the same at its width.
            let every = pts.len().div_ceil(1000).max(1);
            let shown = pts
                .iter()
                .step_by(every)
                .chain(pts.last().filter(|_| (pts.len() - 1) % every != 0))
                .copied();
            chart
                .draw_series(LineSeries::new(shown, color.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
        }
        for m in marks {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(m.end_s, lo), (m.end_s, hi)],
                BLACK.mix(0.45),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                m.label.clone(),
                (m.end_s, hi),
                ("sans-serif", 11).into_font().color(&BLACK).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Right,
                        plotters::style::text_anchor::VPos::Top,
                    ),
                ),
            )))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// A trace sink that writes to one sink and, when there is one, to a second.
pub struct Tee(
    pub Box<dyn dexl_runtime::interp::trace::TraceSink>,
    pub Option<Box<dyn dexl_runtime::interp::trace::TraceSink>>,
);

impl dexl_runtime::interp::trace::TraceSink for Tee {
    fn record(&mut self, r: &dexl_runtime::interp::trace::TraceRecord) -> std::io::Result<()> {
        self.0.record(r)?;
        match &mut self.1 {
            Some(s) => s.record(r),
            None => Ok(()),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()?;
        match &mut self.1 {
            Some(s) => s.flush(),
            None => Ok(()),
        }
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.0.finish()?;
        match &mut self.1 {
            Some(s) => s.finish(),
            None => Ok(()),
        }
    }
}
