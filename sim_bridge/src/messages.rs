//! The library's frames and robot states as LCM messages (the process side; the library
//! knows no messages).

use lcmtypes::grasp::{Body, MocapScene, Pose as PoseMsg, RobotState};
use robots::Pose;
use scene::BodyKind;
use sim_bridge::mocap::{Frame, RobotStateInput};

/// The `KIND_*` constant of `grasp.body_t` for a kind of body.
pub fn kind_code(kind: BodyKind) -> i8 {
    match kind {
        BodyKind::RobotBase => Body::KIND_ROBOT_BASE,
        BodyKind::TargetObject => Body::KIND_TARGET_OBJECT,
        BodyKind::Obstacle => Body::KIND_OBSTACLE,
        BodyKind::Table => Body::KIND_TABLE,
        BodyKind::Container => Body::KIND_CONTAINER,
    }
}

/// A pose as `grasp.pose_t` (quaternion w, x, y, z).
pub fn pose_message(pose: &Pose) -> PoseMsg {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    PoseMsg {
        position: [t.x, t.y, t.z],
        orientation: [q.w, q.i, q.j, q.k],
    }
}

/// A frame as `grasp.mocap_scene_t`, stamped `utime`.
pub fn scene_message(frame: &Frame, utime: i64) -> MocapScene {
    let bodies: Vec<Body> = frame
        .bodies
        .iter()
        .map(|b| Body {
            name: b.name.clone(),
            kind: kind_code(b.kind),
            pose: pose_message(&b.pose),
            model: b.model.clone(),
        })
        .collect();
    MocapScene {
        utime,
        seq: i64::try_from(frame.seq).unwrap_or(i64::MAX),
        num_bodies: i32::try_from(bodies.len()).unwrap_or(i32::MAX),
        bodies,
        ..Default::default()
    }
}

/// What the world needs of a `grasp.robot_state_t` (the base pose is not used: the robot
/// stands where the scenario's robot base is).
pub fn state_input(msg: &RobotState) -> RobotStateInput {
    RobotStateInput {
        robot: msg.robot.clone(),
        joint_names: msg.joint_names.clone(),
        positions: msg.positions.clone(),
        hand_names: msg.hand_names.clone(),
        held_objects: msg.held_objects.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcm::Message;
    use nalgebra::{UnitQuaternion, Vector3};
    use sim_bridge::mocap::FrameBody;

    #[test]
    fn frames_become_messages_that_encode() {
        let pose = Pose::from_parts(
            nalgebra::Translation3::new(0.1, -0.2, 0.7),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5),
        );
        let frame = Frame {
            seq: 12,
            bodies: vec![
                FrameBody {
                    name: "object1".into(),
                    kind: BodyKind::TargetObject,
                    model: "object1".into(),
                    pose,
                },
                FrameBody {
                    name: "can".into(),
                    kind: BodyKind::Container,
                    model: "trash_can".into(),
                    pose: Pose::identity(),
                },
            ],
        };
        let m = scene_message(&frame, 99);
        assert_eq!((m.utime, m.seq, m.num_bodies), (99, 12, 2));
        assert_eq!(m.bodies[0].kind, Body::KIND_TARGET_OBJECT);
        assert_eq!(m.bodies[1].kind, Body::KIND_CONTAINER);
        assert_eq!(m.bodies[1].model, "trash_can");
        let o = m.bodies[0].pose.orientation;
        assert!((o[0] - 0.25f64.cos()).abs() < 1e-12 && (o[3] - 0.25f64.sin()).abs() < 1e-12);
        assert_eq!(m.bodies[0].pose.position, [0.1, -0.2, 0.7]);
        let bytes = m.encode().unwrap();
        assert_eq!(MocapScene::decode(&bytes).unwrap(), m);
        for (k, c) in [
            (BodyKind::RobotBase, 0),
            (BodyKind::TargetObject, 1),
            (BodyKind::Obstacle, 2),
            (BodyKind::Table, 3),
            (BodyKind::Container, 4),
        ] {
            assert_eq!(kind_code(k), c);
        }
    }

    #[test]
    fn robot_states_keep_their_names_and_values() {
        let msg = RobotState {
            robot: "hrp2".into(),
            num_joints: 1,
            joint_names: vec!["r_elbow".into()],
            positions: vec![-0.5],
            velocities: vec![0.0],
            num_hands: 1,
            hand_names: vec!["right_hand".into()],
            held_objects: vec!["object1".into()],
            ..Default::default()
        };
        let s = state_input(&msg);
        assert_eq!(s.joint_names, vec!["r_elbow"]);
        assert_eq!(s.positions, vec![-0.5]);
        assert_eq!(s.hand_names, vec!["right_hand"]);
        assert_eq!(s.held_objects, vec!["object1"]);
    }
}
