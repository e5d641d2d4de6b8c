//! The TOML configuration next to each robot URDF: chains, hands, preshapes, named poses and
//! acceleration limits.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One named chain.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainConfig {
    /// Base link name.
    pub base: String,
    /// Tip link name.
    pub tip: String,
    /// IK solver: `"numeric"` (default) or `"puma560"`.
    #[serde(default)]
    pub solver: Option<String>,
}

/// One finger joint of a hand.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerConfig {
    /// Actuated joint name.
    pub joint: String,
    /// +1.0 when increasing the joint value closes the finger, -1.0 otherwise.
    pub closing: f64,
}

/// A named hand preshape: joint values set before closing.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreshapeConfig {
    /// Preshape name.
    pub name: String,
    /// Joint values (actuated hand joints); finger joints not listed start at their open limit.
    pub joints: BTreeMap<String, f64>,
}

/// One hand.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandConfig {
    /// The arm chain that carries the hand (its tip is the palm link or above it).
    pub chain: String,
    /// The link the palm frame is attached to; the hand is this link's subtree.
    pub palm_link: String,
    /// Palm frame origin in the palm link.
    pub origin: [f64; 3],
    /// Palm normal (approach axis) in the palm link.
    pub normal: [f64; 3],
    /// In-palm direction that marks zero roll, in the palm link.
    pub roll_axis: [f64; 3],
    /// Finger joints with their closing direction.
    pub fingers: Vec<FingerConfig>,
    /// Preshapes.
    pub preshapes: Vec<PreshapeConfig>,
    /// Clearance (metres) the hand keeps above the plane the object stands on (its frame's
    /// z = 0) while grasps are precomputed. A hand whose open fingers are longer than the
    /// object is tall needs it, or its grasps from above put the fingers through the table;
    /// absent, the object floats free (the paper's policy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support_clearance: Option<f64>,
}

/// The acceleration limit the robots crate gives every actuated joint of a robot whose TOML
/// names none (rad/s² or m/s²): no `[limits] acceleration` and no override for the joint.
///
/// URDF has no acceleration limit, so this is a made-up but moderate figure: a joint at 3.5 rad/s
/// (HRP2's shoulders) reaches full speed in 0.35 s, which a kinematic model tracks easily and
/// a real arm of that size would too.
pub const DEFAULT_ACCELERATION: f64 = 10.0;

/// The `[limits]` table: acceleration limits, which URDF cannot express.
///
/// ```toml
/// [limits]
/// acceleration = 10.0          # every actuated joint (rad/s² or m/s²)
/// [limits.joints]
/// r_hand_joint = 5.0           # overrides, by actuated joint name
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    /// Largest |acceleration| of every actuated joint not overridden (rad/s² or m/s²);
    /// absent, [`DEFAULT_ACCELERATION`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    /// Per-joint overrides of `acceleration`, by actuated joint name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub joints: BTreeMap<String, f64>,
}

/// The whole robot configuration file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Model name (the directory name under the models directory).
    pub name: String,
    /// URDF file, relative to the config file.
    pub urdf: String,
    /// Allowed-collision list file, relative to the config file.
    pub acl: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Named chains.
    pub chains: BTreeMap<String, ChainConfig>,
    /// Hands by name.
    #[serde(default)]
    pub hands: BTreeMap<String, HandConfig>,
    /// Named configurations (joint name → value; joints not named are zero).
    #[serde(default)]
    pub poses: BTreeMap<String, BTreeMap<String, f64>>,
    /// Acceleration limits (absent: [`DEFAULT_ACCELERATION`] for every joint).
    #[serde(default)]
    pub limits: LimitsConfig,
}

impl RobotConfig {
    /// Reads and parses a config file.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] when the file cannot be read, else those of [`RobotConfig::parse`].
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses config text (`path` is used in error messages).
    ///
    /// # Errors
    ///
    /// [`Error::Config`] when the text is not TOML of this shape (unknown keys included).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::Config {
            path: PathBuf::from(path),
            message: e.to_string(),
        })
    }
}
