//! A serial chain of revolute joints (as a URDF describes an arm) recognised as an SRS arm:
//! its DH model of table 3.1, the directions and zero offsets of its joints, and the tool and
//! base frames that carry the rest. No document format here: a chain is origins and axes.
//!
//! The chain is read at its zero: joint k's frame is the product of the mount and the origins
//! up to k, its axis a line through that frame's origin. An SRS arm has axes 1, 2, 3 through one point (the
//! shoulder S), axis 4 meeting axis 3 (at the elbow E) at a right angle, axis 5 through E, and
//! axes 5, 6, 7 through one point (the wrist W), consecutive axes perpendicular. The DH frames
//! are then fixed by the points where the model's links run (z0 from the base to S, z2 from S
//! to E, z4 from E to W, z6 from W towards the tip) and, for the axes that carry no link (2, 4,
//! 6), by the sign that keeps the zero offset within +-pi/2; y0 lies along axis 2, so joint
//! 1's offset is 0, and joint 7's is 0 too: the tool carries the rest.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use super::angle::wrap_angle;
use super::error::{KinematicsError, finite};
use super::mounted::{JointMap, Robot};
use super::pose::Pose;
use super::readable::Readable;
use super::robot::{JointLimits, Joints, LinkLengths, Sign};

/// How far apart (m) two axes may pass and still meet, and how far from a right angle (as a
/// cosine) two axes may be: 1e-9 m is well below any machining tolerance and well above the
/// rounding of a chain of a few transforms of metre-sized numbers (1e-15 m).
pub const CHAIN_TOLERANCE: f64 = 1e-9;

/// Frames closer than this to the identity (rotation entries, and metres) are the identity:
/// what rounding leaves of a frame that is not there.
const FRAME_ROUNDING: f64 = 1e-14;

/// One revolute joint of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Its name.
    pub name: String,
    /// Its frame relative to the previous joint's moving frame (or to the root), at zero.
    pub origin: Pose,
    /// Its axis in its own frame (any length but 0).
    pub axis: Vector3<f64>,
    /// Its position limits (rad); `None` for a joint that turns without end.
    pub limits: Option<(f64, f64)>,
    /// Its largest speed (rad/s), if given.
    pub velocity: Option<f64>,
}

/// A serial chain from a root frame to a tip frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The frame the first joint is mounted on (the robot's base link) relative to the root:
    /// the model's base lies on axis 1 where this frame's origin projects.
    pub mount: Pose,
    /// The revolute joints, root first; the first one's origin is relative to `mount`.
    pub joints: Vec<ChainJoint>,
    /// The tip frame relative to the last joint's moving frame.
    pub tip: Pose,
}

/// An SRS arm recognised in a chain: everything a [`Robot`] is made of, with the joints' names
/// and speed limits.
#[derive(Debug, Clone, PartialEq)]
pub struct SrsChain {
    /// The DH model's link lengths.
    pub links: LinkLengths,
    /// The chain's joint limits (its own angles).
    pub limits: JointLimits,
    /// Its joints against the DH model's.
    pub joints: JointMap,
    /// The tip relative to the model's flange.
    pub tool: Pose,
    /// The model's base frame relative to the chain's root.
    pub base: Pose,
    /// The joints' names.
    pub names: [String; 7],
    /// The joints' speed limits, when every joint gives one.
    pub velocity_limits: Option<Joints>,
}

impl SrsChain {
    /// The robot.
    pub fn robot(&self) -> Result<Robot, KinematicsError> {
        Robot::new(self.links, self.limits, self.joints, self.tool, self.base)
    }
}

