//! What the 8 configurations of one pose share, and the feasible sets of all 8 built from it.
//!
//! Flipping the shoulder turns q1 and q3 by pi and negates q2; flipping the wrist does the same
//! to q5, q6, q7 (`Rz(pi) Ry(-q) Rz(pi) = Ry(q)`); the other elbow reverses joint 4's axis,
//! R0_3 diag(-1, 1, -1), which keeps q1 and q2 and turns q3 by pi. In the closed forms of
//! section 4.3 a turn by pi negates a tan joint's numerator and denominator, and a negation flips
//! a cos joint's sign, both exactly in floating point: every joint of every configuration is
//! one of seven forms of the (+, +, +) configuration (q1, q2, q3) or of its elbow branch's
//! (+, elbow, +) (q4 to q7), as it is or turned ([`source`]). The roots that bound a joint's own
//! set are the same for both (a form and its negation vanish together), so each is computed
//! once per pose (q1 to q3) or per branch (q4 to q7), not once per configuration.

use super::feasible::{Analysis, FeasibleSet, JointArcs, JointFeasibility, turned, whole_or_none};
use super::intervals::IntervalSet;
use super::inverse::{ArmAngleIk, JointForm};
use super::robot::{Configuration, J4, JointLimits, Sign};

/// Joints 1 to 3 (0-based 0..3): their forms are those of the (+, +, +) configuration.
const SHOULDER: usize = 3;

/// Where joint `j` (0-based) of `configuration` comes from: the forms of the branch
/// (+, elbow, +) of this elbow sign, and whether it is that form turned (see [`turned`]).
pub(crate) fn source(configuration: Configuration, j: usize) -> (Sign, bool) {
    let Configuration {
        shoulder,
        elbow,
        wrist,
    } = configuration;
    let negative = |s: Sign| s == Sign::Negative;
    match j {
        0 | 1 => (Sign::Positive, negative(shoulder)),
        2 => (Sign::Positive, negative(shoulder) != negative(elbow)),
        J4 => (elbow, false),
        _ => (elbow, negative(wrist)),
    }
}

/// The forms of the (+, `elbow`, +) configuration.
fn branch_forms(ik: &ArmAngleIk, elbow: Sign) -> [JointForm; 7] {
    ik.joint_forms(Configuration::new(Sign::Positive, elbow, Sign::Positive))
}

/// A joint's own sets for its form as it is and turned, written into `out`.
fn set_pair(form: &JointForm, j: usize, limits: &JointLimits, out: &mut [IntervalSet; 2]) {
    if limits.is_unbounded(j) {
        out[0] = IntervalSet::full();
        out[1] = IntervalSet::full();
    } else if let JointForm::Constant(v) = form {
        out[0] = whole_or_none(limits.contains(j, *v));
        out[1] = whole_or_none(limits.contains(j, turned(form, *v)));
    } else {
        let arcs = JointArcs::new(form, j, limits);
        out[0] = arcs.set(form, j, limits, false);
        out[1] = arcs.set(form, j, limits, true);
    }
}

/// Each joint's own sets at one pose, [as is, turned], for the elbow branches asked for.
pub(crate) struct JointSets {
    /// Per elbow branch (+, -) and joint; joints 1 to 3 only in the + branch (both share them).
    /// Built in place: the sets are small but many, and moving arrays of them cost more than
    /// building them.
    sets: [[[IntervalSet; 2]; 7]; 2],
}

impl JointSets {
    /// The sets of every configuration whose elbow is in `elbows`.
    pub(crate) fn new(ik: &ArmAngleIk, limits: &JointLimits, elbows: &[Sign]) -> Self {
        let mut out = JointSets {
            sets: Default::default(),
        };
        let mut built = [false; 2];
        for &elbow in elbows {
            let b = usize::from(elbow == Sign::Negative);
            if built[b] {
                continue;
            }
            if !built[0] && !built[1] {
                let up = branch_forms(ik, Sign::Positive);
                for (j, form) in up.iter().enumerate().take(SHOULDER) {
                    set_pair(form, j, limits, &mut out.sets[0][j]);
                }
            }
            built[b] = true;
            let forms = branch_forms(ik, elbow);
            for (j, form) in forms.iter().enumerate().skip(SHOULDER) {
                set_pair(form, j, limits, &mut out.sets[b][j]);
            }
        }
        out
    }

