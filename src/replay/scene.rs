//! The replay's scene, computed at export time: the bodies' shapes and poses from
//! the checked program, each finger's link frames by forward kinematics of the
//! script's hand at the trace's joint values, contact points, forces with their
//! relative cone margins, and the moves with their stop reasons; as the JSON the
//! page draws (numbers rounded to 1e-6 in SI units: µm, µN, µs).

use super::Rec;
use dexl_lang::program::{self, Program};
use dexl_lang::run_error::{RunCode, RunError};
use dexl_runtime::hand::{forward_kinematics, FingerModel};
use dexl_runtime::interp::report::MoveSummary;
use dexl_runtime::math::Pose;
use serde_json::{json, Value};
use std::collections::HashMap;

/// A move as the page labels it.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveInfo {
    /// Index in execution order (the trace's `step_move`).
    pub index: usize,
    /// `FREE_MOVE`, `GUARDED_MOVE` or `COMPLIANT_MOVE`; empty when not known.
    pub kind: String,
    /// The moved object; empty when not known.
    pub object: String,
    /// The task calls that led to it, outermost first.
    pub tasks: Vec<String>,
    /// Start and end time (s).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// Why it stopped, as the summary says it.
    pub stop: String,
}

impl MoveInfo {
    /// The move as it ran.
    pub fn of(m: &MoveSummary) -> MoveInfo {
        MoveInfo {
            index: m.index,
            kind: m.kind.to_string(),
            object: m.object.clone(),
            tasks: m.tasks.clone(),
            start_s: m.start_s,
            end_s: m.end_s,
            stop: m.stop.to_string(),
        }
    }

    /// A move of the `moves` list of `dexl run --json`.
    pub fn parse(v: &Value) -> Result<MoveInfo, String> {
        let s = |k: &str| {
            v[k].as_str()
                .map(str::to_string)
                .ok_or_else(|| format!("a move without `{k}`"))
        };
        let n = |k: &str| {
            v[k].as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("a move without `{k}`"))
        };
        Ok(MoveInfo {
            index: v["index"]
                .as_u64()
                .and_then(|i| usize::try_from(i).ok())
                .ok_or("a move without `index`")?,
            kind: s("kind")?,
            object: s("object")?,
            tasks: v["tasks"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|t| t.as_str().map(str::to_string))
                        .collect()
                })
                .unwrap_or_default(),
            start_s: n("start_s")?,
            end_s: n("end_s")?,
            stop: s("stop")?,
        })
    }
}

/// Everything a replay page shows, ready to be written.
#[derive(Debug, Clone)]
pub struct Scene {
    json: Value,
}

/// The stop reason shown for a move a trace alone describes.
pub const STOP_NOT_RECORDED: &str = "not in the trace (`dexl replay --report` gives it)";

fn r6(x: f64) -> f64 {
    // `+ 0.0` writes −0 as 0.
    (x * 1e6).round() / 1e6 + 0.0
}

fn v3(v: [f64; 3]) -> Value {
    json!([r6(v[0]), r6(v[1]), r6(v[2])])
}

/// A pose as `[x, y, z, qw, qx, qy, qz]`.
fn pose7(p: &Pose) -> Value {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    json!([
        r6(t.x),
        r6(t.y),
        r6(t.z),
        r6(q.w),
        r6(q.i),
        r6(q.j),
        r6(q.k)
    ])
}

fn placement7(p: &program::Placement) -> Value {
    pose7(&p.to_pose())
}

/// The shape as the page builds it (SI, the script's frame of the shape).
fn shape_json(s: &program::Shape) -> Value {
    use program::Shape as S;
    match *s {
        S::Sphere { radius_m } => json!({"kind": "sphere", "radius": radius_m}),
        S::Cylinder { radius_m, height_m } => {
            json!({"kind": "cylinder", "radius": radius_m, "height": height_m})
        }
        S::Ellipsoid { semi_axes_m } => json!({"kind": "ellipsoid", "axes": semi_axes_m}),
        S::Box { size_m } => json!({"kind": "box", "size": size_m}),
        S::Plane => json!({"kind": "plane"}),
        S::Cone { radius_m, height_m } => {
            json!({"kind": "cone", "radius": radius_m, "height": height_m})
        }
        S::Torus {
            major_radius_m,
            minor_radius_m,
        } => json!({"kind": "torus", "major": major_radius_m, "minor": minor_radius_m}),
        S::PlateWithHole {
            size_m,
            hole_radius_m,
            chamfer_m,
        } => json!({
            "kind": "plate_with_hole",
            "size": size_m,
            "hole_radius": hole_radius_m,
            "chamfer": chamfer_m,
        }),
    }
}

