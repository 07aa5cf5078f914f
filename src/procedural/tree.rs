//! The tree of Prusinkiewicz et al. (1996): one rule, nine parameter sets (their Fig. 8,
//! Table 1), and the turtle that turns the derived string into one mesh of truncated cones.
//!
//! The turtle heads along its local +Y (up in the world, as Bevy is Y-up): `+(a)` turns by `a`
//! degrees about its local Z, `/(a)` rolls about its heading, `!(w)` sets the width, `[` and `]`
//! push and pop the whole state, and `F(s)` draws a truncated cone of length `s` and moves on.

use super::lsystem::{LSystem, Module};
use bevy::math::{Quat, Vec3};

/// One row of Table 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreePreset {
    pub name: char,
    pub r1: f64,
    pub r2: f64,
    pub a1: f64,
    pub a2: f64,
    pub p1: f64,
    pub p2: f64,
    pub w0: f64,
    pub q: f64,
    pub e: f64,
    pub min: f64,
    /// The derivation depth the paper shows.
    pub n: u32,
}

const fn row(
    name: char,
    r1: f64,
    r2: f64,
    a1: f64,
    a2: f64,
    p1: f64,
    p2: f64,
    w0: f64,
    q: f64,
    e: f64,
    min: f64,
    n: u32,
) -> TreePreset {
    TreePreset {
        name,
        r1,
        r2,
        a1,
        a2,
        p1,
        p2,
        w0,
        q,
        e,
        min,
        n,
    }
}

pub const PRESETS: [TreePreset; 9] = [
    row(
        'a', 0.75, 0.77, 35.0, -35.0, 0.0, 0.0, 30.0, 0.50, 0.40, 0.0, 10,
    ),
    row(
        'b', 0.65, 0.71, 27.0, -68.0, 0.0, 0.0, 20.0, 0.53, 0.50, 1.7, 12,
    ),
    row(
        'c', 0.50, 0.85, 25.0, -15.0, 180.0, 0.0, 20.0, 0.45, 0.50, 0.5, 9,
    ),
    row(
        'd', 0.60, 0.85, 25.0, -15.0, 180.0, 180.0, 20.0, 0.45, 0.50, 0.0, 10,
    ),
    row(
        'e', 0.58, 0.83, 30.0, 15.0, 0.0, 180.0, 20.0, 0.40, 0.50, 1.0, 11,
    ),
    row(
        'f', 0.92, 0.37, 0.0, 60.0, 180.0, 0.0, 2.0, 0.50, 0.00, 0.5, 15,
    ),
    row(
        'g', 0.80, 0.80, 30.0, -30.0, 137.0, 137.0, 30.0, 0.50, 0.50, 0.0, 10,
    ),
    row(
        'h', 0.95, 0.75, 5.0, -30.0, -90.0, 90.0, 40.0, 0.60, 0.45, 25.0, 12,
    ),
    row(
        'i', 0.55, 0.95, -5.0, 30.0, 137.0, 137.0, 5.0, 0.40, 0.00, 5.0, 12,
    ),
];

pub fn preset(name: &str) -> Option<TreePreset> {
    let mut chars = name.chars();
    let c = chars.next()?.to_ascii_lowercase();
    if chars.next().is_some() {
        return None;
    }
    PRESETS.iter().copied().find(|p| p.name == c)
}

impl TreePreset {
    /// The rule text, with this row's constants, in the syntax of [`LSystem::parse`].
    pub fn rules_text(&self) -> String {
        format!(
            "# tree ({}) of Prusinkiewicz et al. 1996, Table 1\n\
             r1 = {}\nr2 = {}\na1 = {}\na2 = {}\np1 = {}\np2 = {}\nw0 = {}\nq = {}\ne = {}\nmin = {}\n\
             axiom: A(100, w0)\n\
             A(s, w) : s >= min -> !(w) F(s) [ +(a1) /(p1) A(s*r1, w*q^e) ] [ +(a2) /(p2) A(s*r2, w*(1-q)^e) ]\n",
            self.name,
            self.r1,
            self.r2,
            self.a1,
            self.a2,
            self.p1,
            self.p2,
            self.w0,
            self.q,
            self.e,
            self.min
        )
    }

    pub fn lsystem(&self) -> LSystem {
        LSystem::parse(&self.rules_text()).expect("the preset rules parse")
    }
}

