//! The shading models of chapter 7 on the CPU: the references of
//! `shaders/deferred/shading.wgsl`, unit-tested.
//! - Edges (7.2): the absolute Laplacian L = |z[x+1,y] + z[x-1,y] + z[x,y+1] + z[x,y-1] - 4 z[x,y]|
//!   of the depth, and of the normals per component, then the length; an edge where L passes a
//!   threshold. Zero on linear slopes, unlike the gradient.
//! - Toon (7.3.1): the diffuse intensity of all lights summed, then quantised into N bands,
//!   each band at its mean intensity; a highlight is a constant added where the specular term
//!   passes a threshold.
//! - Gooch (7.3.2): I = k_warm (1 + l.n)/2 + k_cool (1 - l.n)/2, the two blended with the
//!   object's colour k_d as Gooch et al. propose: k_cool = k_blue + alpha k_d,
//!   k_warm = k_yellow + beta k_d.

use bevy::math::Vec3;

/// A per-pixel image: width, height, row-major values.
#[derive(Clone, Debug, PartialEq)]
pub struct Image<T> {
    pub width: usize,
    pub height: usize,
    pub data: Vec<T>,
}

impl<T: Copy> Image<T> {
    pub fn at(&self, x: usize, y: usize) -> T {
        self.data[y * self.width + x]
    }
}

/// The 4-neighbour Laplacian of an image at (x, y), neighbours `step` pixels away (clamped at
/// the borders): v[x+s,y] + v[x-s,y] + v[x,y+s] + v[x,y-s] - 4 v[x,y].
fn laplace<
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f32, Output = T>,
>(
    img: &Image<T>,
    x: usize,
    y: usize,
    step: usize,
) -> T {
    let (w, h) = (img.width as isize, img.height as isize);
    let get = |dx: isize, dy: isize| {
        img.at(
            (x as isize + dx).clamp(0, w - 1) as usize,
            (y as isize + dy).clamp(0, h - 1) as usize,
        )
    };
    let s = step as isize;
    get(s, 0) + get(-s, 0) + get(0, s) + get(0, -s) - get(0, 0) * 4.0
}

/// |Laplacian| of a scalar image (the depth).
pub fn laplacian(img: &Image<f32>, x: usize, y: usize, step: usize) -> f32 {
    laplace(img, x, y, step).abs()
}

/// The Laplacian of a vector image (the normals) per component, then its length.
pub fn laplacian_vec(img: &Image<Vec3>, x: usize, y: usize, step: usize) -> f32 {
    laplace(img, x, y, step).length()
}

/// Is (x, y) on an edge: depth Laplacian above `depth_threshold` or normal Laplacian above
/// `normal_threshold` (either test off when its threshold is `None`)?
pub fn is_edge(
    depth: &Image<f32>,
    normals: &Image<Vec3>,
    x: usize,
    y: usize,
    step: usize,
    depth_threshold: Option<f32>,
    normal_threshold: Option<f32>,
) -> bool {
    depth_threshold.is_some_and(|t| laplacian(depth, x, y, step) > t)
        || normal_threshold.is_some_and(|t| laplacian_vec(normals, x, y, step) > t)
}

/// Toon: the summed diffuse intensity i (0 to 1 and beyond) quantised into `bands` bands of
/// [0, 1], each at its mean: band k = floor(i bands) gives (k + 0.5) / bands.
pub fn toon_quantise(i: f32, bands: u32) -> f32 {
    let n = bands.max(1) as f32;
    let k = (i.clamp(0.0, 1.0) * n).floor().min(n - 1.0);
    (k + 0.5) / n
}

/// Toon shading of one pixel: colour times the quantised sum of the lights' diffuse terms, plus
/// a constant `highlight` where some light's specular (r . v)^shininess passes `threshold`.
pub fn toon(
    color: Vec3,
    n: Vec3,
    v: Vec3,
    lights: &[(Vec3, f32)],
    bands: u32,
    shininess: f32,
    threshold: f32,
    highlight: f32,
    ambient: f32,
) -> Vec3 {
    let mut diffuse = 0.0;
    let mut spec: f32 = 0.0;
    for &(l, strength) in lights {
        diffuse += strength * n.dot(l).max(0.0);
        let r = (2.0 * n.dot(l) * n - l).normalize_or_zero();
        if n.dot(l) > 0.0 {
            spec = spec.max(r.dot(v).max(0.0).powf(shininess));
        }
    }
    let q = toon_quantise(diffuse, bands);
    color * (ambient + (1.0 - ambient) * q)
        + Vec3::splat(if spec > threshold { highlight } else { 0.0 })
}

/// Gooch shading of one pixel for a light l: k_cool = blue + alpha colour, k_warm = yellow +
/// beta colour, I = k_warm (1 + l.n)/2 + k_cool (1 - l.n)/2.
pub fn gooch(color: Vec3, n: Vec3, l: Vec3, warm: Vec3, cool: Vec3, alpha: f32, beta: f32) -> Vec3 {
    let t = (1.0 + n.dot(l)) / 2.0;
    let k_cool = cool + color * alpha;
    let k_warm = warm + color * beta;
    k_warm * t + k_cool * (1.0 - t)
}

