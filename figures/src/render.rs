//! Pictures of grasp sets (like the paper's Fig. 4): the object, its sampled surface points,
//! and the approach direction of every force-closure grasp coloured by its quality ε; and the
//! score pictures of a scene (Fig. 6: the distance map; Fig. 7: G_e, G_q, G_b and G).

use std::path::Path;

use nalgebra::Point3;
use robots::render::{cube_tris, render_scene_with, segment_tris, Tri, View};
use robots::ObjectModel;

use crate::{Error, Result};
use grasp::grasp_set::GraspSet;
use plan::{Action, Step};
use planner::distance_map::DistanceMap;
use planner::scoring::GraspScore;
use scene::object_follow::FollowedObject;
use scene::scene::{BodyKind, PlanningScene};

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

/// The scene around the target for the score pictures: the target and the obstacles within
/// 0.35 m of it (the table is left out: it would fill the frame), robot frame.
fn scene_items(scene: &PlanningScene) -> Result<Vec<(robots::Model, Vec<f64>, robots::Pose)>> {
    let centre = scene.target_pose.translation.vector;
    let mut items = vec![(
        scene.target.model.clone(),
        scene.target.model.zero_config(),
        scene.target_pose,
    )];
    for (i, b) in scene.obstacles.bodies().iter().enumerate() {
        if scene.obstacle_kinds[i] != BodyKind::Obstacle
            || (b.pose.translation.vector - centre).norm() > 0.35
        {
            continue;
        }
        let m = robots::load_object(&scene.obstacle_models[i])?;
        let q = m.model.zero_config();
        items.push((m.model, q, b.pose));
    }
    Ok(items)
}

fn draw(
    items: &[(robots::Model, Vec<f64>, robots::Pose)],
    extra: &[Tri],
    view: &View,
    out: &Path,
) -> Result<()> {
    let refs: Vec<(&robots::Model, &[f64], robots::Pose)> = items
        .iter()
        .map(|(m, q, p)| (m, q.as_slice(), *p))
        .collect();
    render_scene_with(&refs, extra, view)?.save_png(out)?;
    Ok(())
}

