//! Section 2.2.1: the model transformation. Scaling, rotation and translation as 4 x 4
//! matrices in homogeneous coordinates, composed in any of the six orders (Fig. 2.4), and the
//! robot arm of Fig. 2.3: four instances of one arm segment placed by a chain of model
//! matrices.

use bevy::math::{Mat4, Quat, Vec3};
use std::fmt;

/// One of the three basic transformations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    Scale,
    Rotate,
    Translate,
}

impl Step {
    pub fn letter(self) -> char {
        match self {
            Step::Scale => 'S',
            Step::Rotate => 'R',
            Step::Translate => 'T',
        }
    }
}

/// The order in which the three transformations are applied to a vertex, first to last:
/// `[Scale, Rotate, Translate]` is the usual one (the matrix T R S).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Order(pub [Step; 3]);

impl Order {
    /// Scale, then rotate, then translate: the usual order (Fig. 2.4, left).
    pub const SRT: Order = Order([Step::Scale, Step::Rotate, Step::Translate]);
    /// Rotate, then scale, then translate (Fig. 2.4, middle).
    pub const RST: Order = Order([Step::Rotate, Step::Scale, Step::Translate]);
    /// Translate, then scale, then rotate (Fig. 2.4, right).
    pub const TSR: Order = Order([Step::Translate, Step::Scale, Step::Rotate]);
    /// All six permutations.
    pub const ALL: [Order; 6] = [
        Order::SRT,
        Order([Step::Scale, Step::Translate, Step::Rotate]),
        Order::RST,
        Order([Step::Rotate, Step::Translate, Step::Scale]),
        Order::TSR,
        Order([Step::Translate, Step::Rotate, Step::Scale]),
    ];

    /// Parses the order of application, first to last, from the letters S, R and T (any case,
    /// separators ignored): `"srt"`, `"S,R,T"`, `"t r s"`.
    pub fn parse(text: &str) -> Result<Order, String> {
        let letters: Vec<char> = text
            .chars()
            .filter(|c| c.is_alphabetic())
            .map(|c| c.to_ascii_uppercase())
            .collect();
        let accepted = "a permutation of S, R and T in the order they are applied, e.g. `srt`";
        let steps: Option<Vec<Step>> = letters
            .iter()
            .map(|c| match c {
                'S' => Some(Step::Scale),
                'R' => Some(Step::Rotate),
                'T' => Some(Step::Translate),
                _ => None,
            })
            .collect();
        match steps {
            Some(s) if s.len() == 3 && Order::ALL.iter().any(|o| o.0[..] == s[..]) => {
                Ok(Order([s[0], s[1], s[2]]))
            }
            _ => Err(format!("`{text}` is not an order: expected {accepted}")),
        }
    }

    /// The order as the matrix product a vertex is multiplied by: the last applied leftmost
    /// (`T·R·S` for scale, rotate, translate).
    pub fn product(self) -> String {
        let [a, b, c] = self.0;
        format!("{}·{}·{}", c.letter(), b.letter(), a.letter())
    }
}

impl fmt::Display for Order {
    /// The letters in the order of application: `SRT`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in self.0 {
            write!(f, "{}", s.letter())?;
        }
        Ok(())
    }
}

/// The three transformations of a box: a scaling, a rotation about an axis, a translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transforms {
    pub scale: Vec3,
    /// Unit axis of the rotation.
    pub axis: Vec3,
    /// Degrees.
    pub angle: f32,
    pub translation: Vec3,
}

impl Transforms {
    /// Fig. 2.4's: one axis scaled by 2.0, a rotation of 45 degrees, a translation of 1.5 units
    /// along one axis.
    pub const BOOK: Transforms = Transforms {
        scale: Vec3::new(2.0, 1.0, 1.0),
        axis: Vec3::Z,
        angle: 45.0,
        translation: Vec3::new(1.5, 0.0, 0.0),
    };

    /// S: section 2.2.1's scaling matrix.
    pub fn s(&self) -> Mat4 {
        Mat4::from_scale(self.scale)
    }

    /// R: the 3 x 3 rotation in the upper left, w unaffected.
    pub fn r(&self) -> Mat4 {
        let axis = self.axis.try_normalize().unwrap_or(Vec3::Z);
        Mat4::from_quat(Quat::from_axis_angle(axis, self.angle.to_radians()))
    }