/// The radius of a sphere about the shape's origin that holds it (m); 0 for a plane.
fn extent(s: &program::Shape) -> f64 {
    use program::Shape as S;
    let half_diag = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() / 2.0;
    match *s {
        S::Sphere { radius_m } => radius_m,
        S::Cylinder { radius_m, height_m } => radius_m.hypot(height_m / 2.0),
        S::Ellipsoid {
            semi_axes_m: [a, b, c],
        } => a.max(b).max(c),
        S::Box { size_m } | S::PlateWithHole { size_m, .. } => half_diag(size_m),
        S::Plane => 0.0,
        S::Cone { radius_m, height_m } => radius_m.max(height_m),
        S::Torus {
            major_radius_m,
            minor_radius_m,
        } => major_radius_m + minor_radius_m,
    }
}

/// The fingers of the program's grasps by contact name: hand and finger model.
fn finger_models(program: &Program) -> Result<HashMap<String, (String, FingerModel)>, RunError> {
    let mut hands = HashMap::new();
    for h in &program.hands {
        hands.insert(h.name.clone(), dexl_runtime::interp::world::hand_model(h)?);
    }
    let mut out = HashMap::new();
    for g in &program.grasps {
        for c in &g.contacts {
            let Some(fr) = c.finger else { continue };
            let hand = &program[fr.hand];
            let Some(finger) = hand.fingers.get(fr.finger as usize) else {
                continue;
            };
            let model = hands
                .get(&hand.name)
                .and_then(|m| m.fingers().iter().find(|f| f.name == finger.name));
            if let Some(m) = model {
                out.entry(c.name.clone())
                    .or_insert_with(|| (hand.name.clone(), m.clone()));
            }
        }
    }
    Ok(out)
}

/// How far a force is inside its friction cone, relative to the cone at its
/// normal force: margin / (μ f_n) in [−1, 1] (1 on the axis, 0 on the boundary,
/// negative outside).
pub fn relative_margin(force: [f64; 3], normal: [f64; 3], mu: f64, margin: f64) -> f64 {
    let f_n = -(force[0] * normal[0] + force[1] * normal[1] + force[2] * normal[2]);
    let cone = mu * f_n;
    if cone > 1e-12 {
        (margin / cone).clamp(-1.0, 1.0)
    } else if margin < -1e-12 {
        -1.0
    } else {
        0.0
    }
}