/// The turtle's state, pushed by `[` and popped by `]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turtle {
    pub position: Vec3,
    pub rotation: Quat,
    pub width: f32,
}

impl Default for Turtle {
    fn default() -> Self {
        Self {
            position: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            width: 1.0,
        }
    }
}

impl Turtle {
    pub fn heading(&self) -> Vec3 {
        self.rotation * Vec3::Y
    }
    /// `+(a)`: turn about the turtle's own Z axis.
    pub fn turn(&mut self, degrees: f32) {
        self.rotation *= Quat::from_rotation_z(degrees.to_radians());
    }
    /// `/(a)`: roll about the heading.
    pub fn roll(&mut self, degrees: f32) {
        self.rotation *= Quat::from_rotation_y(degrees.to_radians());
    }
}

/// Table 1's tree a at the paper's depth, as the core's tree skeleton (the forest of chapter 6
/// draws it): one branch per segment the turtle draws.
pub fn skeleton_a() -> Result<Vec<crate::sandbox::skeletons::Branch>, String> {
    let p = preset("a").ok_or("Table 1 has no tree a")?;
    let modules = p.lsystem().derive(p.n)?;
    Ok(interpret(&modules)
        .into_iter()
        .map(|s| crate::sandbox::skeletons::Branch {
            start: s.start,
            rotation: s.rotation,
            length: s.length,
            bottom_width: s.bottom_width,
            top_width: s.top_width,
        })
        .collect())
}

/// One drawn segment: a truncated cone from `start` along `rotation * Y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub start: Vec3,
    pub rotation: Quat,
    pub length: f32,
    pub bottom_width: f32,
    pub top_width: f32,
}

/// Walks the string with the turtle. Widths of cone tops are the width set next along the same
/// branch (so a branch tapers into its children), or 70% of the bottom at a tip.
pub fn interpret(modules: &[Module]) -> Vec<Segment> {
    interpret_jittered(modules, 0.0, 0)
}

/// [`interpret`] with every turn and roll moved by up to `jitter` degrees, drawn from an LCG
/// seeded with `seed`: trees of one rule that differ like individuals, repeatably.
pub fn interpret_jittered(modules: &[Module], jitter: f32, seed: u32) -> Vec<Segment> {
    let mut rng = super::noise::Lcg::new(seed);
    let mut wiggle = move || {
        if jitter > 0.0 {
            rng.range(-jitter, jitter)
        } else {
            0.0
        }
    };
    let mut out = Vec::new();
    let mut t = Turtle::default();
    let mut stack = Vec::new();
    for (i, m) in modules.iter().enumerate() {
        let p0 = m.params.first().copied().unwrap_or(1.0) as f32;
        let p0 = match m.symbol {
            '+' | '-' | '/' | '\\' => p0 + wiggle(),
            _ => p0,
        };
        match m.symbol {
            'F' => {
                let top = next_width(&modules[i + 1..]).unwrap_or(t.width * 0.7);
                out.push(Segment {
                    start: t.position,
                    rotation: t.rotation,
                    length: p0,
                    bottom_width: t.width,
                    top_width: top,
                });
                t.position += t.heading() * p0;
            }
            'f' => t.position += t.heading() * p0,
            '+' => t.turn(p0),
            '-' => t.turn(-p0),
            '/' => t.roll(p0),
            '\\' => t.roll(-p0),
            '!' => t.width = p0,
            '[' => stack.push(t),
            ']' => {
                if let Some(s) = stack.pop() {
                    t = s;
                }
            }
            _ => {}
        }
    }
    out
}

/// The first width set after a segment on its own branch or the branches that fork from it.
fn next_width(rest: &[Module]) -> Option<f32> {
    let mut depth = 0;
    for m in rest {
        match m.symbol {
            '[' => depth += 1,
            ']' => {
                if depth == 0 {
                    return None;
                }
                depth -= 1;
            }
            '!' => return m.params.first().map(|w| *w as f32),
            'F' if depth == 0 => return None,
            _ => {}
        }
    }
    None
}

/// The most segments (`F` modules) a tree may draw.
pub const MAX_SEGMENTS: usize = 500_000;
/// The most vertices a tree's mesh may have (two rings of `sides` a segment).
pub const MAX_VERTICES: usize = 8_000_000;

