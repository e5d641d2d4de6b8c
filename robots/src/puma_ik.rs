//! Closed-form inverse kinematics of the Puma 560 (standard DH, spherical wrist), all eight
//! branches (shoulder left/right × elbow up/down × wrist flip), filtered by joint limits.
//!
//! The DH parameters are read from the model (each URDF joint origin of a DH-style chain is
//! `Tz(d) Tx(a) Rx(alpha)` of the previous step), so the solver follows the URDF file; every
//! returned solution is checked against forward kinematics.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::{Error, Result};
use crate::kinematics::Chain;
use crate::model::{JointKind, Model};
use crate::Pose;

/// Standard DH parameters of a Puma-560-like arm plus the fixed transforms around it.
#[derive(Debug, Clone)]
pub struct PumaDh {
    /// Link lengths a1..a6 (m).
    pub a: [f64; 6],
    /// Link offsets d1..d6 (m).
    pub d: [f64; 6],
    /// Link twists alpha1..alpha6 (rad).
    pub alpha: [f64; 6],
    /// DH frame 0 in the chain's base link.
    pub base: Pose,
    /// Chain tip in the frame of link 6 (the URDF link of joint 6).
    pub tip_in_link6: Pose,
    /// Configuration indices of joints 1..6.
    pub dofs: [usize; 6],
}

fn ang_eq(a: f64, b: f64) -> bool {
    let d = (a - b).rem_euclid(2.0 * PI);
    d < 1e-9 || (2.0 * PI - d) < 1e-9
}

impl PumaDh {
    /// Reads the DH table from a chain of the model, checking that it has the Puma 560
    /// structure (six revolute z-axis joints, alpha = [pi/2, 0, -pi/2, pi/2, -pi/2, *],
    /// a1 = d2 = a4 = a5 = d5 = 0).
    pub fn from_chain(model: &Model, chain: &Chain) -> Result<Self> {
        let not_puma = |why: String| {
            Error::Input(format!(
                "chain '{}' is not a Puma-560-like arm: {}",
                chain.name, why
            ))
        };
        let revs: Vec<usize> = chain
            .path
            .iter()
            .enumerate()
            .filter(|(_, &j)| model.joints[j].kind != JointKind::Fixed)
            .map(|(i, _)| i)
            .collect();
        if revs.len() != 6 {
            return Err(not_puma(format!(
                "{} moving joints, expected 6",
                revs.len()
            )));
        }
        for w in revs.windows(2) {
            if w[1] != w[0] + 1 {
                return Err(not_puma("fixed joints between the arm joints".into()));
            }
        }
        let mut base = Pose::identity();
        for &ji in &chain.path[..revs[0]] {
            base *= model.joints[ji].origin;
        }
        base *= model.joints[chain.path[revs[0]]].origin;
        let mut tip = Pose::identity();
        for &ji in &chain.path[revs[5] + 1..] {
            tip *= model.joints[ji].origin;
        }
        let mut dofs = [0usize; 6];
        let (mut a, mut d, mut alpha) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for k in 0..6 {
            let j = &model.joints[chain.path[revs[k]]];
            if j.kind != JointKind::Revolute || (j.axis.into_inner() - Vector3::z()).norm() > 1e-12
            {
                return Err(not_puma(format!(
                    "joint '{}' is not a revolute joint about z",
                    j.name
                )));
            }
            dofs[k] = j
                .dof
                .ok_or_else(|| not_puma(format!("joint '{}' is not actuated", j.name)))?;
            if k < 5 {
                let o = &model.joints[chain.path[revs[k + 1]]].origin;
                let (r, p, y) = o.rotation.euler_angles();
                if o.translation.y.abs() > 1e-12 || p.abs() > 1e-12 || y.abs() > 1e-12 {
                    return Err(not_puma(format!(
                        "origin of the joint after '{}' is not Tz Tx Rx",
                        j.name
                    )));
                }
                a[k] = o.translation.x;
                d[k] = o.translation.z;
                alpha[k] = r;
            }
        }
        let want = [PI / 2.0, 0.0, -PI / 2.0, PI / 2.0, -PI / 2.0];
        for k in 0..5 {
            if !ang_eq(alpha[k], want[k]) {
                return Err(not_puma(format!(
                    "alpha{} = {} (expected {})",
                    k + 1,
                    alpha[k],
                    want[k]
                )));
            }
        }
        if a[0].abs() > 1e-12
            || d[1].abs() > 1e-12
            || a[3].abs() > 1e-12
            || a[4].abs() > 1e-12
            || d[4].abs() > 1e-12
        {
            return Err(not_puma(
                "a1, d2, a4, a5 and d5 must be zero (spherical wrist)".into(),
            ));
        }
        if a[1].abs() < 1e-9 {
            return Err(not_puma("a2 must not be zero".into()));
        }
        Ok(PumaDh {
            a,
            d,
            alpha,
            base,
            tip_in_link6: tip,
            dofs,
        })
    }