impl Scene {
    /// The scene of a run of `program` traced as `records` (in time order), its
    /// moves `moves` (those of the report; empty when only the trace is known).
    /// `source` says where it came from (`dexl run peg.dex (kinematic)`). A finger
    /// whose joint values do not fit the script's hand is a `dexl::replay::script`
    /// error: the trace is not of this script.
    pub fn build(
        title: &str,
        source: &str,
        program: &Program,
        mut moves: Vec<MoveInfo>,
        records: &[Rec],
    ) -> Result<Scene, RunError> {
        let models = finger_models(program)?;
        let default_object = program
            .grasps
            .first()
            .map(|g| program[g.object].name.clone())
            .or_else(|| program.objects.first().map(|o| o.name.clone()))
            .unwrap_or_default();
        // Moves the report does not know (a trace alone): their times from the trace.
        for r in records {
            match moves.iter_mut().find(|m| m.index == r.step_move) {
                Some(m) if m.stop == STOP_NOT_RECORDED => m.end_s = r.t,
                Some(_) => {}
                None => moves.push(MoveInfo {
                    index: r.step_move,
                    kind: String::new(),
                    object: default_object.clone(),
                    tasks: Vec::new(),
                    start_s: r.t,
                    end_s: r.t,
                    stop: STOP_NOT_RECORDED.to_string(),
                }),
            }
        }
        moves.sort_by_key(|m| m.index);
        let object_index = |name: &str| program.objects.iter().position(|o| o.name == name);

        let contacts: std::collections::HashSet<&str> = program
            .grasps
            .iter()
            .flat_map(|g| g.contacts.iter().map(|c| c.name.as_str()))
            .collect();
        let mut names: Vec<String> = Vec::new();
        let mut max_force: f64 = 0.0;
        let mut frames = Vec::with_capacity(records.len());
        for r in records {
            let mut fingers = Vec::with_capacity(r.fingers.len());
            for f in &r.fingers {
                let i = match names.iter().position(|n| *n == f.name) {
                    Some(i) => i,
                    None if !contacts.contains(f.name.as_str()) => {
                        return Err(RunError::new(
                            RunCode::ReplayScript,
                            format!(
                                "the trace's finger `{}` is no contact of the script's grasps",
                                f.name
                            ),
                            "replay a trace with the script that wrote it",
                        ));
                    }
                    None => {
                        names.push(f.name.clone());
                        names.len() - 1
                    }
                };
                let force = f.force;
                max_force = max_force
                    .max((force[0] * force[0] + force[1] * force[1] + force[2] * force[2]).sqrt());
                let mut v = json!({
                    "i": i,
                    "c": v3(f.point),
                    "f": v3(force),
                    "g": r6(f.margin),
                    "r": r6(relative_margin(force, f.normal, f.mu, f.margin)),
                    "s": f.mode == "slipping",
                });
                if let Some((_, model)) = models.get(&f.name) {
                    let q = nalgebra::DVector::from_column_slice(&f.q);
                    let k = forward_kinematics(model, &q).map_err(|e| {
                        RunError::new(
                            RunCode::ReplayScript,
                            format!(
                                "at t = {:.6} s the trace's finger `{}` does not fit the script's hand: {e}",
                                r.t, f.name
                            ),
                            "replay a trace with the script that wrote it",
                        )
                    })?;
                    // Base, every link frame, the fingertip frame (hemisphere centre).
                    let mut links = vec![pose7(&model.base)];
                    links.extend(k.links.iter().map(pose7));
                    links.push(pose7(&k.tip));
                    v["l"] = Value::Array(links);
                }
                fingers.push(v);
            }
            let mv = moves.iter().position(|m| m.index == r.step_move);
            let object = mv
                .and_then(|m| object_index(&moves[m].object))
                .or_else(|| object_index(&default_object))
                .unwrap_or(0);
            frames.push(json!({
                "t": r6(r.t),
                "m": mv,
                "o": object,
                "p": v3(r.position),
                "q": [r6(r.quaternion[0]), r6(r.quaternion[1]), r6(r.quaternion[2]), r6(r.quaternion[3])],
                "f": fingers,
            }));
        }
        let size = program
            .objects
            .iter()
            .map(|o| extent(&o.shape))
            .fold(0.0, f64::max)
            .max(1e-3);
        let bodies: Vec<Value> = program
            .objects
            .iter()
            .map(|o| {
                json!({"name": o.name, "kind": "object", "shape": shape_json(&o.shape),
                       "pose": placement7(&o.pose)})
            })
            .chain(program.fixtures.iter().map(|f| {
                json!({"name": f.name, "kind": "fixture", "shape": shape_json(&f.shape),
                       "pose": placement7(&f.pose)})
            }))
            .collect();
        let fingers: Vec<Value> = names
            .iter()
            .map(|n| match models.get(n) {
                Some((hand, m)) => json!({"name": n, "hand": hand, "radius": m.tip.radius,
                                          "dof": m.joints.len()}),
                None => json!({"name": n, "hand": null, "radius": 0.0, "dof": 0}),
            })
            .collect();
        let moves: Vec<Value> = moves
            .iter()
            .map(|m| {
                json!({"index": m.index, "kind": m.kind, "object": m.object, "tasks": m.tasks,
                       "start": r6(m.start_s), "end": r6(m.end_s), "stop": m.stop})
            })
            .collect();
        // The largest force is drawn 1.5 times the largest object's size long.
        let force_m_per_n = if max_force > 0.0 {
            1.5 * size / max_force
        } else {
            0.0
        };
        Ok(Scene {
            json: json!({
                "title": title,
                "source": source,
                "size": size,
                "force_m_per_n": force_m_per_n,
                "max_force": r6(max_force),
                "bodies": bodies,
                "fingers": fingers,
                "moves": moves,
                "frames": frames,
            }),
        })
    }

    /// The scene as the page reads it.
    pub fn json(&self) -> &Value {
        &self.json
    }

    /// Frames in the scene.
    pub fn frames(&self) -> usize {
        self.json["frames"].as_array().map_or(0, Vec::len)
    }
}