/// Phong on the G-buffer (part 1 of the project): ambient, diffuse and a white highlight
/// scaled by the stored specular coefficient.
pub fn phong(
    color: Vec3,
    specular: f32,
    n: Vec3,
    v: Vec3,
    lights: &[(Vec3, f32)],
    ambient: f32,
    shininess: f32,
) -> Vec3 {
    let mut c = color * ambient;
    for &(l, strength) in lights {
        let d = n.dot(l).max(0.0);
        let r = (2.0 * n.dot(l) * n - l).normalize_or_zero();
        let s = if d > 0.0 {
            r.dot(v).max(0.0).powf(shininess)
        } else {
            0.0
        };
        c += (color * d + Vec3::splat(specular * s)) * strength;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth_image(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Image<f32> {
        Image {
            width: w,
            height: h,
            data: (0..w * h).map(|i| f(i % w, i / w)).collect(),
        }
    }

    #[test]
    fn the_laplacian_is_zero_on_a_slope_and_marks_a_step_and_a_crease() {
        // A plane sloping in x and y: no edge anywhere (the gradient would fire).
        let slope = depth_image(16, 16, |x, y| 0.7 * x as f32 + 0.3 * y as f32);
        for y in 1..15 {
            for x in 1..15 {
                assert!(laplacian(&slope, x, y, 1) < 1e-4);
            }
        }
        // A depth step (a silhouette) at x = 8: an edge on both sides of it, none far away.
        let step = depth_image(16, 16, |x, _| if x < 8 { -5.0 } else { -9.0 });
        assert!(laplacian(&step, 7, 5, 1) > 3.0 && laplacian(&step, 8, 5, 1) > 3.0);
        assert!(laplacian(&step, 3, 5, 1) < 1e-6);
        // A crease: two slopes meeting (a roof ridge) is an edge although depth is continuous.
        let ridge = depth_image(16, 16, |x, _| -(x as f32 - 8.0).abs());
        assert!(laplacian(&ridge, 8, 4, 1) > 1.5 && laplacian(&ridge, 4, 4, 1) < 1e-6);
    }

    #[test]
    fn normal_edges_find_creases_of_a_box_but_not_its_faces() {
        // Two faces of a box seen edge-on: normals +x on the left, +z on the right.
        let n = Image {
            width: 12,
            height: 4,
            data: (0..48)
                .map(|i| if i % 12 < 6 { Vec3::X } else { Vec3::Z })
                .collect(),
        };
        let d = depth_image(12, 4, |_, _| -3.0);
        assert!(is_edge(&d, &n, 5, 2, 1, Some(0.5), Some(0.5)));
        assert!(!is_edge(&d, &n, 2, 2, 1, Some(0.5), Some(0.5)));
        assert!(
            !is_edge(&d, &n, 5, 2, 1, Some(0.5), None),
            "depth alone sees no crease here"
        );
    }

    #[test]
    fn toon_gives_n_tones_and_sums_lights_before_quantising() {
        let bands = 3;
        let mut tones: Vec<f32> = (0..=100)
            .map(|i| toon_quantise(i as f32 / 100.0, bands))
            .collect();
        tones.dedup();
        assert_eq!(tones, vec![1.0 / 6.0, 0.5, 5.0 / 6.0]);
        // Two half-strength lights from the same side equal one full light (summed first).
        let n = Vec3::Y;
        let l = Vec3::new(0.0, 1.0, 0.3).normalize();
        let one = toon(Vec3::ONE, n, Vec3::Z, &[(l, 1.0)], 4, 20.0, 2.0, 0.0, 0.0);
        let two = toon(
            Vec3::ONE,
            n,
            Vec3::Z,
            &[(l, 0.5), (l, 0.5)],
            4,
            20.0,
            2.0,
            0.0,
            0.0,
        );
        assert!((one - two).length() < 1e-6);
        // Quantising each light first would give another tone.
        let apart = toon_quantise(0.5 * n.dot(l), 4) * 2.0;
        assert!((apart - one.x).abs() > 0.05);
        // The highlight is a constant, not graded.
        let v = Vec3::Y;
        let hi = toon(
            Vec3::splat(0.5),
            n,
            v,
            &[(Vec3::Y, 1.0)],
            3,
            30.0,
            0.5,
            0.4,
            0.1,
        );
        let lo = toon(
            Vec3::splat(0.5),
            n,
            v,
            &[(Vec3::new(0.0, 1.0, 2.0).normalize(), 1.0)],
            3,
            30.0,
            0.5,
            0.4,
            0.1,
        );
        assert!(hi.x - 0.4 > 0.0 && (hi.x - 0.4 - (0.5 * (0.1 + 0.9 * 5.0 / 6.0))).abs() < 1e-5);
        assert!(lo.x < 0.5);
    }

    #[test]
    fn gooch_is_warm_towards_the_light_and_cool_away_and_keeps_the_colour() {
        let (warm, cool) = (Vec3::new(0.4, 0.4, 0.0), Vec3::new(0.0, 0.0, 0.4));
        let c = Vec3::new(0.8, 0.1, 0.1);
        let lit = gooch(c, Vec3::Y, Vec3::Y, warm, cool, 0.2, 0.6);
        let dark = gooch(c, -Vec3::Y, Vec3::Y, warm, cool, 0.2, 0.6);
        assert!((lit - (warm + c * 0.6)).length() < 1e-6);
        assert!((dark - (cool + c * 0.2)).length() < 1e-6);
        // Unlike Phong, the side away from the light still varies with the normal.
        let side = gooch(c, Vec3::X, Vec3::Y, warm, cool, 0.2, 0.6);
        assert!(side != dark && side != lit);
        assert_eq!(
            phong(c, 0.5, -Vec3::Y, Vec3::Y, &[(Vec3::Y, 1.0)], 0.0, 20.0),
            Vec3::ZERO
        );
    }
}
