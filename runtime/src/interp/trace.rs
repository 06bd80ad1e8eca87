//! Trace streaming: one record per simulation step, written as JSON lines or CSV
//! while the run goes on (never buffered in memory), flushed after every move and on
//! every error so a failing run loses nothing it computed. Schema: `docs/trace.md`.

use serde::Serialize;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// One finger's state in a trace record. World coordinates, SI units.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FingerRecord {
    /// Finger name.
    pub name: String,
    /// Joint positions (rad, or m for prismatic joints): measured where the
    /// backend simulates the finger's joints (docs/trace.md).
    pub q: Vec<f64>,
    /// Measured joint velocities (rad/s or m/s); absent where the joints are not
    /// simulated.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub qdot: Vec<f64>,
    /// Joint torques applied (N·m or N); absent where the joints are not simulated.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tau: Vec<f64>,
    /// Contact point on the fingertip surface, from forward kinematics (m).
    pub tip_point: [f64; 3],
    /// Contact point on the object surface, from the object pose and η_o (m).
    pub object_point: [f64; 3],
    /// Outward object normal at the contact.
    pub normal: [f64; 3],
    /// Outward fingertip normal at the contact (opposite to `normal`).
    pub tip_normal: [f64; 3],
    /// Force the finger applies to the object (N): the plan's on a kinematic
    /// backend, measured on a dynamic one (docs/trace.md).
    pub force: [f64; 3],
    /// Force the plan asked of the finger (N); equal to `force` on a kinematic backend.
    pub planned_force: [f64; 3],
    /// Moment the finger applies to the object about the contact point (N·m): the
    /// torsional moment about the normal of a soft-finger (SF) contact, zero for P
    /// and PF contacts.
    pub moment: [f64; 3],
    /// Coulomb friction coefficient of the contact.
    pub mu: f64,
    /// Contact coordinates η_f on the fingertip surface.
    pub eta_finger: [f64; 2],
    /// Contact coordinates η_o on the object surface.
    pub eta_object: [f64; 2],
    /// Contact angle ψ between the two Gauss frames (rad).
    pub psi: f64,
    /// `rolling`, `slipping` or `fixed`.
    pub mode: &'static str,
    /// Distance of the force to its friction cone's boundary (N); negative outside.
    pub margin: f64,
    /// A sliding contact's direction of slide: the unit vector (world) along which
    /// the fingertip slides over the object (JSON only; absent for other contacts).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slide: Option<[f64; 3]>,
}

/// One step of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TraceRecord {
    /// Time since the start of the run (s).
    pub t: f64,
    /// Index of the move this step belongs to (0-based, in execution order).
    pub step_move: usize,
    /// Object position (m).
    pub position: [f64; 3],
    /// Object orientation as a unit quaternion (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Environment wrench on the object, force part (N).
    pub env_force: [f64; 3],
    /// Every external force on the object but the fingers' — gravity, load and
    /// environment (N); the finger forces balance it.
    pub external_force: [f64; 3],
    /// Their moment about the object origin, world axes (N·m).
    pub external_moment: [f64; 3],
    /// Per-finger states.
    pub fingers: Vec<FingerRecord>,
}

impl FingerRecord {
    /// A record with no name, joints or forces, to be filled in.
    pub fn empty() -> Self {
        Self {
            name: String::new(),
            q: Vec::new(),
            qdot: Vec::new(),
            tau: Vec::new(),
            tip_point: [0.0; 3],
            object_point: [0.0; 3],
            normal: [0.0; 3],
            tip_normal: [0.0; 3],
            force: [0.0; 3],
            planned_force: [0.0; 3],
            moment: [0.0; 3],
            mu: 0.0,
            eta_finger: [0.0; 2],
            eta_object: [0.0; 2],
            psi: 0.0,
            mode: "fixed",
            margin: 0.0,
            slide: None,
        }
    }
}

impl TraceRecord {
    /// A record of no step and no fingers, to be filled in (the step loop keeps
    /// one and refills it every step).
    pub fn empty() -> Self {
        Self {
            t: 0.0,
            step_move: 0,
            position: [0.0; 3],
            quaternion: [0.0; 4],
            env_force: [0.0; 3],
            external_force: [0.0; 3],
            external_moment: [0.0; 3],
            fingers: Vec::new(),
        }
    }
}

/// The file formats a trace can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceFormat {
    /// One JSON object per line.
    JsonLines,
    /// Comma-separated values, one row per step, a header from the first record.
    Csv,
}

impl TraceFormat {
    /// The format for a file name: `.jsonl` / `.json` or `.csv`; `None` otherwise.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("jsonl") | Some("json") | Some("ndjson") => Some(TraceFormat::JsonLines),
            Some("csv") => Some(TraceFormat::Csv),
            _ => None,
        }
    }
}

