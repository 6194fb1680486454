//! The robot model: link lengths, joint limits, joint vectors and the 8 global configurations.

use std::f64::consts::PI;
use std::fmt;

use super::error::{KinematicsError, finite};

/// Seven joint angles in radians, joint 1 first.
pub type Joints = [f64; 7];

/// Index of joint 1 in a [`Joints`] array (and so on up to `J7`).
pub const J1: usize = 0;
/// Index of joint 2 (shoulder sign).
pub const J2: usize = 1;
/// Index of joint 3.
pub const J3: usize = 2;
/// Index of joint 4 (the elbow).
pub const J4: usize = 3;
/// Index of joint 5.
pub const J5: usize = 4;
/// Index of joint 6 (wrist sign).
pub const J6: usize = 5;
/// Index of joint 7.
pub const J7: usize = 6;

/// Slack when testing a joint against its limits (rad): the closed forms carry a few ulps of
/// rounding, and an angle computed to sit exactly on a limit must count as inside it.
pub const LIMIT_TOLERANCE: f64 = 1e-12;

/// The sign of one of q2, q4, q6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sign {
    /// +1 (a joint angle of exactly 0 counts as positive).
    Positive,
    /// -1.
    Negative,
}

impl Sign {
    /// The sign of `x`, with 0 counting as positive.
    pub fn of(x: f64) -> Sign {
        if x < 0.0 {
            Sign::Negative
        } else {
            Sign::Positive
        }
    }

    /// +1.0 or -1.0.
    pub fn value(self) -> f64 {
        match self {
            Sign::Positive => 1.0,
            Sign::Negative => -1.0,
        }
    }
}

/// A global configuration: the signs of q2 (shoulder), q4 (elbow) and q6 (wrist).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Configuration {
    /// Sign of q2.
    pub shoulder: Sign,
    /// Sign of q4.
    pub elbow: Sign,
    /// Sign of q6.
    pub wrist: Sign,
}

impl Configuration {
    /// The thesis' configuration (+, +, +).
    pub const PPP: Configuration =
        Configuration::new(Sign::Positive, Sign::Positive, Sign::Positive);

    /// All 8 configurations in the order +++, ++-, +-+, +--, -++, -+-, --+, ---
    /// (shoulder, elbow, wrist; the wrist sign varies fastest).
    pub const ALL: [Configuration; 8] = {
        use Sign::{Negative as N, Positive as P};
        [
            Configuration::new(P, P, P),
            Configuration::new(P, P, N),
            Configuration::new(P, N, P),
            Configuration::new(P, N, N),
            Configuration::new(N, P, P),
            Configuration::new(N, P, N),
            Configuration::new(N, N, P),
            Configuration::new(N, N, N),
        ]
    };

    /// A configuration from its three signs.
    pub const fn new(shoulder: Sign, elbow: Sign, wrist: Sign) -> Self {
        Configuration {
            shoulder,
            elbow,
            wrist,
        }
    }

    /// The configuration a joint vector is in.
    pub fn of(q: &Joints) -> Self {
        Configuration::new(Sign::of(q[J2]), Sign::of(q[J4]), Sign::of(q[J6]))
    }

    /// Position of this configuration in [`Configuration::ALL`].
    pub fn index(self) -> usize {
        let bit = |s: Sign| usize::from(s == Sign::Negative);
        4 * bit(self.shoulder) + 2 * bit(self.elbow) + bit(self.wrist)
    }
}

impl fmt::Display for Configuration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = |s: Sign| if s == Sign::Positive { '+' } else { '-' };
        write!(f, "{}{}{}", c(self.shoulder), c(self.elbow), c(self.wrist))
    }
}

/// The four link lengths of an SRS arm with the DH structure of the thesis' table 3.1 (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkLengths {
    /// d1: base to shoulder.
    pub base_shoulder: f64,
    /// d3: shoulder to elbow.
    pub shoulder_elbow: f64,
    /// d5: elbow to wrist.
    pub elbow_wrist: f64,
    /// d7: wrist to flange.
    pub wrist_tool: f64,
}