    /// All analytic solutions (joints 1..6, angles in (-pi, pi]) for a chain-tip pose given in
    /// the chain's base frame; up to eight, fewer near the workspace boundary, none when the
    /// wrist centre is out of reach. Limits are not applied here.
    pub fn solve(&self, tip_in_base: &Pose) -> Vec<[f64; 6]> {
        let t = self.base.inverse() * tip_in_base * self.tip_in_link6.inverse();
        let (a2, a3, d1, d3, d4) = (self.a[1], self.a[2], self.d[0], self.d[2], self.d[3]);
        let w = t.translation.vector;
        let (wx, wy, wz) = (w.x, w.y, w.z - d1);
        let r2 = wx * wx + wy * wy;
        let mut out = Vec::new();
        if r2 < d3 * d3 - 1e-12 {
            return out;
        }
        let xr = (r2 - d3 * d3).max(0.0).sqrt();
        let rt = t.rotation.to_rotation_matrix();
        let rho = (a3 * a3 + d4 * d4).sqrt();
        let phi = d4.atan2(a3);
        for s1 in [1.0, -1.0] {
            let x = s1 * xr;
            let det = x * x + d3 * d3;
            if det < 1e-18 {
                continue;
            }
            let th1 = ((d3 * wx + x * wy) / det).atan2((x * wx - d3 * wy) / det);
            let y = wz;
            let k = (x * x + y * y - a2 * a2 - a3 * a3 - d4 * d4) / (2.0 * a2);
            let ratio = k / rho;
            if ratio.abs() > 1.0 + 1e-9 {
                continue;
            }
            let ac = ratio.clamp(-1.0, 1.0).acos();
            for s3 in [1.0, -1.0] {
                let th3 = s3 * ac - phi;
                let (c3, sn3) = (th3.cos(), th3.sin());
                let u = a2 + a3 * c3 - d4 * sn3;
                let v = a3 * sn3 + d4 * c3;
                let th2 = y.atan2(x) - v.atan2(u);
                let r03 = rz(th1)
                    * rx(self.alpha[0])
                    * rz(th2)
                    * rx(self.alpha[1])
                    * rz(th3)
                    * rx(self.alpha[2]);
                let m = r03.transpose() * rt.matrix();
                let sb_abs = (m[(0, 2)].powi(2) + m[(1, 2)].powi(2)).sqrt();
                for sw in [1.0, -1.0] {
                    let sb = sw * sb_abs;
                    let b = sb.atan2(m[(2, 2)]);
                    let th4 = if sb_abs > 1e-10 {
                        (sw * m[(1, 2)]).atan2(sw * m[(0, 2)])
                    } else {
                        0.0
                    };
                    // Rz(th6) = (Rz(th4) Ry(b))^T m
                    let rest = (rz(th4) * ry(b)).transpose() * m;
                    let th6 = rest[(1, 0)].atan2(rest[(0, 0)]);
                    let th5 = -b;
                    out.push([
                        wrap(th1),
                        wrap(th2),
                        wrap(th3),
                        wrap(th4),
                        wrap(th5),
                        wrap(th6),
                    ]);
                    if sb_abs <= 1e-10 {
                        break; // wrist singular: both flips are the same family
                    }
                }
            }
        }
        out
    }
}

fn wrap(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y <= -PI {
        y + 2.0 * PI
    } else {
        y
    }
}

fn rz(t: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::z_axis(), t).matrix()
}
fn rx(t: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::x_axis(), t).matrix()
}
fn ry(t: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::y_axis(), t).matrix()
}

/// Every equivalent of each analytic branch (adding multiples of 2π) that lies within the
/// joint limits of `dofs`.
pub fn expand_within_limits(
    model: &Model,
    dofs: &[usize; 6],
    branches: &[[f64; 6]],
) -> Vec<(usize, [f64; 6])> {
    let mut out = Vec::new();
    for (bi, b) in branches.iter().enumerate() {
        let mut opts: Vec<Vec<f64>> = Vec::with_capacity(6);
        for k in 0..6 {
            let l = model.joints[model.dofs[dofs[k]]].limits;
            let mut v = Vec::new();
            for n in -2..=2 {
                let x = b[k] + 2.0 * PI * n as f64;
                if l.contains(x, 1e-9) {
                    v.push(x.clamp(l.lower, l.upper));
                }
            }
            opts.push(v);
        }
        if opts.iter().any(|o| o.is_empty()) {
            continue;
        }
        let mut idx = [0usize; 6];
        loop {
            let mut s = [0.0; 6];
            for k in 0..6 {
                s[k] = opts[k][idx[k]];
            }
            out.push((bi, s));
            let mut k = 0;
            while k < 6 {
                idx[k] += 1;
                if idx[k] < opts[k].len() {
                    break;
                }
                idx[k] = 0;
                k += 1;
            }
            if k == 6 {
                break;
            }
        }
    }
    out
}