    /// T: the translation in the last column.
    pub fn t(&self) -> Mat4 {
        Mat4::from_translation(self.translation)
    }

    pub fn matrix_of(&self, step: Step) -> Mat4 {
        match step {
            Step::Scale => self.s(),
            Step::Rotate => self.r(),
            Step::Translate => self.t(),
        }
    }

    /// The model matrix that applies the three in `order`, first to last.
    pub fn model(&self, order: Order) -> Mat4 {
        let [a, b, c] = order.0.map(|s| self.matrix_of(s));
        c * b * a
    }
}

/// The joint angles of the robot arm, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmPose {
    /// The whole arm about the vertical axis.
    pub base: f32,
    /// The upper arm from the vertical, about the arm's z axis.
    pub shoulder: f32,
    /// The lower arm against the upper.
    pub elbow: f32,
    /// Each finger away from the lower arm's line (the grip opens as it grows).
    pub fingers: f32,
}

impl Default for ArmPose {
    fn default() -> Self {
        Self {
            base: 30.0,
            shoulder: -35.0,
            elbow: 70.0,
            fingers: 20.0,
        }
    }
}

/// The arm segment: a box `length` long along +y from a sphere at the joint (the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub length: f32,
    pub thickness: f32,
}

/// The segments of the arm, base to tip.
pub const ARM: [Segment; 3] = [
    Segment {
        length: 2.0,
        thickness: 0.35,
    },
    Segment {
        length: 1.6,
        thickness: 0.3,
    },
    Segment {
        length: 0.7,
        thickness: 0.12,
    },
];

/// The model matrices of the arm's four instances of the segment (upper arm, lower arm, the
/// two fingers), each the product of its parent's and its own joint (a translation to the
/// parent's tip, then a rotation), and the matrix of the object held between the fingers.
pub fn arm_chain(base: Mat4, pose: ArmPose) -> ([Mat4; 4], Mat4) {
    let rz = |deg: f32| Mat4::from_rotation_z(deg.to_radians());
    let up = |l: f32| Mat4::from_translation(Vec3::Y * l);
    let upper = base * Mat4::from_rotation_y(pose.base.to_radians()) * rz(pose.shoulder);
    let lower = upper * up(ARM[0].length) * rz(pose.elbow);
    let wrist = lower * up(ARM[1].length);
    let half = ARM[1].thickness * 0.5;
    let finger = |side: f32| {
        wrist * Mat4::from_translation(Vec3::X * side * half) * rz(-side * pose.fingers)
    };
    let held = wrist * up(ARM[2].length * 0.6);
    ([upper, lower, finger(1.0), finger(-1.0)], held)
}

