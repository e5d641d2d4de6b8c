use grasp::grasp_policy::{run, GraspParams, PolicyParams};
use nalgebra::{Point3, Vector3};
fn main() {
    let robot = robots::load_robot("hrp2").unwrap();
    let obj = robots::load_object("object1").unwrap();
    let q0 = robot.model.zero_config();
    let fd = robot.model.dof_id("r_hand_joint").unwrap();
    for roll in [0.0f64, 90.0] {
        let g = GraspParams {
            target: Point3::new(0.0, 0.0, 0.04),
            approach: -Vector3::z(),
            roll: roll.to_radians(),
            preshape: 0,
        };
        let r = run(
            &robot,
            "right",
            &q0,
            &obj.shape,
            &g,
            &PolicyParams::default(),
        )
        .unwrap()
        .unwrap();
        println!(
            "roll {roll}: backoff {:.4} finger {:.3} palm {:?}",
            r.backoff, r.q[fd], r.palm.translation.vector
        );
        for c in &r.contacts {
            println!(
                "   {} p {:?} n {:?} d {:.4}",
                robot.model.links[c.link].name,
                c.contact.point2,
                c.contact.normal2,
                c.contact.distance
            );
        }
        let poses = robot.floating_hand_poses("right", &r.q, &r.palm).unwrap();
        let f = robot.model.link_id("r_finger").unwrap();
        println!("   finger link at {:?}", poses[f].translation.vector);
    }
}