    /// The feasible set of `configuration` (of an elbow branch this was built for).
    pub(crate) fn intervals(&self, configuration: Configuration) -> IntervalSet {
        let own = |j: usize| {
            let (from, turn) = source(configuration, j);
            let b = if j < SHOULDER {
                0
            } else {
                usize::from(from == Sign::Negative)
            };
            &self.sets[b][j][usize::from(turn)]
        };
        // Joint 4 first: it empties a configuration at once or never.
        let mut intervals = own(J4).clone();
        if intervals.is_empty() {
            return intervals;
        }
        for j in (0..7).filter(|&j| j != J4) {
            let own = own(j);
            if !own.is_full() {
                intervals = intervals.intersect(own);
                if intervals.is_empty() {
                    break;
                }
            }
        }
        intervals
    }
}

/// The feasible intervals of all 8 configurations, in the order of [`Configuration::ALL`]:
/// the sets of [`super::feasible_intervals`] for each, with each joint's roots computed once per
/// pose or elbow branch instead of once per configuration.
pub fn feasible_intervals_all(ik: &ArmAngleIk, limits: &JointLimits) -> [IntervalSet; 8] {
    let sets = JointSets::new(ik, limits, &[Sign::Positive, Sign::Negative]);
    let of = |i: usize| sets.intervals(Configuration::ALL[i]);
    // Array literals rather than `map` or `from_fn`, here and below: these build their elements
    // in place, where the others copied them (a third of the time, measured).
    [of(0), of(1), of(2), of(3), of(4), of(5), of(6), of(7)]
}