impl LinkLengths {
    /// The Schunk LWA (table 3.1).
    pub const LWA: LinkLengths = LinkLengths {
        base_shoulder: 0.3,
        shoulder_elbow: 0.328,
        elbow_wrist: 0.323,
        wrist_tool: 0.0824,
    };
}

/// Lower and upper limits of the seven joints (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower limits.
    pub lower: Joints,
    /// Upper limits.
    pub upper: Joints,
}

const fn deg(d: f64) -> f64 {
    d * PI / 180.0
}

impl JointLimits {
    /// Table 5.1: the LWA's limits.
    pub const TABLE_5_1: JointLimits = JointLimits {
        lower: [
            deg(-180.0),
            deg(-123.0),
            deg(-180.0),
            deg(-125.0),
            deg(-180.0),
            deg(-170.0),
            deg(-170.0),
        ],
        upper: [
            deg(180.0),
            deg(123.0),
            deg(180.0),
            deg(125.0),
            deg(180.0),
            deg(170.0),
            deg(170.0),
        ],
    };

    /// Table 5.2: the stricter limits of the thesis' section 5.4 example.
    pub const TABLE_5_2: JointLimits = JointLimits {
        lower: [
            deg(-150.0),
            deg(-100.0),
            deg(-120.0),
            deg(-125.0),
            deg(-150.0),
            deg(50.0),
            deg(-130.0),
        ],
        upper: [
            deg(150.0),
            deg(100.0),
            deg(120.0),
            deg(125.0),
            deg(150.0),
            deg(100.0),
            deg(130.0),
        ],
    };

    /// Whether joint `j` (0-based) can take every angle, i.e. its limits cover [-pi, pi].
    pub fn is_unbounded(&self, j: usize) -> bool {
        self.lower[j] <= -PI && self.upper[j] >= PI
    }

    /// Whether `value` lies within joint `j`'s limits, with [`LIMIT_TOLERANCE`].
    pub fn contains(&self, j: usize, value: f64) -> bool {
        value >= self.lower[j] - LIMIT_TOLERANCE && value <= self.upper[j] + LIMIT_TOLERANCE
    }

    /// Signed distance of joint `j` at `value` to its nearer limit (rad; negative outside).
    pub fn margin(&self, j: usize, value: f64) -> f64 {
        (value - self.lower[j]).min(self.upper[j] - value)
    }

    /// The smallest margin over all joints of `q`.
    pub fn min_margin(&self, q: &Joints) -> f64 {
        (0..7)
            .map(|j| self.margin(j, q[j]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Every joint of `q` that is outside its limits.
    pub fn violations(&self, q: &Joints) -> Vec<LimitViolation> {
        (0..7)
            .filter(|&j| !self.contains(j, q[j]))
            .map(|j| LimitViolation {
                joint: j + 1,
                value: q[j],
                lower: self.lower[j],
                upper: self.upper[j],
            })
            .collect()
    }
}

/// One joint outside its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    /// Joint number, 1..=7.
    pub joint: usize,
    /// Its angle (rad).
    pub value: f64,
    /// Its lower limit (rad).
    pub lower: f64,
    /// Its upper limit (rad).
    pub upper: f64,
}

/// A 7-axis SRS arm: fixed DH structure (table 3.1), its link lengths and joint limits.
/// Immutable and `Send + Sync`; every computation is a pure function of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SrsRobot {
    links: LinkLengths,
    limits: JointLimits,
}

impl SrsRobot {
    /// The Schunk LWA with the limits of table 5.1.
    pub const LWA: SrsRobot = SrsRobot {
        links: LinkLengths::LWA,
        limits: JointLimits::TABLE_5_1,
    };

