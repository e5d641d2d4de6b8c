//! Our side of `scripts/peer-benchmarks`. Each binary (`peer_fk`, `peer_collision`,
//! `peer_distance_map`, `peer_epsilon`, `peer_rrt`) writes the inputs of its row to a file that
//! the peer reads too (so both sides compute on the same numbers), times our implementation on
//! them, and prints one JSON object on stdout: `{"ours": what, "ours_ns": [ns per operation, one
//! per repetition], ...}`. Progress goes to stderr. Only the public APIs of robots, planner and
//! grasp are used.

use std::path::PathBuf;
use std::time::Instant;

use nalgebra::Vector3;
use robots::{GeometryShape, Pose};
use serde_json::{json, Value};

/// Command-line arguments shared by the binaries: `--inputs PATH` (where to write the inputs)
/// and `--reps N` (repetitions, default 7).
pub struct Args {
    /// The inputs file to write.
    pub inputs: PathBuf,
    /// Repetitions of the timed loop.
    pub reps: usize,
}

impl Args {
    /// Parses `std::env::args`; exits with a usage line on anything else.
    pub fn parse() -> Args {
        let mut inputs = None;
        let mut reps = 7;
        let mut it = std::env::args().skip(1);
        while let Some(a) = it.next() {
            match a.as_str() {
                "--inputs" => inputs = it.next().map(PathBuf::from),
                "--reps" => reps = it.next().and_then(|v| v.parse().ok()).unwrap_or(0),
                _ => usage(),
            }
        }
        match inputs {
            Some(inputs) if reps > 0 => Args { inputs, reps },
            _ => usage(),
        }
    }

    /// Writes `v` to the inputs file.
    pub fn write_inputs(&self, v: &Value) {
        std::fs::write(&self.inputs, serde_json::to_vec(v).unwrap())
            .unwrap_or_else(|e| panic!("writing {}: {e}", self.inputs.display()));
    }
}

fn usage() -> ! {
    eprintln!(
        "usage: {} --inputs PATH [--reps N]",
        std::env::args().next().unwrap_or_default()
    );
    std::process::exit(2)
}

/// Times `reps` repetitions of `ops` calls of `f(i)` (i = 0..ops) after one untimed warm-up
/// pass; returns nanoseconds per call, one figure per repetition.
pub fn time_reps(reps: usize, ops: usize, mut f: impl FnMut(usize)) -> Vec<f64> {
    for i in 0..ops {
        f(i);
    }
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            for i in 0..ops {
                f(i);
            }
            t.elapsed().as_nanos() as f64 / ops as f64
        })
        .collect()
}

/// Prints the result line of our side.
pub fn print_result(ours: &str, ours_ns: &[f64], extra: Value) {
    let mut v = json!({"ours": ours, "ours_ns": ours_ns});
    if let Value::Object(m) = extra {
        for (k, x) in m {
            v[k] = x;
        }
    }
    println!("{v}");
}

/// A pose as `[tx, ty, tz, r00, r01, r02, r10, r11, r12, r20, r21, r22]` (rotation row-major).
pub fn pose_json(p: &Pose) -> Value {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    let t = p.translation.vector;
    json!([
        t.x,
        t.y,
        t.z,
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)]
    ])
}

/// A URDF primitive in the peers' format (URDF conventions: cylinders and capsules along z
/// with their full length, boxes by half extents), placed at `pose`.
pub fn geometry_json(pose: &Pose, shape: &GeometryShape) -> Value {
    let mut g = match shape {
        GeometryShape::Box { half_extents } => {
            json!({"type": "box", "half_extents": [half_extents.x, half_extents.y, half_extents.z]})
        }
        GeometryShape::Cylinder { radius, length } => {
            json!({"type": "cylinder", "radius": radius, "length": length})
        }
        GeometryShape::Capsule { radius, length } => {
            json!({"type": "capsule", "radius": radius, "length": length})
        }
        GeometryShape::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
        GeometryShape::Mesh(_) => panic!("the peer benchmarks use primitive shapes only"),
    };
    g["pose"] = pose_json(pose);
    g
}

/// The primitives of object `name` placed at `pose` (world frame), in the peers' format.
pub fn object_primitives(name: &str, pose: &Pose) -> Vec<Value> {
    let o = robots::load_object(name).unwrap();
    let poses = o.model.fk(&o.model.zero_config()).unwrap();
    let mut out = Vec::new();
    for (l, link) in o.model.links.iter().enumerate() {
        for g in &link.collisions {
            out.push(geometry_json(&(pose * poses[l] * g.origin), &g.shape));
        }
    }
    out
}

/// A pose from a translation and a rotation vector (axis × angle).
pub fn pose(x: f64, y: f64, z: f64, rotvec: Vector3<f64>) -> Pose {
    Pose::new(Vector3::new(x, y, z), rotvec)
}