/// The feasible sets of all 8 configurations with their per-joint analyses, in the order of
/// [`Configuration::ALL`]: those of [`super::feasible_set`] for each, each joint analysed once
/// per pose or elbow branch.
pub fn feasible_sets_all(ik: &ArmAngleIk, limits: &JointLimits) -> [FeasibleSet; 8] {
    let forms = [Sign::Positive, Sign::Negative].map(|e| branch_forms(ik, e));
    // Each source joint's analysis as it is and turned (joint 4 is never turned), once.
    let pair = |b: usize, j: usize| {
        let (form, a) = (&forms[b][j], Analysis::new(&forms[b][j], j, limits));
        let turned = (j != J4).then(|| a.feasibility(form, j, limits, true));
        (a.feasibility(form, j, limits, false), turned)
    };
    let (up, down) = (|j| pair(0, j), |j| pair(1, j));
    // Joints 1 to 3 of the - branch are those of the + branch (see `source`).
    let analyses = (
        [up(0), up(1), up(2), up(3), up(4), up(5), up(6)],
        [down(3), down(4), down(5), down(6)],
    );
    // The analysis each joint of configuration `i` takes, as it is or turned.
    let joint = |i: usize, j: usize| -> &JointFeasibility {
        let (from, turn) = source(Configuration::ALL[i], j);
        let (as_is, turned) = if from == Sign::Positive || j < SHOULDER {
            &analyses.0[j]
        } else {
            &analyses.1[j - SHOULDER]
        };
        match (turn, turned) {
            (true, Some(t)) => t,
            _ => as_is,
        }
    };
    let intervals = |i: usize| {
        let mut set = IntervalSet::full();
        for j in 0..7 {
            let own = &joint(i, j).intervals;
            if !own.is_full() {
                set = set.intersect(own);
            }
        }
        set
    };
    // Each set one expression inside the array literal (see `feasible_intervals_all`), its
    // intervals from the analyses before they are cloned: a set built first and moved in, as
    // a constructor or a closure returns it, was copied (a kilobyte each) once more.
    macro_rules! set {
        ($i:expr) => {
            FeasibleSet {
                configuration: Configuration::ALL[$i],
                intervals: intervals($i),
                joints: [
                    joint($i, 0).clone(),
                    joint($i, 1).clone(),
                    joint($i, 2).clone(),
                    joint($i, 3).clone(),
                    joint($i, 4).clone(),
                    joint($i, 5).clone(),
                    joint($i, 6).clone(),
                ],
            }
        };
    }
    [
        set!(0),
        set!(1),
        set!(2),
        set!(3),
        set!(4),
        set!(5),
        set!(6),
        set!(7),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::feasible::{feasible_intervals, feasible_set};
    use crate::kinematics::intervals::TrigForm;
    use crate::kinematics::{Pose, SrsRobot, flange_pose};
    use nalgebra::{Matrix3, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn negated(f: &TrigForm) -> TrigForm {
        TrigForm::new(-f.a, -f.b, -f.c)
    }

    /// The form `source` names, turned where it says: what [`ArmAngleIk::joint_forms`] gives
    /// the configuration, bit for bit.
    fn from_source(ik: &ArmAngleIk, c: Configuration, j: usize) -> JointForm {
        let (from, turn) = source(c, j);
        let form = branch_forms(ik, from)[j];
        if !turn {
            return form;
        }
        match form {
            JointForm::Tan { num, den } => JointForm::Tan {
                num: negated(&num),
                den: negated(&den),
            },
            JointForm::Cos { cos, sign } => JointForm::Cos {
                cos,
                sign: if sign == Sign::Positive {
                    Sign::Negative
                } else {
                    Sign::Positive
                },
            },
            JointForm::Constant(v) => JointForm::Constant(turned(&form, v)),
        }
    }

    fn poses() -> Vec<Pose> {
        let robot = SrsRobot::LWA;
        let limits = *robot.limits();
        let mut rng = ChaCha8Rng::seed_from_u64(24);
        let mut poses: Vec<Pose> = (0..200)
            .map(|_| {
                let q: [f64; 7] =
                    std::array::from_fn(|j| rng.random_range(limits.lower[j]..limits.upper[j]));
                flange_pose(&robot, &q)
            })
            .collect();
        // A shoulder singular at every arm angle (the wrist point on the base axis), where q1
        // is the constant 0 or pi, and a stretched arm.
        poses.push(Pose::new(
            Matrix3::identity(),
            Vector3::new(0.0, 0.0, 0.8824),
        ));
        poses.push(flange_pose(&robot, &[0.3, 0.4, 0.0, 0.0, -0.2, 0.0, 0.1]));
        poses
    }

    #[test]
    fn every_configuration_is_a_source_form_as_is_or_turned() {
        for pose in poses() {
            let ik = ArmAngleIk::new(&SrsRobot::LWA, &pose).unwrap();
            for c in Configuration::ALL {
                let forms = ik.joint_forms(c);
                for (j, form) in forms.iter().enumerate() {
                    assert_eq!(*form, from_source(&ik, c, j), "{c} joint {}", j + 1);
                }
            }
        }
    }

    /// The shared sets are the per-configuration ones: the same arcs, whose ends are the same
    /// roots found from a form or its negation (so equal to a few ulps), and the same analysis.
    #[test]
    fn shared_sets_are_the_per_configuration_sets() {
        let close = |a: &IntervalSet, b: &IntervalSet| {
            a.intervals().len() == b.intervals().len()
                && a.intervals()
                    .iter()
                    .zip(b.intervals())
                    .all(|(x, y)| (x.0 - y.0).abs() < 1e-13 && (x.1 - y.1).abs() < 1e-13)
        };
        for limits in [JointLimits::TABLE_5_1, JointLimits::TABLE_5_2] {
            let robot = SrsRobot::new(*SrsRobot::LWA.links(), limits).unwrap();
            for pose in poses() {
                let ik = ArmAngleIk::new(&robot, &pose).unwrap();
                let all = feasible_intervals_all(&ik, &limits);
                let sets = feasible_sets_all(&ik, &limits);
                for (i, c) in Configuration::ALL.into_iter().enumerate() {
                    let one = feasible_intervals(&ik, &limits, c);
                    assert!(close(&all[i], &one), "{c}: {:?} {:?}", all[i], one);
                    let full = feasible_set(&ik, &limits, c);
                    assert_eq!(sets[i].intervals, all[i], "{c}");
                    assert_eq!(sets[i].configuration, c);
                    for j in 0..7 {
                        let (a, b) = (&sets[i].joints[j], &full.joints[j]);
                        assert!(close(&a.intervals, &b.intervals), "{c} joint {}", j + 1);
                        assert_eq!((a.joint, a.kind, a.profile), (b.joint, b.kind, b.profile));
                        assert_eq!(a.singular_arm_angles, b.singular_arm_angles);
                        for (x, y) in [(a.min, b.min), (a.max, b.max)] {
                            assert!((x.value - y.value).abs() < 1e-12, "{c} joint {}", j + 1);
                        }
                    }
                }
            }
        }
    }
}
