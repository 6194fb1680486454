//! The path of the TCP, parameter s in [0, 1]: a straight line (position linear from start to
//! goal, orientation along the shortest rotation, slerp) or any [`Curve`] (arcs, blended
//! chains); and the flange pose that puts the TCP there. With a tool that is not a pure
//! rotation, the flange's own path is not the TCP's.

use std::sync::Arc;

use nalgebra::{Rotation3, Unit, UnitQuaternion, Vector3};

use super::curve::Curve;
use crate::kinematics::Pose;

/// The path of the TCP between two poses: a straight line, or a curve.
#[derive(Debug, Clone)]
pub struct LinePath {
    start: Pose,
    goal: Pose,
    /// The flange relative to the TCP: the inverse of the tool.
    untool: Pose,
    /// Axis of the rotation from the start to the goal orientation (in the start frame).
    axis: Unit<Vector3<f64>>,
    /// Its angle, in [0, pi]: the shortest arc.
    angle: f64,
    /// How far along the line (in its own s) this path ends: 1 for the whole line, less for
    /// its start up to there (see [`LinePath::until`]).
    reach: f64,
    /// The curve the TCP follows instead of the line, if any.
    curve: Option<Arc<Curve>>,
}

impl LinePath {
    /// The line of the flange from `start` to `goal` (no tool).
    pub fn new(start: Pose, goal: Pose) -> Self {
        LinePath::with_tool(start, goal, &Pose::identity())
    }

    /// The line of the TCP from `start` to `goal`, `tool` the TCP relative to the flange.
    pub fn with_tool(start: Pose, goal: Pose, tool: &Pose) -> Self {
        let relative = start.rotation.transpose() * goal.rotation;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(relative));
        let (axis, angle) = q.axis_angle().unwrap_or((Vector3::z_axis(), 0.0));
        LinePath {
            start,
            goal,
            untool: tool.inverse(),
            axis,
            angle,
            reach: 1.0,
            curve: None,
        }
    }

    /// The path of the TCP along `curve`, `tool` the TCP relative to the flange.
    pub fn along(curve: Arc<Curve>, tool: &Pose) -> Self {
        LinePath {
            curve: Some(curve.clone()),
            ..LinePath::with_tool(*curve.start(), *curve.goal(), tool)
        }
    }

    /// The same line from its start up to `reach` (its s, in (0, 1]), as a path of its own:
    /// s = 1 of the result is s = `reach` of this line.
    pub fn until(self, reach: f64) -> Self {
        LinePath {
            reach: self.reach * reach,
            ..self
        }
    }

    /// The flange pose that puts the TCP at s on the line (without a tool, s = 0 and s = 1
    /// give the start and goal exactly).
    pub fn pose(&self, s: f64) -> Pose {
        let tcp = self.tcp(s);
        if self.untool == Pose::identity() {
            tcp
        } else {
            tcp.compose(&self.untool)
        }
    }

    /// The TCP pose at s (s = 0 and s = 1 give the start and goal exactly).
    pub fn tcp(&self, s: f64) -> Pose {
        if s <= 0.0 {
            return self.start;
        }
        let s = if self.reach < 1.0 {
            s.min(1.0) * self.reach
        } else {
            s
        };
        if s >= 1.0 {
            return self.goal;
        }
        if let Some(curve) = &self.curve {
            return curve.tcp(s);
        }
        let position = self.start.position + (self.goal.position - self.start.position) * s;
        let rotation = self.start.rotation
            * Rotation3::from_axis_angle(&self.axis, self.angle * s).into_inner();
        Pose::new(rotation, position)
    }

    /// Length of the TCP's position path (m).
    pub fn length(&self) -> f64 {
        if let Some(curve) = &self.curve {
            // A partial plan's part of a curve: its length is not proportional to s through
            // a blend, to a few per cent.
            return curve.length() * self.reach;
        }
        (self.goal.position - self.start.position).norm() * self.reach
    }

    /// Angle of the orientation change (rad).
    pub fn rotation_angle(&self) -> f64 {
        if let Some(curve) = &self.curve {
            return curve.rotation_angle() * self.reach;
        }
        self.angle * self.reach
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation_angle;
    use nalgebra::Matrix3;

    #[test]
    fn ends_are_exact_and_middle_is_halfway() {
        let a = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), 1.0).into_inner();
        let b = Pose::new(r, Vector3::new(-0.2, -0.6, 0.3));
        let line = LinePath::new(a, b);
        assert_eq!(line.pose(0.0), a);
        assert_eq!(line.pose(1.0), b);
        let m = line.pose(0.5);
        assert!((m.position - Vector3::new(0.0, -0.6, 0.3)).norm() < 1e-15);
        assert!((rotation_angle(&m.rotation) - 0.5).abs() < 1e-12);
        assert!((line.length() - 0.4).abs() < 1e-15);
        assert!((line.rotation_angle() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_part_of_the_line_is_the_line_up_to_its_reach() {
        let a = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), 1.0).into_inner();
        let b = Pose::new(r, Vector3::new(-0.2, -0.6, 0.3));
        let line = LinePath::new(a, b);
        let part = line.clone().until(0.4);
        for k in 0..=8 {
            let s = k as f64 / 8.0;
            let (dp, dr) = part.pose(s).distance(&line.pose(0.4 * s));
            assert!(dp < 1e-15 && dr < 1e-15, "{s}: {dp} {dr}");
        }
        assert_eq!(part.pose(0.0), a);
        assert!((part.length() - 0.16).abs() < 1e-15);
        assert!((part.rotation_angle() - 0.4).abs() < 1e-12);
    }

    #[test]
    fn takes_the_shortest_arc() {
        let a = Pose::new(Matrix3::identity(), Vector3::zeros());
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 5.0).into_inner();
        let line = LinePath::new(a, Pose::new(r, Vector3::zeros()));
        assert!((line.rotation_angle() - (2.0 * std::f64::consts::PI - 5.0)).abs() < 1e-12);
        // Half a turn is still well defined.
        let half =
            Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI).into_inner();
        let line = LinePath::new(a, Pose::new(half, Vector3::zeros()));
        let end = line.pose(1.0 - 1e-12);
        assert!((end.rotation - half).abs().max() < 1e-9);
    }

    #[test]
    fn with_a_tool_the_tcp_moves_on_the_line_and_the_flange_carries_it() {
        let tool = Pose::new(
            Rotation3::from_axis_angle(&Vector3::y_axis(), 0.4).into_inner(),
            Vector3::new(0.05, 0.0, 0.2),
        );
        let a = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), 1.2).into_inner();
        let b = Pose::new(r, Vector3::new(-0.2, -0.6, 0.3));
        let line = LinePath::with_tool(a, b, &tool);
        let mut flange_off: f64 = 0.0;
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let tcp = line.tcp(s);
            // The TCP on the segment, the flange one tool away from it.
            assert!((tcp.position - (a.position + (b.position - a.position) * s)).norm() < 1e-15);
            let (dp, dr) = line.pose(s).compose(&tool).distance(&tcp);
            assert!(dp < 1e-15 && dr < 1e-15);
            let f = line.pose(s).position;
            let (fa, fb) = (line.pose(0.0).position, line.pose(1.0).position);
            let u = (fb - fa).normalize();
            flange_off = flange_off.max(((f - fa) - u * (f - fa).dot(&u)).norm());
        }
        assert!(flange_off > 1e-2, "{flange_off}");
        assert_eq!(LinePath::new(a, b).pose(0.3), LinePath::new(a, b).tcp(0.3));
    }
}