/// The matrix of a segment's box (a unit cube scaled to the segment and raised so that it
/// starts at the joint) and of its joint's sphere (radius the thickness), in the segment's
/// own frame: the composition that makes one segment from a cube and a sphere.
pub fn segment_parts(segment: Segment) -> (Mat4, Mat4) {
    let cube = Mat4::from_translation(Vec3::Y * segment.length * 0.5)
        * Mat4::from_scale(Vec3::new(
            segment.thickness,
            segment.length,
            segment.thickness,
        ));
    let sphere = Mat4::from_scale(Vec3::splat(segment.thickness * 0.75));
    (cube, sphere)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        a.distance(b) < 1e-5
    }

    #[test]
    fn the_three_orders_of_fig_2_4_put_the_box_corner_in_three_places() {
        let t = Transforms::BOOK;
        let corner = Vec3::new(0.5, 0.5, 0.0);
        let c = 45f32.to_radians().cos();
        // S then R then T: (1, 0.5) rotated by 45 degrees, then moved 1.5 along x.
        let srt = t.model(Order::SRT).transform_point3(corner);
        assert!(
            close(srt, Vec3::new(1.5 + c * (1.0 - 0.5), c * (1.0 + 0.5), 0.0)),
            "{srt}"
        );
        // R then S then T: the rotated corner (0, 0.707) scaled along x does not move in x.
        let rst = t.model(Order::RST).transform_point3(corner);
        assert!(
            close(rst, Vec3::new(1.5, 2.0f32.sqrt() * 0.5, 0.0)),
            "{rst}"
        );
        // T then S then R: moved to (2, 0.5), scaled to (4, 0.5), rotated.
        let tsr = t.model(Order::TSR).transform_point3(corner);
        assert!(close(tsr, Vec3::new(c * 3.5, c * 4.5, 0.0)), "{tsr}");
        assert_eq!(Order::SRT.product(), "T·R·S");
        assert_eq!(t.model(Order::SRT), t.t() * t.r() * t.s());
    }

    #[test]
    fn an_order_parses_from_its_letters_and_anything_else_says_what_is_accepted() {
        assert_eq!(Order::parse("srt"), Ok(Order::SRT));
        assert_eq!(Order::parse("T, S, R"), Ok(Order::TSR));
        for o in Order::ALL {
            assert_eq!(Order::parse(&o.to_string()), Ok(o));
        }
        for bad in ["", "sr", "ssr", "srtx", "abc"] {
            let e = Order::parse(bad).unwrap_err();
            assert!(e.contains("permutation of S, R and T"), "{e}");
        }
        let distinct: std::collections::HashSet<String> =
            Order::ALL.iter().map(|o| o.to_string()).collect();
        assert_eq!(distinct.len(), 6);
    }

    #[test]
    fn the_arm_is_a_chain_each_segment_starting_at_its_parents_tip() {
        let pose = ArmPose::default();
        let (m, held) = arm_chain(Mat4::IDENTITY, pose);
        let tip = |i: usize, seg: usize| m[i].transform_point3(Vec3::Y * ARM[seg].length);
        assert!(
            close(m[1].transform_point3(Vec3::ZERO), tip(0, 0)),
            "the elbow at the upper arm's tip"
        );
        // Both fingers hang from the wrist, either side of it, and the held object is between them.
        let wrist = m[1].transform_point3(Vec3::Y * ARM[1].length);
        let (a, b) = (
            m[2].transform_point3(Vec3::ZERO),
            m[3].transform_point3(Vec3::ZERO),
        );
        assert!(close((a + b) * 0.5, wrist));
        let between = (tip(2, 2) + tip(3, 2)) * 0.5;
        let h = held.transform_point3(Vec3::ZERO);
        assert!(h.distance(wrist) < between.distance(wrist) + 1e-4);
        // Opening the fingers moves their tips apart; the elbow moves the lower arm only.
        let open = arm_chain(
            Mat4::IDENTITY,
            ArmPose {
                fingers: 40.0,
                ..pose
            },
        )
        .0;
        let gap = |m: &[Mat4; 4]| {
            m[2].transform_point3(Vec3::Y * ARM[2].length)
                .distance(m[3].transform_point3(Vec3::Y * ARM[2].length))
        };
        assert!(gap(&open) > gap(&m));
        let bent = arm_chain(
            Mat4::IDENTITY,
            ArmPose {
                elbow: 10.0,
                ..pose
            },
        )
        .0;
        assert_eq!(bent[0], m[0]);
        assert_ne!(bent[1], m[1]);
        let (cube, _) = segment_parts(ARM[0]);
        assert!(
            close(cube.transform_point3(Vec3::new(0.0, -0.5, 0.0)), Vec3::ZERO),
            "the box starts at the joint"
        );
    }
}

/// A matrix as rows of fixed-width numbers (row-major, as the book writes matrices).
pub fn matrix_text(m: Mat4) -> String {
    (0..4)
        .map(|r| {
            let row = m.row(r);
            row.to_array()
                .iter()
                .map(|v| {
                    // No "-0.00".
                    let v = if v.abs() < 0.005 { 0.0 } else { *v };
                    format!("{v:6.2}")
                })
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod text_tests {
    use super::*;

    #[test]
    fn matrices_are_written_row_by_row_without_negative_zeros() {
        let t = Mat4::from_translation(Vec3::new(1.5, -0.001, 0.0));
        assert_eq!(
            matrix_text(t),
            "  1.00   0.00   0.00   1.50\n  0.00   1.00   0.00   0.00\n  0.00   0.00   1.00   0.00\n  0.00   0.00   0.00   1.00"
        );
    }
}