    /// The LWA with the stricter limits of table 5.2 (the thesis' section 5.4 example).
    pub const LWA_TABLE_5_2: SrsRobot = SrsRobot {
        links: LinkLengths::LWA,
        limits: JointLimits::TABLE_5_2,
    };

    /// A robot from its link lengths and joint limits, validated: lengths finite and > 0,
    /// limits finite, within [-2 pi, 2 pi], lower < upper.
    pub fn new(links: LinkLengths, limits: JointLimits) -> Result<Self, KinematicsError> {
        for (name, value) in [
            ("base_shoulder", links.base_shoulder),
            ("shoulder_elbow", links.shoulder_elbow),
            ("elbow_wrist", links.elbow_wrist),
            ("wrist_tool", links.wrist_tool),
        ] {
            finite(|| format!("link length {name}"), value)?;
            if value <= 0.0 {
                return Err(KinematicsError::NonPositiveLength { name, value });
            }
        }
        for j in 0..7 {
            let (lower, upper) = (limits.lower[j], limits.upper[j]);
            finite(|| format!("lower limit of joint {}", j + 1), lower)?;
            finite(|| format!("upper limit of joint {}", j + 1), upper)?;
            for (bound, value) in [("lower", lower), ("upper", upper)] {
                if value.abs() > 2.0 * PI {
                    return Err(KinematicsError::LimitOutOfRange {
                        joint: j + 1,
                        bound,
                        value,
                    });
                }
            }
            if lower >= upper {
                return Err(KinematicsError::InvertedLimits {
                    joint: j + 1,
                    lower,
                    upper,
                });
            }
        }
        Ok(SrsRobot { links, limits })
    }

    /// The link lengths.
    pub fn links(&self) -> &LinkLengths {
        &self.links
    }

    /// The joint limits.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Largest distance from the shoulder to the wrist point: the stretched arm.
    pub fn wrist_reach(&self) -> f64 {
        self.links.shoulder_elbow + self.links.elbow_wrist
    }

    /// Smallest distance from the shoulder to the wrist point: the folded arm.
    pub fn wrist_inner_reach(&self) -> f64 {
        (self.links.shoulder_elbow - self.links.elbow_wrist).abs()
    }

    /// Largest distance from the shoulder to the flange.
    pub fn reach(&self) -> f64 {
        self.wrist_reach() + self.links.wrist_tool
    }
}

impl Default for SrsRobot {
    fn default() -> Self {
        SrsRobot::LWA
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configuration_order_and_index_agree() {
        for (i, c) in Configuration::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
        }
        assert_eq!(Configuration::ALL[1].to_string(), "++-");
        assert_eq!(Configuration::ALL[4].to_string(), "-++");
    }

    #[test]
    fn zero_counts_as_positive() {
        let c = Configuration::of(&[0.0; 7]);
        assert_eq!(c, Configuration::PPP);
    }

    #[test]
    fn robot_rejects_bad_models() {
        let mut links = LinkLengths::LWA;
        links.elbow_wrist = 0.0;
        assert!(matches!(
            SrsRobot::new(links, JointLimits::TABLE_5_1),
            Err(KinematicsError::NonPositiveLength {
                name: "elbow_wrist",
                ..
            })
        ));
        let mut limits = JointLimits::TABLE_5_1;
        limits.lower[3] = limits.upper[3];
        assert!(matches!(
            SrsRobot::new(LinkLengths::LWA, limits),
            Err(KinematicsError::InvertedLimits { joint: 4, .. })
        ));
        let mut limits = JointLimits::TABLE_5_1;
        limits.upper[0] = f64::NAN;
        assert!(matches!(
            SrsRobot::new(LinkLengths::LWA, limits),
            Err(KinematicsError::NotFinite { .. })
        ));
        assert_eq!(
            SrsRobot::new(LinkLengths::LWA, JointLimits::TABLE_5_1),
            Ok(SrsRobot::LWA)
        );
    }
}
