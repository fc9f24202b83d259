//! The arm's motion in a recording, for Foxglove's panels: the joint states of every
//! period (plots, the state panel) and, for a URDF arm, its frames (the 3D panel) and
//! its URDF.
//!
//! Channels (JSON, `message_encoding = "json"`, JSON schemas):
//! - `/joint_states` (schema `tsmc.JointState`, every period): `t` (s), `timestamp`
//!   (`{sec, nsec}`), `name`, `position` (rad or m), `velocity`, `effort` (N m or N: the
//!   torque applied over the period), as `sensor_msgs/JointState` has them;
//! - `/tf` (schema `foxglove.FrameTransforms`, a URDF arm only, at most 100 a second):
//!   each controlled joint's child link in its parent body's frame (the root link for
//!   the first), `parent_frame_id`/`child_frame_id` the URDF's link names, so the 3D
//!   panel draws the chain's frames moving and places a URDF loaded beside them;
//! - `/robot_description` (schema `tsmc.RobotDescription`, once at the start, a URDF
//!   arm only): `data`, the URDF's text, also attached to the file as `robot.urdf`.

use serde_json::{json, Value};
use tsmc_core::spatial::Joint;

/// The JSON schema of `/joint_states` (schema name `tsmc.JointState`).
pub const JOINT_STATE_SCHEMA: &str = r#"{
  "title": "tsmc.JointState",
  "description": "The arm's joints at one control period, as sensor_msgs/JointState has them",
  "type": "object",
  "properties": {
    "t": {"type": "number", "description": "the plant's time (s)"},
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "name": {"type": "array", "items": {"type": "string"}},
    "position": {"type": "array", "items": {"type": "number"}, "description": "rad (revolute) or m (prismatic)"},
    "velocity": {"type": "array", "items": {"type": "number"}},
    "effort": {"type": "array", "items": {"type": "number"}, "description": "the torque (N m) or force (N) applied over the period"}
  },
  "required": ["t", "timestamp", "name", "position", "velocity", "effort"]
}"#;

/// The JSON schema of `/tf`: Foxglove's `foxglove.FrameTransforms`.
pub const FRAME_TRANSFORMS_SCHEMA: &str = r#"{
  "title": "foxglove.FrameTransforms",
  "description": "An array of FrameTransform messages",
  "type": "object",
  "properties": {
    "transforms": {
      "type": "array",
      "items": {
        "title": "foxglove.FrameTransform",
        "type": "object",
        "properties": {
          "timestamp": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
          "parent_frame_id": {"type": "string"},
          "child_frame_id": {"type": "string"},
          "translation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
          "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}
        }
      }
    }
  }
}"#;

/// The JSON schema of `/robot_description` (schema name `tsmc.RobotDescription`).
pub const ROBOT_DESCRIPTION_SCHEMA: &str = r#"{
  "title": "tsmc.RobotDescription",
  "description": "The arm's URDF, as std_msgs/String carries robot_description",
  "type": "object",
  "properties": {"data": {"type": "string", "description": "the URDF's text"}},
  "required": ["data"]
}"#;

/// The most `/tf` messages a simulated second (the 3D panel needs no more).
pub const TF_RATE_HZ: f64 = 100.0;

/// A URDF arm's frames: what `/tf` needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// The base frame's name (the URDF's root link).
    pub root: String,
    /// Each controlled joint's child link, base out.
    pub links: Vec<String>,
    /// The controlled joints.
    pub joints: Vec<Joint<f64>>,
}

fn stamp(t: f64) -> Value {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// One `/joint_states` message.
pub fn joint_state(t: f64, names: &[String], q: &[f64], qd: &[f64], tau: &[f64]) -> Value {
    json!({
        "t": t,
        "timestamp": stamp(t),
        "name": names,
        "position": q,
        "velocity": qd,
        "effort": tau,
    })
}

impl Frames {
    /// One `/tf` message at joint positions `q` (one a controlled joint).
    pub fn transforms(&self, t: f64, q: &[f64]) -> Value {
        let mut parent = self.root.as_str();
        let mut out = Vec::with_capacity(self.joints.len());
        for ((joint, child), &qi) in self.joints.iter().zip(&self.links).zip(q) {
            let p = joint.pose(qi);
            let r = nalgebra::UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(p.rotation),
            );
            out.push(json!({
                "timestamp": stamp(t),
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": {"x": p.translation.x, "y": p.translation.y, "z": p.translation.z},
                "rotation": {"x": r.i, "y": r.j, "z": r.k, "w": r.w},
            }));
            parent = child;
        }
        json!({ "transforms": out })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use tsmc_core::spatial::{JointKind, Pose};

    /// A revolute joint about z a quarter turn: the child's frame is the joint origin
    /// rotated by `(0, 0, sin π/4, cos π/4)`; the second link hangs from the first.
    #[test]
    fn transforms_chain_the_links_with_the_joint_rotation() {
        let j = |x: f64| {
            Joint::new(
                JointKind::Revolute,
                Pose::from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]),
                Vector3::z(),
            )
            .unwrap()
        };
        let f = Frames {
            root: "base".into(),
            links: vec!["a".into(), "b".into()],
            joints: vec![j(0.0), j(0.5)],
        };
        let v = f.transforms(1.25, &[core::f64::consts::FRAC_PI_2, 0.0]);
        let t = &v["transforms"];
        assert_eq!(t[0]["parent_frame_id"], "base");
        assert_eq!(
            (
                t[1]["parent_frame_id"].as_str(),
                t[1]["child_frame_id"].as_str()
            ),
            (Some("a"), Some("b"))
        );
        let h = core::f64::consts::FRAC_1_SQRT_2;
        assert!((t[0]["rotation"]["z"].as_f64().unwrap() - h).abs() < 1e-15);
        assert!((t[0]["rotation"]["w"].as_f64().unwrap() - h).abs() < 1e-15);
        assert_eq!(t[1]["translation"]["x"], 0.5);
        assert_eq!(t[0]["timestamp"], json!({"sec": 1, "nsec": 250_000_000}));
    }
}
