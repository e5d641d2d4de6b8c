//! JSON forms of poses and joint configurations used by the CLI and by other processes.

use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::Pose;

/// A pose as JSON: position (m) and unit quaternion `[w, x, y, z]`, in the model's root frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    /// Position x, y, z (m).
    pub position: [f64; 3],
    /// Orientation as a unit quaternion w, x, y, z.
    pub quaternion: [f64; 4],
}

impl From<&Pose> for PoseJson {
    fn from(p: &Pose) -> Self {
        let q = p.rotation.quaternion();
        let t = p.translation.vector;
        PoseJson {
            position: [t.x, t.y, t.z],
            quaternion: [q.w, q.i, q.j, q.k],
        }
    }
}

impl PoseJson {
    /// Converts to a [`Pose`]; the quaternion must be finite and close to unit length
    /// (|‖q‖ − 1| < 1e-3) and is then normalised.
    pub fn to_pose(&self) -> Result<Pose> {
        if !self
            .position
            .iter()
            .chain(self.quaternion.iter())
            .all(|x| x.is_finite())
        {
            return Err(Error::Input("pose has non-finite values".into()));
        }
        let [w, x, y, z] = self.quaternion;
        let q = Quaternion::new(w, x, y, z);
        if (q.norm() - 1.0).abs() > 1e-3 {
            return Err(Error::Input(format!(
                "quaternion [w, x, y, z] = {:?} is not unit length (norm {})",
                self.quaternion,
                q.norm()
            )));
        }
        let [px, py, pz] = self.position;
        Ok(Pose::from_parts(
            Translation3::new(px, py, pz),
            UnitQuaternion::from_quaternion(q),
        ))
    }
}

/// Parses a pose from JSON text: `{"position": [x, y, z], "quaternion": [w, x, y, z]}`.
pub fn parse_pose(text: &str) -> Result<Pose> {
    let p: PoseJson = serde_json::from_str(text).map_err(|e| {
        Error::Input(format!(
            "pose JSON must be {{\"position\": [x, y, z], \"quaternion\": [w, x, y, z]}}: {e}"
        ))
    })?;
    p.to_pose()
}

/// Parses joint values from JSON text: an object `{"joint": value, ...}` (joints not given stay
/// at the `base` values, or zero) or an array with one value per actuated joint.
pub fn parse_joints(model: &Model, text: &str, base: Option<&[f64]>) -> Result<Vec<f64>> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| Error::Input(format!("joints JSON is not valid JSON: {e}")))?;
    match v {
        serde_json::Value::Object(map) => {
            let mut pairs = Vec::with_capacity(map.len());
            for (k, val) in &map {
                let x = val.as_f64().ok_or_else(|| {
                    Error::Input(format!("joint '{k}': value {val} is not a number"))
                })?;
                pairs.push((k.as_str(), x));
            }
            model.config_from_pairs(pairs, base)
        }
        serde_json::Value::Array(a) => {
            let mut q = Vec::with_capacity(a.len());
            for (i, val) in a.iter().enumerate() {
                q.push(val.as_f64().ok_or_else(|| {
                    Error::Input(format!("joint value #{i} ({val}) is not a number"))
                })?);
            }
            model.check_config(&q)?;
            Ok(q)
        }
        _ => Err(Error::Input(
            "joints JSON must be an object {\"joint\": value} or an array of values".into(),
        )),
    }
}

/// A configuration as a JSON object `{"joint": value}` over the actuated joints.
pub fn joints_to_json(model: &Model, q: &[f64]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (name, v) in model.dof_names().into_iter().zip(q) {
        m.insert(name.to_string(), serde_json::json!(v));
    }
    serde_json::Value::Object(m)
}