/// Why a chain is not an SRS arm swivel can model, with the joint and the numbers.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ChainError {
    /// Not 7 revolute joints.
    #[error("an SRS arm has 7 revolute joints from the root to the tip, this chain has {found}")]
    JointCount {
        /// How many it has.
        found: usize,
    },
    /// An axis that misses the point (or axis) it must pass through.
    #[error(
        "joint {joint}'s axis passes {offset:.6e} m from the {point} (at most {CHAIN_TOLERANCE:e} m)"
    )]
    AxisOffset {
        /// The joint's name.
        joint: String,
        /// What it misses: `shoulder`, `elbow`, `wrist` or `axis of joint <name>`.
        point: String,
        /// By how much (m).
        offset: f64,
    },
    /// Consecutive axes that are not at a right angle.
    #[error(
        "joint {joint}'s axis is at {angle:.9} rad to joint {previous}'s, not at a right angle"
    )]
    NotPerpendicular {
        /// The joint's name.
        joint: String,
        /// The joint before it.
        previous: String,
        /// The angle between their axes (rad).
        angle: f64,
    },
    /// A link of the model that would have no length.
    #[error(
        "{what} is {length:.6e} m long: the DH model needs every link longer than {CHAIN_TOLERANCE:e} m"
    )]
    ZeroLink {
        /// Which (`base to shoulder`, ...).
        what: &'static str,
        /// Its length (m).
        length: f64,
    },
    /// A joint axis of zero length.
    #[error("joint {joint}'s axis has no direction")]
    NoAxis {
        /// The joint's name.
        joint: String,
    },
    /// A joint whose position limits no robot takes: not finite, or the lower not below the
    /// upper (a `<limit>` with neither, read as zeros, is one).
    #[error(
        "joint {joint}'s limits [{}, {}] rad are refused: both finite, the lower below the upper",
        Readable(*.lower),
        Readable(*.upper)
    )]
    Limits {
        /// The joint's name.
        joint: String,
        /// Its lower limit (rad).
        lower: f64,
        /// Its upper limit (rad).
        upper: f64,
    },
    /// The robot the chain describes is refused (limits, offsets).
    #[error(transparent)]
    Model(#[from] KinematicsError),
}

/// The closest points of two lines (point, unit direction): on the first, on the second, and
/// their distance; `None` for parallel lines.
fn closest(
    p1: &Vector3<f64>,
    a1: &Vector3<f64>,
    p2: &Vector3<f64>,
    a2: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let b = a1.dot(a2);
    let denom = 1.0 - b * b;
    if denom < 1e-12 {
        return None;
    }
    let w = p1 - p2;
    let (d, e) = (a1.dot(&w), a2.dot(&w));
    let s = (b * e - d) / denom;
    let t = (e - b * d) / denom;
    let (q1, q2) = (p1 + a1 * s, p2 + a2 * t);
    Some((q1, q2, (q1 - q2).norm()))
}

/// Distance of point `x` from the line through `p` along unit `a`.
fn off_line(x: &Vector3<f64>, p: &Vector3<f64>, a: &Vector3<f64>) -> f64 {
    let d = x - p;
    (d - a * d.dot(a)).norm()
}

/// `Rz(q) Rx(alpha)` of table 3.1 for alpha = -pi/2, pi/2 or 0 (sign -1, 1, 0).
fn dh_step(q: f64, alpha_sign: i8) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    let rx = match alpha_sign {
        -1 => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0),
        1 => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        _ => Matrix3::identity(),
    };
    rz * rx
}

/// The twist of each DH frame (table 3.1) as a sign.
const ALPHA_SIGN: [i8; 7] = [-1, 1, -1, 1, -1, 1, 0];

/// The joint angle about z_{i-1} (columns of `r`) that turns z_i onto unit `target`, for a
/// frame of twist `alpha_sign`: z_i = R (-sin q, cos q, 0) for -pi/2, R (sin q, -cos q, 0) for
/// pi/2.
fn angle_to(r: &Matrix3<f64>, target: &Vector3<f64>, alpha_sign: i8) -> f64 {
    let v = r.transpose() * target;
    if alpha_sign < 0 {
        (-v.x).atan2(v.y)
    } else {
        v.x.atan2(-v.y)
    }
}

fn snap(p: Pose) -> Pose {
    let near = (p.rotation - Matrix3::identity()).abs().max() < FRAME_ROUNDING
        && p.position.abs().max() < FRAME_ROUNDING;
    if near { Pose::identity() } else { p }
}