/// Writes the paper's Fig. 6 and Fig. 7 for a scene into `dir`:
/// `distance_map.png` (the map's points on the object coloured by clearance, yellow = far from
/// obstacles) and `g_e.png`, `g_q.png`, `g_b.png`, `g.png` (each grasp's approach coloured by
/// that term, normalised over the set; `g` on a log scale). Returns the files written.
pub fn render_scores(
    scene: &PlanningScene,
    map: &DistanceMap,
    set: &GraspSet,
    scores: &[GraspScore],
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>> {
    let view = View {
        width: 800,
        height: 600,
        azimuth_deg: 35.0,
        elevation_deg: 40.0,
    };
    let items = scene_items(scene)?;
    let size = scene.target.local_aabb().extents().max();
    let dot = size * 0.008;
    let mut written = Vec::new();
    let mut extra = Vec::new();
    for ((p, d), n) in map.points.iter().zip(&map.distances).zip(&map.normals) {
        let c = colormap(d / map.max_distance);
        // Lift the dot off the surface so that it is not hidden in the object.
        let n = n.normalize();
        extra.extend(cube_tris(&(scene.target_pose * (p + n * dot)), dot, c));
    }
    let path = dir.join("distance_map.png");
    draw(&items, &extra, &view, &path)?;
    written.push(path);
    let line = size * 0.15;
    type Term = fn(&GraspScore) -> f64;
    let terms: [(&str, Term); 4] = [
        ("g_e", |s| s.environment),
        ("g_q", |s| s.quality),
        ("g_b", |s| s.direction),
        ("g", |s| s.score.max(1e-300).ln()),
    ];
    for (name, term) in terms {
        let values: Vec<f64> = scores.iter().map(term).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Draw the best last so that it is on top.
        let mut order: Vec<usize> = (0..scores.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut extra = Vec::new();
        for k in order {
            let g = &set.grasps[scores[k].index];
            let t = scene.target_pose * g.target;
            let a = scene.target_pose.rotation * g.approach.normalize();
            let c = colormap(if hi > lo {
                (values[k] - lo) / (hi - lo)
            } else {
                1.0
            });
            extra.extend(segment_tris(&(t - a * line), &t, dot * 0.5, c));
        }
        let path = dir.join(format!("{name}.png"));
        draw(&items, &extra, &view, &path)?;
        written.push(path);
    }
    Ok(written)
}

/// The robot and the moved object at one moment of a plan: a key frame of
/// [`render_plan`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFrame {
    /// What the frame shows ("start", "attach right", "detach left", "end", …).
    pub label: String,
    /// The robot's configuration.
    pub q: Vec<f64>,
    /// The moved object's world pose.
    pub object_pose: robots::Pose,
}

/// The palm of `hand` at `q`, world frame (the robot at `base`).
fn world_palm(
    robot: &robots::Robot,
    base: &robots::Pose,
    hand: &str,
    q: &[f64],
) -> Result<robots::Pose> {
    Ok(base * robot.palm_pose(hand, q)?)
}

/// Moves the robot to the last point of step `k`'s trajectory (and the object with its
/// holder); false when the trajectory is empty.
fn apply(
    robot: &robots::Robot,
    base: &robots::Pose,
    k: usize,
    trajectory: &plan::Trajectory,
    q: &mut Vec<f64>,
    follow: &mut FollowedObject,
) -> Result<bool> {
    let Some(last) = trajectory.positions.last() else {
        return Ok(false);
    };
    if last.len() != trajectory.joint_names.len() {
        return Err(Error::InvalidInput(format!(
            "plan step {k}: {} joint names but {} positions",
            trajectory.joint_names.len(),
            last.len()
        )));
    }
    *q = robot
        .model
        .config_from_pairs(
            trajectory
                .joint_names
                .iter()
                .map(String::as_str)
                .zip(last.iter().copied()),
            Some(q),
        )
        .map_err(|e| Error::InvalidInput(format!("plan step {k}: {e}")))?;
    follow.follow(|h| world_palm(robot, base, h, q))?;
    Ok(true)
}

/// The key frames of a plan that moves `object`: the start configuration `start` (the object
/// at `object_pose`), the moment right after every attach and detach, and the end (left out
/// when it is the same moment as the last detach). Each trajectory step (motion, hand closing
/// and opening) moves the robot to its last point; the object keeps its pose relative to the
/// palm of the first hand that holds it, passes to the next holder on a release and otherwise
/// stays where it is (like the sim bridge). `base` is the robot's world pose.
///
/// Errors: a trajectory naming a joint the robot does not have (or with rows of the wrong
/// length or non-finite values), an unknown hand, an attach or detach of another object, a
/// detach from a hand that does not hold the object.
pub fn plan_key_frames(
    robot: &robots::Robot,
    base: &robots::Pose,
    start: &[f64],
    object: &str,
    object_pose: &robots::Pose,
    steps: &[Step],
) -> Result<Vec<PlanFrame>> {
    robot.model.check_config(start)?;
    let mut q = start.to_vec();
    let mut follow = FollowedObject::new(*object_pose);
    let frame = |label: String, q: &[f64], f: &FollowedObject| PlanFrame {
        label,
        q: q.to_vec(),
        object_pose: f.pose,
    };
    let mut frames = vec![frame("start".into(), &q, &follow)];
    let mut moved_since_key = false;
    let mut last_motion = String::new();
    for (k, step) in steps.iter().enumerate() {
        match &step.action {
            Action::Move(trajectory) => {
                if apply(robot, base, k, trajectory, &mut q, &mut follow)? {
                    moved_since_key = true;
                    last_motion = step.label.clone();
                }
            }
            Action::CloseHand { hand, trajectory } | Action::OpenHand { hand, trajectory } => {
                if apply(robot, base, k, trajectory, &mut q, &mut follow)? {
                    moved_since_key = true;
                    let verb = if matches!(step.action, Action::CloseHand { .. }) {
                        "close"
                    } else {
                        "open"
                    };
                    last_motion = format!("{verb} {hand}");
                }
            }
            Action::Attach { hand, object: o } | Action::Detach { hand, object: o } => {
                if o != object {
                    return Err(Error::InvalidInput(format!(
                        "plan step {k} moves '{o}', not '{object}' (see --object)"
                    )));
                }
                let verb = if matches!(step.action, Action::Attach { .. }) {
                    follow.attach(hand, &world_palm(robot, base, hand, &q)?);
                    "attach"
                } else {
                    robot.hand(hand)?;
                    if !follow.detach(hand, |h| world_palm(robot, base, h, &q))? {
                        return Err(Error::InvalidInput(format!(
                            "the plan detaches the object from the {hand} hand, which does not hold it"
                        )));
                    }
                    "detach"
                };
                frames.push(frame(format!("{verb} {hand}"), &q, &follow));
                moved_since_key = false;
            }
        }
    }
    if moved_since_key {
        let label = if last_motion.is_empty() {
            "end".to_string()
        } else {
            format!("end ({last_motion})")
        };
        frames.push(frame(label, &q, &follow));
    }
    Ok(frames)
}

/// Layout and camera of [`render_plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPicture {
    /// Width of one tile, pixels.
    pub tile_width: u32,
    /// Height of one tile, pixels.
    pub tile_height: u32,
    /// Tiles per row (at least 1).
    pub columns: usize,
    /// Camera azimuth about the vertical (deg; 0 = in front of the robot, positive = to its
    /// left).
    pub azimuth_deg: f64,
    /// Camera elevation (deg).
    pub elevation_deg: f64,
}