/// Can the string be drawn with `sides` around each segment within [`MAX_SEGMENTS`] and
/// [`MAX_VERTICES`]? Checked before any geometry is built; the error names the limit.
pub fn check_drawable(modules: &[Module], sides: u32) -> Result<(), String> {
    let segments = modules.iter().filter(|m| m.symbol == 'F').count();
    if segments > MAX_SEGMENTS {
        return Err(format!(
            "the tree would have {segments} segments, more than the {MAX_SEGMENTS} a tree may draw; use fewer steps"
        ));
    }
    let vertices = segments.saturating_mul(2 * sides.max(3) as usize);
    if vertices > MAX_VERTICES {
        return Err(format!(
            "the tree would have {vertices} vertices, more than the {MAX_VERTICES} a tree may have; use fewer sides or steps"
        ));
    }
    Ok(())
}

/// A mesh as plain vectors.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TreeMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

/// One mesh of open truncated cones, `sides` around, scaled by `scale` (the string's units to
/// world units). Normals follow the cone's slope.
pub fn mesh(segments: &[Segment], sides: u32, scale: f32) -> TreeMesh {
    let sides = sides.max(3);
    let mut m = TreeMesh::default();
    m.positions.reserve(segments.len() * 2 * sides as usize);
    for s in segments {
        let base = m.positions.len() as u32;
        let (r0, r1) = (0.5 * s.bottom_width * scale, 0.5 * s.top_width * scale);
        let len = s.length * scale;
        let start = s.start * scale;
        // Slope of the side: the normal leans towards the heading as the cone narrows.
        let slope = (r0 - r1) / len.max(1e-6);
        for j in 0..sides {
            let a = std::f32::consts::TAU * j as f32 / sides as f32;
            let radial = Vec3::new(a.cos(), 0.0, a.sin());
            let n = (s.rotation * (radial + Vec3::Y * slope)).normalize();
            let bottom = start + s.rotation * (radial * r0);
            let top = start + s.rotation * (radial * r1 + Vec3::Y * len);
            m.positions.push(bottom.to_array());
            m.positions.push(top.to_array());
            m.normals.push(n.to_array());
            m.normals.push(n.to_array());
        }
        for j in 0..sides {
            let (b0, t0) = (base + 2 * j, base + 2 * j + 1);
            let (b1, t1) = (
                base + 2 * ((j + 1) % sides),
                base + 2 * ((j + 1) % sides) + 1,
            );
            // Counter-clockwise seen from outside.
            m.indices.extend_from_slice(&[b0, t0, b1, b1, t0, t1]);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::lsystem::{self, stats};

    #[test]
    fn trees_too_big_to_draw_are_refused_before_any_geometry() {
        let f = |n: usize| vec![Module::new('F', vec![1.0]); n];
        assert!(check_drawable(&f(1000), 8).is_ok());
        let e = check_drawable(&f(MAX_SEGMENTS + 1), 8).unwrap_err();
        assert!(
            e.contains("segments") && e.contains(&MAX_SEGMENTS.to_string()),
            "{e}"
        );
        let e = check_drawable(&f(400_000), 32).unwrap_err();
        assert!(e.contains("vertices"), "{e}");
    }

    #[test]
    fn tree_g_level_5_matches_the_book_listing() {
        // The book prints tree (g) from A(100, 20) (Table 1 has w0 = 30).
        let g = TreePreset {
            w0: 20.0,
            ..preset("g").unwrap()
        };
        let s = lsystem::to_string(&g.lsystem().derive(5).unwrap());
        let listing_start = "!(20)F(100)[+(30)/(137)!(14.1421)F(80)[+(30)/(137)!(10)F(64)[+(30)/(137)!(7.07107)F(51.2)[+(30)/(137)!(5)F(40.96)[+(30)/(137)A(32.768,3.53553)][+(-30)/(137)A(32.768,3.53553)]][+(-30)/(137)!(5)F(40.96)[+(30)/(137)A(32.768,3.53553)][+(-30)/(137)A(32.768,3.53553)]]";
        assert!(s.starts_with(listing_start), "{}", &s[..300.min(s.len())]);
        assert!(
            s.ends_with("A(32.768,3.53553)]]]]]"),
            "{}",
            &s[s.len() - 80..]
        );
        let st = stats(&g.lsystem().derive(5).unwrap());
        assert_eq!(st.f_count, 31, "1 + 2 + 4 + 8 + 16 segments");
        assert_eq!(st.a_count, 32);
        let length: f64 = (0..5).map(|k| 2f64.powi(k) * 100.0 * 0.8f64.powi(k)).sum();
        assert!((st.f_length - length).abs() < 1e-6);
    }

    /// F modules after `depth` steps from A(s), counted straight from the rule's meaning.
    fn expected_f(p: &TreePreset, s: f64, depth: u32) -> usize {
        if depth == 0 || s < p.min {
            return 0;
        }
        1 + expected_f(p, s * p.r1, depth - 1) + expected_f(p, s * p.r2, depth - 1)
    }

    #[test]
    fn module_counts_per_preset() {
        for p in PRESETS {
            let st = stats(&p.lsystem().derive(p.n).unwrap());
            assert_eq!(st.f_count, expected_f(&p, 100.0, p.n), "tree {}", p.name);
            // Every A either grew (one F, two new A) or stayed: A = F + 1 in a binary tree.
            assert_eq!(st.a_count, st.f_count + 1, "tree {}", p.name);
        }
    }

    #[test]
    fn minimum_length_stops_growth() {
        // Tree (h) stops where s < 25: derivation past that changes nothing.
        let h = preset("h").unwrap().lsystem();
        let a = h.derive(30).unwrap();
        let b = h.derive(31).unwrap();
        assert_eq!(a, b);
        assert!(
            stats(&a).a_count > 0,
            "the growth modules that failed the condition remain"
        );
    }

    #[test]
    fn turn_and_roll_compose_about_the_right_axes() {
        let mut t = Turtle::default();
        t.turn(90.0);
        // Turning about Z takes the heading from +Y to -X.
        assert!(
            t.heading().abs_diff_eq(Vec3::NEG_X, 1e-5),
            "{}",
            t.heading()
        );
        // Rolling about the (new) heading leaves the heading alone...
        t.roll(90.0);
        assert!(t.heading().abs_diff_eq(Vec3::NEG_X, 1e-5));
        // ...but changes the axis the next turn uses: now the turn is about the old Y axis...
        t.turn(90.0);
        let h = t.heading();
        assert!(
            h.abs_diff_eq(Vec3::Z, 1e-5) || h.abs_diff_eq(Vec3::NEG_Z, 1e-5),
            "{h}"
        );
        // A roll of 180 flips the direction a turn bends.
        let mut a = Turtle::default();
        a.turn(30.0);
        let mut b = Turtle::default();
        b.roll(180.0);
        b.turn(30.0);
        assert!(
            (a.heading().x + b.heading().x).abs() < 1e-5
                && (a.heading().y - b.heading().y).abs() < 1e-5
        );
    }

    #[test]
    fn jitter_is_repeatable_per_seed_and_keeps_the_topology() {
        let s = preset("g").unwrap().lsystem().derive(6).unwrap();
        let a = interpret_jittered(&s, 10.0, 1);
        assert_eq!(a, interpret_jittered(&s, 10.0, 1));
        let b = interpret_jittered(&s, 10.0, 2);
        assert_eq!(a.len(), b.len());
        assert_ne!(a, b);
        assert_eq!(interpret_jittered(&s, 0.0, 5), interpret(&s));
    }

    #[test]
    fn push_and_pop_restore_the_turtle() {
        let s = lsystem::LSystem::parse("axiom: F(1) [ +(90) F(1) ] F(1)")
            .unwrap()
            .derive(0)
            .unwrap();
        let segs = interpret(&s);
        assert_eq!(segs.len(), 3);
        assert!(
            segs[2].start.abs_diff_eq(Vec3::Y, 1e-6),
            "after the pop the trunk continues from y = 1"
        );
    }

    #[test]
    fn the_mesh_has_a_cone_per_segment_with_outward_normals() {
        let g = preset("g").unwrap();
        let segs = interpret(&g.lsystem().derive(4).unwrap());
        let m = mesh(&segs, 8, 0.01);
        assert_eq!(m.positions.len(), segs.len() * 16);
        assert_eq!(m.indices.len(), segs.len() * 8 * 6);
        // Normals point away from the segment's axis.
        for (k, s) in segs.iter().enumerate() {
            let p = Vec3::from(m.positions[k * 16]);
            let n = Vec3::from(m.normals[k * 16]);
            let axis_point = s.start * 0.01;
            assert!((p - axis_point).dot(n) > 0.0);
        }
    }
}