/// A destination for trace records.
pub trait TraceSink {
    /// Writes one record.
    fn record(&mut self, r: &TraceRecord) -> io::Result<()>;
    /// Pushes everything written so far to its destination.
    fn flush(&mut self) -> io::Result<()>;
    /// Ends the trace: what a trace of no records still holds (a CSV header),
    /// then [`TraceSink::flush`].
    fn finish(&mut self) -> io::Result<()> {
        self.flush()
    }
}

/// Discards every record (runs without `--trace`).
#[derive(Debug, Default)]
pub struct NullSink;

impl TraceSink for NullSink {
    fn record(&mut self, _: &TraceRecord) -> io::Result<()> {
        Ok(())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Streams records to a writer as JSON lines or CSV.
pub struct StreamSink<W: Write> {
    out: W,
    format: TraceFormat,
    header_written: bool,
}

impl StreamSink<BufWriter<File>> {
    /// Creates (truncates) `path` and streams to it in `format`.
    pub fn create(path: &Path, format: TraceFormat) -> io::Result<Self> {
        Ok(Self::new(BufWriter::new(File::create(path)?), format))
    }
}

impl<W: Write> StreamSink<W> {
    /// Streams to `out`.
    pub fn new(out: W, format: TraceFormat) -> Self {
        Self {
            out,
            format,
            header_written: false,
        }
    }

    /// The CSV header of a record with `fingers` (its finger entries).
    fn csv_header(r: &TraceRecord) -> String {
        Self::csv_header_of(&r.fingers)
    }

    fn csv_header_of(fingers: &[FingerRecord]) -> String {
        let mut h = vec![
            "t".to_string(),
            "move".into(),
            "x".into(),
            "y".into(),
            "z".into(),
            "qw".into(),
            "qx".into(),
            "qy".into(),
            "qz".into(),
            "env_fx".into(),
            "env_fy".into(),
            "env_fz".into(),
            "ext_fx".into(),
            "ext_fy".into(),
            "ext_fz".into(),
            "ext_mx".into(),
            "ext_my".into(),
            "ext_mz".into(),
        ];
        for f in fingers {
            let n = &f.name;
            for (i, _) in f.q.iter().enumerate() {
                h.push(format!("{n}.q{}", i + 1));
            }
            // Every row has the header's columns: a finger's joint velocities and
            // torques have a column each whether or not this record measured them
            // (empty where not: the kinematic world, a move's first record).
            for key in ["qdot", "tau"] {
                for i in 0..f.q.len() {
                    h.push(format!("{n}.{key}{}", i + 1));
                }
            }
            for key in [
                "tip",
                "obj",
                "normal",
                "tip_normal",
                "force",
                "planned_force",
                "moment",
            ] {
                for c in ["x", "y", "z"] {
                    h.push(format!("{n}.{key}_{c}"));
                }
            }
            for key in [
                "mu", "eta_f_u", "eta_f_v", "eta_o_u", "eta_o_v", "psi", "mode", "margin",
            ] {
                h.push(format!("{n}.{key}"));
            }
        }
        h.join(",")
    }

    fn csv_row(r: &TraceRecord) -> String {
        let mut v: Vec<String> = vec![fmt_f(r.t), r.step_move.to_string()];
        v.extend(r.position.iter().map(|x| fmt_f(*x)));
        v.extend(r.quaternion.iter().map(|x| fmt_f(*x)));
        v.extend(r.env_force.iter().map(|x| fmt_f(*x)));
        v.extend(r.external_force.iter().map(|x| fmt_f(*x)));
        v.extend(r.external_moment.iter().map(|x| fmt_f(*x)));
        for f in &r.fingers {
            v.extend(f.q.iter().map(|x| fmt_f(*x)));
            for measured in [&f.qdot, &f.tau] {
                if measured.len() == f.q.len() {
                    v.extend(measured.iter().map(|x| fmt_f(*x)));
                } else {
                    v.extend(std::iter::repeat_n(String::new(), f.q.len()));
                }
            }
            for a in [
                f.tip_point,
                f.object_point,
                f.normal,
                f.tip_normal,
                f.force,
                f.planned_force,
                f.moment,
            ] {
                v.extend(a.iter().map(|x| fmt_f(*x)));
            }
            v.push(fmt_f(f.mu));
            v.extend(f.eta_finger.iter().map(|x| fmt_f(*x)));
            v.extend(f.eta_object.iter().map(|x| fmt_f(*x)));
            v.push(fmt_f(f.psi));
            v.push(f.mode.to_string());
            v.push(fmt_f(f.margin));
        }
        v.join(",")
    }
}

fn fmt_f(x: f64) -> String {
    // Plain decimal (`1`, `-0.15`, `0.000001`), the shortest that round-trips.
    format!("{x}")
}

impl<W: Write> TraceSink for StreamSink<W> {
    fn record(&mut self, r: &TraceRecord) -> io::Result<()> {
        match self.format {
            TraceFormat::JsonLines => {
                serde_json::to_writer(&mut self.out, r).map_err(io::Error::other)?;
                self.out.write_all(b"\n")
            }
            TraceFormat::Csv => {
                if !self.header_written {
                    writeln!(self.out, "{}", Self::csv_header(r))?;
                    self.header_written = true;
                }
                writeln!(self.out, "{}", Self::csv_row(r))
            }
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    fn finish(&mut self) -> io::Result<()> {
        if self.format == TraceFormat::Csv && !self.header_written {
            // A run of no steps: the object's columns (no finger was recorded).
            writeln!(self.out, "{}", Self::csv_header_of(&[]))?;
            self.header_written = true;
        }
        self.out.flush()
    }
}

impl<W: Write> Drop for StreamSink<W> {
    fn drop(&mut self) {
        // Last resort for early returns; errors were reported by explicit flushes.
        let _ = self.out.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record() -> TraceRecord {
        TraceRecord {
            t: 0.001,
            step_move: 0,
            position: [0.0, 0.0, -0.15],
            quaternion: [1.0, 0.0, 0.0, 0.0],
            env_force: [0.0; 3],
            external_force: [0.0, 0.0, -0.39],
            external_moment: [0.0; 3],
            fingers: vec![FingerRecord {
                name: "f1".into(),
                q: vec![0.1, 0.2, 0.3],
                qdot: Vec::new(),
                tau: Vec::new(),
                tip_point: [0.006, 0.0, -0.14],
                object_point: [0.006, 0.0, -0.14],
                normal: [1.0, 0.0, 0.0],
                tip_normal: [-1.0, 0.0, 0.0],
                force: [-5.4, 0.0, 0.13],
                planned_force: [-5.4, 0.0, 0.13],
                moment: [0.0; 3],
                mu: 0.5,
                eta_finger: [0.0, 0.0],
                eta_object: [0.0, 0.01],
                psi: 0.0,
                mode: "rolling",
                margin: 2.5,
                slide: None,
            }],
        }
    }

    #[test]
    fn json_lines_round_trip_one_object_per_line() {
        let mut s = StreamSink::new(Vec::new(), TraceFormat::JsonLines);
        s.record(&record()).unwrap();
        s.record(&record()).unwrap();
        let text = String::from_utf8(std::mem::take(&mut s.out)).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
        assert_eq!(v["fingers"][0]["mode"], "rolling");
        assert_eq!(v["quaternion"][0], 1.0);
    }

    #[test]
    fn csv_header_matches_row_width() {
        // The first record has no measured joint velocities and torques (a move's
        // first record, or the kinematic world), the second has them (rapier's
        // chains): the columns are the same. (The header was once written from the
        // first record alone and the measured rows ran six columns past it.)
        let mut s = StreamSink::new(Vec::new(), TraceFormat::Csv);
        s.record(&record()).unwrap();
        let mut measured = record();
        measured.fingers[0].qdot = vec![0.5, 0.25, 0.125];
        measured.fingers[0].tau = vec![0.01, 0.02, 0.03];
        s.record(&measured).unwrap();
        let text = String::from_utf8(std::mem::take(&mut s.out)).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        let width = lines[0].split(',').count();
        assert_eq!(width, 18 + 3 + 6 + 21 + 8);
        assert!(lines.iter().all(|l| l.split(',').count() == width));
        let x: f64 = lines[1].split(',').nth(4).unwrap().parse().unwrap();
        assert_eq!(x, -0.15);
        let header: Vec<_> = lines[0].split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let row1: Vec<_> = lines[1].split(',').collect();
        let row2: Vec<_> = lines[2].split(',').collect();
        assert_eq!(row1[col("f1.qdot1")], "");
        assert_eq!(row2[col("f1.qdot3")], "0.125");
        assert_eq!(row2[col("f1.tau2")], "0.02");
        assert_eq!(row1[col("f1.tip_x")], row2[col("f1.tip_x")]);
    }

    #[test]
    fn csv_numbers_are_plain_decimals() {
        let mut s = StreamSink::new(Vec::new(), TraceFormat::Csv);
        s.record(&record()).unwrap();
        let text = String::from_utf8(std::mem::take(&mut s.out)).unwrap();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        // t, move, x, y, z, qw: 0.001, 0, 0, 0, -0.15, 1 — no exponents.
        assert_eq!(&row[..6], &["0.001", "0", "0", "0", "-0.15", "1"]);
        assert!(row
            .iter()
            .all(|c| !c.contains('e') || c.chars().all(char::is_alphabetic)));
    }

    #[test]
    fn csv_of_no_records_has_a_header() {
        let mut s = StreamSink::new(Vec::new(), TraceFormat::Csv);
        s.finish().unwrap();
        let text = String::from_utf8(std::mem::take(&mut s.out)).unwrap();
        assert_eq!(text.lines().count(), 1);
        assert!(text.starts_with("t,move,x,y,z,qw"));
        // Finishing again after records adds nothing.
        let mut s = StreamSink::new(Vec::new(), TraceFormat::Csv);
        s.record(&record()).unwrap();
        s.finish().unwrap();
        let text = String::from_utf8(std::mem::take(&mut s.out)).unwrap();
        assert_eq!(text.lines().count(), 2);
    }
}