impl Default for PlanPicture {
    fn default() -> Self {
        PlanPicture {
            tile_width: 400,
            tile_height: 300,
            columns: 3,
            azimuth_deg: 35.0,
            elevation_deg: 25.0,
        }
    }
}

/// Draws the key frames of a plan ([`plan_key_frames`]) as one PNG, `out`: a grid of tiles,
/// each the robot (at the scene's robot base) at the frame's configuration with every body of
/// `scene` at its pose and `object` where the plan has carried it, labelled with the frame's
/// label. The camera looks from `picture`'s direction at the work space in front of the
/// robot's chest (from 0.2 m behind to 0.85 m in front of the base, ±0.55 m sideways, 0.55 to
/// 1.45 m up), the same in every tile. Returns the frames drawn.
pub fn render_plan(
    robot: &robots::Robot,
    scene: &scene::scene::Scene,
    object: &str,
    start: &[f64],
    steps: &[Step],
    picture: &PlanPicture,
    out: &Path,
) -> Result<Vec<PlanFrame>> {
    if picture.columns == 0 || picture.tile_width < 16 || picture.tile_height < 16 {
        return Err(Error::InvalidInput(format!(
            "plan picture: {} columns of {}x{} tiles",
            picture.columns, picture.tile_width, picture.tile_height
        )));
    }
    let base = scene.robot_base()?;
    let moved = scene.body(object)?;
    let object_pose = moved.pose()?;
    let mut bodies: Vec<(robots::Model, robots::Pose, bool)> = Vec::new();
    for b in &scene.bodies {
        if b.kind == BodyKind::RobotBase {
            continue;
        }
        let m = robots::load_object(&b.model)?;
        bodies.push((m.model, b.pose()?, b.name == object));
    }
    let frames = plan_key_frames(robot, &base, start, object, &object_pose, steps)?;

    // A fixed framing: invisible (degenerate) triangles at the corners of a box that holds
    // everything fix the renderer's fit, so that the projection is known and the same in every
    // tile; each tile is then the crop of the region of interest out of a larger rendering.
    let (az, el) = (
        picture.azimuth_deg.to_radians(),
        picture.elevation_deg.to_radians(),
    );
    if !(az.is_finite() && el.is_finite()) || el.abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(Error::InvalidInput(
            "plan picture: the elevation must be within (-90, 90) degrees".into(),
        ));
    }
    let to_cam = nalgebra::Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = nalgebra::Vector3::z().cross(&to_cam).normalize();
    let up = to_cam.cross(&right);
    let box_corners = |lo: [f64; 3], hi: [f64; 3]| -> Vec<Point3<f64>> {
        (0..8)
            .map(|i| {
                let p = Point3::new(
                    if i & 1 == 0 { lo[0] } else { hi[0] },
                    if i & 2 == 0 { lo[1] } else { hi[1] },
                    if i & 4 == 0 { lo[2] } else { hi[2] },
                );
                base * p
            })
            .collect()
    };
    let extent = |ps: &[Point3<f64>]| {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in ps {
            let (x, y) = (p.coords.dot(&right), p.coords.dot(&up));
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        (x0, x1, y0, y1)
    };
    // Everything: the robot's reach and the scene's bodies, with a margin.
    let (mut lo, mut hi) = ([-1.6, -1.6, -0.2], [1.6, 1.6, 2.2]);
    for (_, p, _) in &bodies {
        let v = base.inverse() * p.translation.vector;
        for k in 0..3 {
            lo[k] = f64::min(lo[k], v[k] - 1.0);
            hi[k] = f64::max(hi[k], v[k] + 1.0);
        }
    }
    let anchors = box_corners(lo, hi);
    let roi = box_corners([-0.2, -0.55, 0.55], [0.85, 0.55, 1.45]);
    let (ax0, ax1, ay0, ay1) = extent(&anchors);
    let (rx0, rx1, ry0, ry1) = extent(&roi);
    let (tw, th) = (picture.tile_width as f64, picture.tile_height as f64);
    let want = (tw / (rx1 - rx0)).min(th / (ry1 - ry0));
    // The renderer scales by 0.9 · min(width / x extent, height / y extent).
    let full_w = (want * (ax1 - ax0) / 0.9).ceil() as u32;
    let full_h = (want * (ay1 - ay0) / 0.9).ceil() as u32;
    if full_w > 2048 || full_h > 2048 {
        return Err(Error::InvalidInput(format!(
            "plan picture: tiles of {}x{} need a {full_w}x{full_h} rendering (at most 2048x2048)",
            picture.tile_width, picture.tile_height
        )));
    }
    let scale = 0.9 * (full_w as f64 / (ax1 - ax0)).min(full_h as f64 / (ay1 - ay0));
    let (cx, cy) = ((ax0 + ax1) / 2.0, (ay0 + ay1) / 2.0);
    let (mx, my) = ((rx0 + rx1) / 2.0, (ry0 + ry1) / 2.0);
    let crop_x = ((mx - cx) * scale + full_w as f64 / 2.0 - tw / 2.0).round();
    let crop_y = (full_h as f64 / 2.0 - (my - cy) * scale - th / 2.0).round();
    let crop_x = crop_x.clamp(0.0, (full_w - picture.tile_width) as f64) as u32;
    let crop_y = crop_y.clamp(0.0, (full_h.saturating_sub(picture.tile_height)) as f64) as u32;
    let extra: Vec<Tri> = anchors
        .iter()
        .map(|p| Tri {
            p: [*p, *p, *p],
            color: [1.0, 1.0, 1.0],
        })
        .collect();
    let view = View {
        width: full_w,
        height: full_h,
        azimuth_deg: picture.azimuth_deg,
        elevation_deg: picture.elevation_deg,
    };

    let cols = picture.columns.min(frames.len()).max(1);
    let rows = frames.len().div_ceil(cols);
    let gap = 4u32;
    let (tw, th) = (picture.tile_width, picture.tile_height);
    let width = cols as u32 * tw + (cols as u32 + 1) * gap;
    let height = rows as u32 * th + (rows as u32 + 1) * gap;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    let body_q: Vec<Vec<f64>> = bodies.iter().map(|(m, _, _)| m.zero_config()).collect();
    for (i, f) in frames.iter().enumerate() {
        let mut items: Vec<(&robots::Model, &[f64], robots::Pose)> =
            vec![(&robot.model, f.q.as_slice(), base)];
        for ((m, p, is_object), q) in bodies.iter().zip(&body_q) {
            items.push((m, q.as_slice(), if *is_object { f.object_pose } else { *p }));
        }
        let img = render_scene_with(&items, &extra, &view)?;
        let (ox, oy) = (
            gap + (i % cols) as u32 * (tw + gap),
            gap + (i / cols) as u32 * (th + gap),
        );
        for y in 0..th.min(img.height - crop_y) {
            let src = (((crop_y + y) * img.width + crop_x) * 3) as usize;
            let dst = (((oy + y) * width + ox) * 3) as usize;
            let n = (tw.min(img.width - crop_x) * 3) as usize;
            rgb[dst..dst + n].copy_from_slice(&img.rgb[src..src + n]);
        }
    }
    let labels: Vec<String> = frames
        .iter()
        .enumerate()
        .map(|(i, f)| format!("{}. {}", i + 1, f.label))
        .collect();
    draw_labels(&mut rgb, (width, height), &labels, cols, (tw, th), gap, out)?;
    robots::render::Image { width, height, rgb }.save_png(out)?;
    Ok(frames)
}

