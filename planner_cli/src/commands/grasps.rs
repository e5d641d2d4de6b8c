//! `planner grasps show` and `planner grasps render`: a grasp-set file at a terminal.

use std::path::Path;

use grasp::grasp_set::{hex, GraspSet};
use serde_json::json;

pub fn show(file: &std::path::Path, as_json: bool, limit: Option<usize>) -> crate::Result<()> {
    let set = GraspSet::read_from(file, None, None)?;
    let h = &set.header;
    let mut order: Vec<usize> = (0..set.grasps.len()).collect();
    order.sort_by(|&a, &b| set.grasps[b].epsilon.total_cmp(&set.grasps[a].epsilon));
    order.truncate(limit.unwrap_or(usize::MAX));
    if as_json {
        let p3 = |p: &nalgebra::Point3<f64>| [p.x, p.y, p.z];
        let grasps: Vec<_> = order.iter().map(|&i| grasp_json(&set, i)).collect();
        let doc = json!({
            "header": {
                "hand": h.hand_name, "object": h.object_name, "tool_version": h.tool_version,
                "hand_hash": hex(&h.hand_hash), "object_hash": hex(&h.object_hash),
                "grid_spacing": h.sampling.grid_spacing, "rolls": h.sampling.num_rolls,
                "preshapes": h.sampling.preshape_names, "mu": h.mu, "cone_edges": h.cone_edges,
                "center_of_mass": p3(&h.center_of_mass), "torque_scale": h.torque_scale,
                "finger_joints": h.finger_joint_names, "grasps": set.grasps.len(),
            },
            "grasps": grasps,
        });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(());
    }
    println!("grasp set {}", file.display());
    println!(
        "  hand {} ({}), object {} ({})",
        h.hand_name,
        &hex(&h.hand_hash)[..12],
        h.object_name,
        &hex(&h.object_hash)[..12]
    );
    println!(
        "  sampling: spacing {} m, {} rolls, preshapes {}; mu {}, {} cone edges; c = ({:.4}, {:.4}, {:.4}), rho = {:.4} m; {}",
        h.sampling.grid_spacing, h.sampling.num_rolls, h.sampling.preshape_names.join(", "), h.mu, h.cone_edges,
        h.center_of_mass.x, h.center_of_mass.y, h.center_of_mass.z, h.torque_scale, h.tool_version
    );
    println!("  {} grasps", set.grasps.len());
    println!(
        "  {:>6} {:>10} {:>28} {:>24} {:>6} {:>8} {:>4}",
        "index", "epsilon", "target (m)", "approach", "roll", "preshape", "nc"
    );
    for &i in &order {
        let g = &set.grasps[i];
        println!(
            "  {i:>6} {:>10.6} ({:>7.4}, {:>7.4}, {:>7.4}) ({:>6.3}, {:>6.3}, {:>6.3}) {:>6.3} {:>8} {:>4}",
            g.epsilon, g.target.x, g.target.y, g.target.z, g.approach.x, g.approach.y, g.approach.z, g.roll,
            h.sampling.preshape_names.get(g.preshape_index as usize).map(String::as_str).unwrap_or("?"),
            g.contacts.len()
        );
    }
    Ok(())
}

/// Grasp `i` of `set` as `grasps show --json` exports it.
fn grasp_json(set: &GraspSet, i: usize) -> serde_json::Value {
    let h = &set.header;
    let g = &set.grasps[i];
    let v3 = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let p3 = |p: &nalgebra::Point3<f64>| [p.x, p.y, p.z];
    let q = g.hand_pose.rotation.quaternion();
    json!({
        "index": i,
        "target": p3(&g.target), "approach": v3(&g.approach), "roll": g.roll,
        "preshape": h.sampling.preshape_names.get(g.preshape_index as usize),
        "preshape_joints": g.preshape_joints,
        "hand_pose": {"position": v3(&g.hand_pose.translation.vector), "quaternion": [q.w, q.i, q.j, q.k]},
        "finger_joints": g.finger_joints,
        // The contacts ε was computed from: the file also keeps the policy's repeated
        // contacts, which precompute drops before scoring (and on which an independent Qhull,
        // e.g. scipy's, can fail).
        "contacts": g.scored_contact_indices().into_iter().map(|k| &g.contacts[k]).map(|c| json!({"point": p3(&c.point), "normal": v3(&c.normal), "link": c.link})).collect::<Vec<_>>(),
        "mu": h.mu, "cone_edges": h.cone_edges,
        "center_of_mass": p3(&h.center_of_mass), "torque_scale": h.torque_scale,
        "epsilon": g.epsilon, "volume": g.volume,
    })
}

/// `planner grasps render`: the object, its surface points and the grasps' approaches.
pub fn render(file: &Path, out: &Path, width: u32, height: u32) -> crate::Result<()> {
    let set = GraspSet::read_from(file, None, None)?;
    let object = robots::load_object(&set.header.object_name)?;
    let samples: Vec<_> = object
        .sample_surface(set.header.sampling.grid_spacing, 0.01)?
        .iter()
        .map(|s| s.point)
        .collect();
    let view = robots::render::View {
        width,
        height,
        azimuth_deg: 35.0,
        elevation_deg: 35.0,
    };
    figures::render::render_grasp_set(&object, &samples, &set, &view, out)?;
    println!("{}: {} grasps drawn", out.display(), set.grasps.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The export's contacts are the ones ε was computed from (`Grasp::scored_contacts`), in
    /// order, with their links: no repeats, on every grasp of every shipped set.
    #[test]
    fn json_exports_the_scored_contacts() {
        let dir = planner::config::grasps_dir_or(None).unwrap();
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "grasps"))
            .collect();
        files.sort();
        assert_eq!(files.len(), 9, "{files:?}");
        let mut with_repeats = 0;
        for file in &files {
            let set = GraspSet::read_from(file, None, None).unwrap();
            for (i, g) in set.grasps.iter().enumerate() {
                let v = grasp_json(&set, i);
                let exported = v["contacts"].as_array().unwrap();
                let scored = g.scored_contacts();
                assert_eq!(exported.len(), scored.len(), "{} grasp {i}", file.display());
                for (e, c) in exported.iter().zip(&scored) {
                    let p: Vec<f64> = e["point"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect();
                    let n: Vec<f64> = e["normal"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect();
                    assert_eq!(p, c.point.coords.as_slice(), "{} grasp {i}", file.display());
                    assert_eq!(n, c.normal.as_slice(), "{} grasp {i}", file.display());
                    assert!(g
                        .contacts
                        .iter()
                        .any(|k| k.point == c.point && k.link == e["link"].as_str().unwrap()));
                }
                if scored.len() < g.contacts.len() {
                    with_repeats += 1;
                }
            }
        }
        // The shipped sets do hold grasps with repeated contacts (the reason for the rule).
        assert!(with_repeats > 0);
    }
}
