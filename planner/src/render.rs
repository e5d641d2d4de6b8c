//! Pictures of grasp sets (like the paper's Fig. 4): the object, its sampled surface points,
//! and the approach direction of every force-closure grasp coloured by its quality ε.

use std::path::Path;

use nalgebra::Point3;
use robots::render::{cube_tris, render_scene_with, segment_tris, Tri, View};
use robots::ObjectModel;

use crate::grasp_set::GraspSet;
use crate::Result;

/// A blue–green–yellow colour ramp (close to viridis) for `t` in [0, 1].
pub fn colormap(t: f64) -> [f64; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.231, 0.322, 0.545],
        [0.129, 0.569, 0.549],
        [0.369, 0.788, 0.384],
        [0.993, 0.906, 0.144],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mut c = [0.0; 3];
    for k in 0..3 {
        c[k] = STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f;
    }
    c
}

/// Draws `object`, the surface points `samples` (grey dots) and, for each distinct
/// (P_t, P_d) of `set`, a line from P_t back along −P_d coloured by the best ε of the grasps
/// there (yellow best), to `out` (PNG).
pub fn render_grasp_set(
    object: &ObjectModel,
    samples: &[Point3<f64>],
    set: &GraspSet,
    view: &View,
    out: &Path,
) -> Result<()> {
    let size = object.local_aabb().extents().max();
    let dot = size * 0.006;
    let line = size * 0.12;
    let mut extra: Vec<Tri> = Vec::new();
    for p in samples {
        extra.extend(cube_tris(p, dot, [0.55, 0.55, 0.58]));
    }
    let max_eps = set.grasps.iter().map(|g| g.epsilon).fold(0.0, f64::max);
    // Best ε per approach (the rolls and preshapes of one target point share a line).
    let mut best: Vec<(Point3<f64>, nalgebra::Vector3<f64>, f64)> = Vec::new();
    for g in &set.grasps {
        match best
            .iter_mut()
            .find(|(t, a, _)| (t - g.target).norm() < 1e-9 && (a - g.approach).norm() < 1e-9)
        {
            Some(b) => b.2 = b.2.max(g.epsilon),
            None => best.push((g.target, g.approach, g.epsilon)),
        }
    }
    best.sort_by(|a, b| a.2.total_cmp(&b.2));
    for (t, a, eps) in &best {
        let from = t - a.normalize() * line;
        let c = colormap(if max_eps > 0.0 { eps / max_eps } else { 0.0 });
        extra.extend(segment_tris(&from, t, dot * 0.6, c));
    }
    let q = object.model.zero_config();
    let img = render_scene_with(
        &[(&object.model, &q, robots::Pose::identity())],
        &extra,
        view,
    )?;
    img.save_png(out)?;
    Ok(())
}