/// The SRS arm of `chain`, or why it is not one.
pub fn srs_from_chain(chain: &Chain) -> Result<SrsChain, ChainError> {
    if chain.joints.len() != 7 {
        return Err(ChainError::JointCount {
            found: chain.joints.len(),
        });
    }
    let names: [String; 7] = std::array::from_fn(|k| chain.joints[k].name.clone());
    // The joints' frames, axes (unit, world) and origins at the chain's zero.
    let mut frame = chain.mount;
    let mut axes = [Vector3::zeros(); 7];
    let mut points = [Vector3::zeros(); 7];
    let finite_pose = |p: &Pose, what: &dyn Fn() -> String| {
        for &v in p.rotation.iter().chain(p.position.iter()) {
            finite(what, v)?;
        }
        Ok::<(), KinematicsError>(())
    };
    finite_pose(&chain.tip, &|| "the tip's origin".into())?;
    finite_pose(&chain.mount, &|| "the base link's origin".into())?;
    for (k, joint) in chain.joints.iter().enumerate() {
        finite_pose(&joint.origin, &|| format!("joint {}'s origin", names[k]))?;
        for &v in joint.axis.iter() {
            finite(|| format!("joint {}'s axis", names[k]), v)?;
        }
        frame = frame.compose(&joint.origin);
        let a = frame.rotation * joint.axis;
        if a.norm() == 0.0 {
            return Err(ChainError::NoAxis {
                joint: names[k].clone(),
            });
        }
        axes[k] = a.normalize();
        points[k] = frame.position;
    }
    let tip = frame.compose(&chain.tip);
    for k in 1..7 {
        let cos = axes[k].dot(&axes[k - 1]);
        if cos.abs() > CHAIN_TOLERANCE {
            return Err(ChainError::NotPerpendicular {
                joint: names[k].clone(),
                previous: names[k - 1].clone(),
                angle: cos.clamp(-1.0, 1.0).acos(),
            });
        }
    }
    let offset = |k: usize, point: String, offset: f64| ChainError::AxisOffset {
        joint: names[k].clone(),
        point,
        offset,
    };
    let meet = |k: usize, j: usize| -> Result<Vector3<f64>, ChainError> {
        let (on_j, _, gap) = closest(&points[j], &axes[j], &points[k], &axes[k])
            .expect("perpendicular axes are not parallel");
        if gap > CHAIN_TOLERANCE {
            return Err(offset(k, format!("axis of joint {}", names[j]), gap));
        }
        Ok(on_j)
    };
    let through = |k: usize, x: &Vector3<f64>, what: &str| {
        let d = off_line(x, &points[k], &axes[k]);
        if d > CHAIN_TOLERANCE {
            Err(offset(k, what.into(), d))
        } else {
            Ok(())
        }
    };
    let shoulder = meet(1, 0)?;
    through(2, &shoulder, "shoulder")?;
    let elbow = meet(3, 2)?;
    through(4, &elbow, "elbow")?;
    let wrist = meet(5, 4)?;
    through(6, &wrist, "wrist")?;
    let link = |what: &'static str, length: f64| {
        if length > CHAIN_TOLERANCE {
            Ok(length)
        } else {
            Err(ChainError::ZeroLink { what, length })
        }
    };
    // The model's base: on axis 1, below the shoulder, where the base link's origin projects.
    let origin = points[0] + axes[0] * (chain.mount.position - points[0]).dot(&axes[0]);
    let base_shoulder = link("base to shoulder", (shoulder - origin).norm())?;
    let shoulder_elbow = link("shoulder to elbow", (elbow - shoulder).norm())?;
    let elbow_wrist = link("elbow to wrist", (wrist - elbow).norm())?;
    let along7 = (tip.position - wrist).dot(&axes[6]);
    let wrist_tool = link("wrist to flange (along joint 7's axis)", along7.abs())?;
    // z0 from the base to the shoulder; y0 along joint 2's axis, so that joint 1's offset is 0
    // (z1 = y0 at q1 = 0) and the base frame carries how the chain's zero turns about axis 1.
    let z0 = (shoulder - origin) / base_shoulder;
    let y0 = axes[1];
    let r0 = Matrix3::from_columns(&[y0.cross(&z0), y0, z0]);
    let base = Pose::new(r0, origin);
    // The z axis each DH frame 1..6 must take: along a link where one runs, else the joint's
    // axis either way round.
    let link_axis: [Option<Vector3<f64>>; 6] = [
        None,
        Some((elbow - shoulder) / shoulder_elbow),
        None,
        Some((wrist - elbow) / elbow_wrist),
        None,
        Some(axes[6] * along7.signum()),
    ];
    let mut r = r0;
    let mut directions = [Sign::Positive; 7];
    let mut offsets = [0.0; 7];
    for i in 0..7 {
        directions[i] = Sign::of(r.column(2).dot(&axes[i]));
        let q = if i == 6 {
            0.0
        } else {
            match link_axis[i] {
                Some(z) => angle_to(&r, &z, ALPHA_SIGN[i]),
                None => {
                    let q = angle_to(&r, &axes[i + 1], ALPHA_SIGN[i]);
                    if q.abs() > FRAC_PI_2 {
                        wrap_angle(q + PI)
                    } else {
                        q
                    }
                }
            }
        };
        // + 0.0: an offset of -0.0 is an offset of 0.
        offsets[i] = q + 0.0;
        r *= dh_step(q, ALPHA_SIGN[i]);
    }
    let flange = Pose::new(r, wrist + axes[6] * along7);
    // Named here, where the joint's name is known; the model would say only its number.
    for j in &chain.joints {
        if let Some((lower, upper)) = j.limits {
            if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                return Err(ChainError::Limits {
                    joint: j.name.clone(),
                    lower,
                    upper,
                });
            }
        }
    }
    let limits = JointLimits {
        lower: std::array::from_fn(|k| chain.joints[k].limits.map_or(-PI, |l| l.0)),
        upper: std::array::from_fn(|k| chain.joints[k].limits.map_or(PI, |l| l.1)),
    };
    let velocities: Vec<f64> = chain.joints.iter().filter_map(|j| j.velocity).collect();
    let out = SrsChain {
        links: LinkLengths {
            base_shoulder,
            shoulder_elbow,
            elbow_wrist,
            wrist_tool,
        },
        limits,
        joints: JointMap {
            directions,
            offsets,
        },
        tool: snap(flange.inverse().compose(&tip)),
        base: snap(base),
        names,
        velocity_limits: <[f64; 7]>::try_from(velocities).ok(),
    };
    out.robot()?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::model;
    use nalgebra::Rotation3;

    /// The iiwa 7 of issue 12 as a chain: axes z, y, z, -y, z, y, z along z.
    fn iiwa7(turn: Pose) -> Chain {
        let zs = [0.15, 0.19, 0.21, 0.19, 0.19, 0.21, 0.091];
        let axes = [
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
        ];
        Chain {
            mount: turn,
            joints: (0..7)
                .map(|k| ChainJoint {
                    name: format!("A{}", k + 1),
                    origin: Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, zs[k])),
                    axis: axes[k],
                    limits: Some((-2.9, 2.9)),
                    velocity: Some(1.5),
                })
                .collect(),
            tip: Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.035)),
        }
    }

    #[test]
    fn the_iiwa_chain_is_the_iiwa_model() {
        let srs = srs_from_chain(&iiwa7(Pose::identity())).unwrap();
        let m = model("iiwa7").unwrap();
        for (a, b) in [
            (srs.links.base_shoulder, m.links.base_shoulder),
            (srs.links.shoulder_elbow, m.links.shoulder_elbow),
            (srs.links.elbow_wrist, m.links.elbow_wrist),
            (srs.links.wrist_tool, m.links.wrist_tool),
        ] {
            assert!((a - b).abs() < 1e-15, "{a} {b}");
        }
        assert_eq!(srs.joints.directions, m.directions);
        assert_eq!(srs.joints.offsets, [0.0; 7]);
        assert_eq!(srs.tool, Pose::identity());
        assert_eq!(srs.base, Pose::identity());
        assert_eq!(srs.velocity_limits, Some([1.5; 7]));
    }

    #[test]
    fn a_mounted_chain_keeps_its_mount_in_the_base_and_its_forward_kinematics() {
        // The base link turned and moved: the model's base is the mount, the rest the same.
        let mount = Pose::new(
            Rotation3::from_euler_angles(0.4, -1.0, 2.0).into_inner(),
            Vector3::new(0.3, -0.2, 1.0),
        );
        let plain = srs_from_chain(&iiwa7(Pose::identity()))
            .unwrap()
            .robot()
            .unwrap();
        let mounted = srs_from_chain(&iiwa7(mount)).unwrap().robot().unwrap();
        let q = [0.3, -0.5, 1.0, 0.8, -2.0, 1.1, 0.4];
        let (dp, dr) = mounted
            .tcp_pose(&q)
            .distance(&mount.compose(&plain.tcp_pose(&q)));
        assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
        let (dp, dr) = mounted.base().distance(&mount);
        assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
        assert!((mounted.links().base_shoulder - 0.34).abs() < 1e-12);
    }

    #[test]
    fn an_offset_axis_is_named_with_its_offset() {
        let mut chain = iiwa7(Pose::identity());
        chain.joints[2].origin.position.x = 0.0118;
        let e = srs_from_chain(&chain).unwrap_err();
        assert!(
            matches!(&e, ChainError::AxisOffset { joint, point, offset }
                if joint == "A3" && point == "shoulder" && (offset - 0.0118).abs() < 1e-12),
            "{e}"
        );
        let mut chain = iiwa7(Pose::identity());
        chain.joints.pop();
        assert_eq!(
            srs_from_chain(&chain).unwrap_err(),
            ChainError::JointCount { found: 6 }
        );
    }
}