/// Writes each tile's label into its top-left corner, on a white band.
fn draw_labels(
    rgb: &mut [u8],
    size: (u32, u32),
    labels: &[String],
    cols: usize,
    tile: (u32, u32),
    gap: u32,
    out: &Path,
) -> Result<()> {
    use plotters::prelude::*;
    let fail = |reason: String| Error::Plot {
        path: out.to_path_buf(),
        reason,
    };
    crate::plot::ensure_font(out)?;
    // plotters may panic on internal errors: turn that into an error value.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<()> {
        let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
        let font = (crate::plot::FONT_FAMILY, 20).into_font().color(&BLACK);
        for (i, label) in labels.iter().enumerate() {
            let (x, y) = (
                (gap + (i % cols) as u32 * (tile.0 + gap)) as i32,
                (gap + (i / cols) as u32 * (tile.1 + gap)) as i32,
            );
            let (w, h) = root
                .estimate_text_size(label, &font)
                .map_err(|e| fail(e.to_string()))?;
            root.draw(&Rectangle::new(
                [(x, y), (x + w as i32 + 12, y + h as i32 + 10)],
                RGBColor(255, 255, 255).mix(0.85).filled(),
            ))
            .map_err(|e| fail(e.to_string()))?;
            root.draw(&Text::new(label.clone(), (x + 6, y + 5), font.clone()))
                .map_err(|e| fail(e.to_string()))?;
        }
        root.present().map_err(|e| fail(e.to_string()))
    }))
    .unwrap_or_else(|_| Err(fail("plotters panicked while drawing the labels".into())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use plan::Trajectory;

    fn motion(label: &str, joints: &[(&str, f64)]) -> Step {
        Step::new(
            label,
            Action::Move(Trajectory {
                joint_names: joints.iter().map(|(n, _)| n.to_string()).collect(),
                times: vec![0.0, 1.0],
                positions: vec![
                    vec![0.0; joints.len()],
                    joints.iter().map(|j| j.1).collect(),
                ],
            }),
        )
    }

    fn attach(hand: &str) -> Step {
        Step::of_kind(Action::Attach {
            hand: hand.into(),
            object: "mug".into(),
        })
    }

    fn detach(hand: &str) -> Step {
        Step::of_kind(Action::Detach {
            hand: hand.into(),
            object: "mug".into(),
        })
    }

    fn setup() -> (robots::Robot, robots::Pose, Vec<f64>, robots::Pose) {
        let robot = robots::load_robot("hrp2").unwrap();
        let base = robots::Pose::from_parts(
            Translation3::new(0.1, -0.2, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
        );
        let start = robot.named_pose("home").unwrap();
        let object = robots::Pose::from_parts(
            Translation3::new(0.4, -0.3, 0.75),
            UnitQuaternion::from_euler_angles(0.0, 0.0, -0.5),
        );
        (robot, base, start, object)
    }

    fn close(a: &robots::Pose, b: &robots::Pose) -> bool {
        (a.translation.vector - b.translation.vector).norm() < 1e-9
            && a.rotation.angle_to(&b.rotation) < 1e-9
    }

    fn palm(robot: &robots::Robot, base: &robots::Pose, hand: &str, q: &[f64]) -> robots::Pose {
        base * robot.palm_pose(hand, q).unwrap()
    }

    #[test]
    fn an_attached_object_follows_the_palm_and_stays_where_it_is_let_go() {
        let (robot, base, start, object) = setup();
        let steps = [
            motion("approach", &[("r_shoulder_pitch", -0.1)]),
            attach("right"),
            motion("carry", &[("r_shoulder_pitch", -0.5), ("r_elbow", -1.1)]),
            detach("right"),
            motion("retreat", &[("r_shoulder_pitch", 0.3), ("r_elbow", -0.4)]),
        ];
        let frames = plan_key_frames(&robot, &base, &start, "mug", &object, &steps).unwrap();
        let labels: Vec<&str> = frames.iter().map(|f| f.label.as_str()).collect();
        assert_eq!(
            labels,
            ["start", "attach right", "detach right", "end (retreat)"]
        );
        // Not held during the approach.
        assert!(close(&frames[1].object_pose, &object));
        let expected = palm(&robot, &base, "right", &frames[2].q)
            * palm(&robot, &base, "right", &frames[1].q).inverse()
            * object;
        assert!(close(&frames[2].object_pose, &expected));
        assert!(
            (frames[2].object_pose.translation.vector - object.translation.vector).norm() > 0.05
        );
        // Released: it stays while the arm retreats.
        assert!(close(&frames[3].object_pose, &expected));
        assert!((frames[3].q[robot.model.dof_id("r_elbow").unwrap()] + 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_handed_over_object_follows_the_first_holder_then_the_other_hand() {
        let (robot, base, start, object) = setup();
        let steps = [
            attach("right"),
            motion("carry", &[("r_shoulder_pitch", -0.5)]),
            attach("left"),
            // Both hold it: it follows the first holder (right).
            motion("together", &[("r_elbow", -0.9), ("l_elbow", -0.2)]),
            detach("right"),
            motion("place", &[("l_shoulder_pitch", -0.6), ("l_elbow", -1.0)]),
            detach("left"),
        ];
        let frames = plan_key_frames(&robot, &base, &start, "mug", &object, &steps).unwrap();
        assert_eq!(
            frames.len(),
            5,
            "start, 2 attaches, 2 detaches (no separate end)"
        );
        let right0 = palm(&robot, &base, "right", &start);
        let at_release = palm(&robot, &base, "right", &frames[3].q) * right0.inverse() * object;
        assert!(close(&frames[3].object_pose, &at_release));
        let placed = palm(&robot, &base, "left", &frames[4].q)
            * palm(&robot, &base, "left", &frames[3].q).inverse()
            * at_release;
        assert!(close(&frames[4].object_pose, &placed));
        assert!((placed.translation.vector - at_release.translation.vector).norm() > 0.05);
    }

    #[test]
    fn bad_plans_are_errors() {
        let (robot, base, start, object) = setup();
        let run = |steps: &[Step]| plan_key_frames(&robot, &base, &start, "mug", &object, steps);
        assert!(run(&[motion("x", &[("no_such_joint", 0.1)])]).is_err());
        assert!(run(&[motion("x", &[("r_elbow", f64::NAN)])]).is_err());
        assert!(run(&[detach("right")]).is_err());
        assert!(run(&[attach("third")]).is_err());
        let other = Step::of_kind(Action::Attach {
            hand: "right".into(),
            object: "cup".into(),
        });
        assert!(run(&[other]).is_err());
    }
}
