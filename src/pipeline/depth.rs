//! Section 2.3.4: the depth buffer's precision. Window depth from eye-space distance under
//! eq. 2.5 (mapped to wgpu's 0..1, optionally reversed), the formats a depth buffer stores it
//! in, and the smallest eye-space depth step the buffer can tell apart at a distance: the
//! number behind Fig. 2.14's depth fighting.

/// A depth buffer's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthFormat {
    /// 16-bit unsigned normalized.
    Unorm16,
    /// 24-bit unsigned normalized.
    Unorm24,
    /// 32-bit float.
    Float32,
}

impl DepthFormat {
    pub const ALL: [DepthFormat; 3] = [
        DepthFormat::Unorm16,
        DepthFormat::Unorm24,
        DepthFormat::Float32,
    ];

    /// The stored value nearest to `z` (0..1), as the value it stands for.
    pub fn quantize(self, z: f64) -> f64 {
        let z = z.clamp(0.0, 1.0);
        match self {
            DepthFormat::Unorm16 => (z * 65535.0).round() / 65535.0,
            DepthFormat::Unorm24 => (z * 16_777_215.0).round() / 16_777_215.0,
            DepthFormat::Float32 => z as f32 as f64,
        }
    }

    /// The gap between the stored value nearest to `z` and the next one up.
    pub fn step_at(self, z: f64) -> f64 {
        match self {
            DepthFormat::Unorm16 => 1.0 / 65535.0,
            DepthFormat::Unorm24 => 1.0 / 16_777_215.0,
            DepthFormat::Float32 => {
                let f = z.clamp(0.0, 1.0) as f32;
                (f32::from_bits(f.to_bits() + 1) - f) as f64
            }
        }
    }
}

/// The projection the depth comes from: eq. 2.5's near and far planes, its depth taken to
/// 0..1 as wgpu's (near at 0), or reversed (near at 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthRange {
    pub near: f64,
    pub far: f64,
    pub reverse: bool,
}

impl DepthRange {
    /// Window depth of a point `d` in front of the eye (eye-space z = -d): eq. 2.5's NDC z
    /// through eq. 2.7, `f / (f - n) - n f / ((f - n) d)`; one minus that reversed.
    pub fn window_depth(&self, d: f64) -> f64 {
        let (n, f) = (self.near, self.far);
        let z = f / (f - n) - n * f / ((f - n) * d);
        if self.reverse { 1.0 - z } else { z }
    }

    /// The distance whose window depth is `z` (the inverse of [`Self::window_depth`]).
    pub fn distance(&self, z: f64) -> f64 {
        let (n, f) = (self.near, self.far);
        let z = if self.reverse { 1.0 - z } else { z };
        n * f / (f - (f - n) * z)
    }

    /// The smallest eye-space depth step at distance `d` that `format` can tell apart: the
    /// distance from `d` to where the stored depth moves to the next value.
    pub fn resolution(&self, d: f64, format: DepthFormat) -> f64 {
        let z = self.window_depth(d);
        // Moving away from the eye moves the depth up (down reversed).
        let next = if self.reverse {
            z - format.step_at((z - format.step_at(z)).max(0.0))
        } else {
            z + format.step_at(z)
        };
        (self.distance(next) - d).abs()
    }

    /// Do two points at distances `a` and `b` store different depths?
    pub fn separates(&self, a: f64, b: f64, format: DepthFormat) -> bool {
        format.quantize(self.window_depth(a)) != format.quantize(self.window_depth(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_depth_runs_from_near_to_far_and_back_reversed() {
        let r = DepthRange {
            near: 1.0,
            far: 100.0,
            reverse: false,
        };
        assert!(r.window_depth(1.0).abs() < 1e-12);
        assert!((r.window_depth(100.0) - 1.0).abs() < 1e-12);
        for d in [1.5, 7.0, 60.0] {
            assert!((r.distance(r.window_depth(d)) - d).abs() < 1e-9);
            let rev = DepthRange { reverse: true, ..r };
            assert!((rev.window_depth(d) + r.window_depth(d) - 1.0).abs() < 1e-12);
            assert!((rev.distance(rev.window_depth(d)) - d).abs() < 1e-9);
        }
    }

    #[test]
    fn the_resolution_matches_the_derivative_of_the_depth() {
        // By hand: dz/dd = n f / ((f - n) d^2), so one 16-bit step at d = 10 with n = 0.1 and
        // f = 100 is (1 / 65535) * 99.9 * 100 / (0.1 * 100) = 0.01524 units.
        let r = DepthRange {
            near: 0.1,
            far: 100.0,
            reverse: false,
        };
        let got = r.resolution(10.0, DepthFormat::Unorm16);
        let hand = (1.0 / 65535.0) * 99.9 * 100.0 / (0.1 * 100.0);
        assert!((got - hand).abs() / hand < 0.01, "{got} against {hand}");
        // 24 bits: 256 times finer.
        let r24 = r.resolution(10.0, DepthFormat::Unorm24);
        assert!((hand / r24 - 256.0).abs() < 3.0, "{r24}");
    }

    #[test]
    fn a_near_plane_close_to_the_eye_loses_the_far_precision_as_fig_2_14_shows() {
        // Two cubes a tenth of a unit apart at 20 units: 16-bit depth tells them apart with
        // the near plane at 1 but not at 1e-4.
        let far = 100.0;
        let good = DepthRange {
            near: 1.0,
            far,
            reverse: false,
        };
        let bad = DepthRange { near: 1e-4, ..good };
        assert!(good.separates(20.0, 20.1, DepthFormat::Unorm16));
        assert!(!bad.separates(20.0, 20.1, DepthFormat::Unorm16));
        assert!(bad.resolution(20.0, DepthFormat::Unorm16) > 0.1);
        assert!(good.resolution(20.0, DepthFormat::Unorm16) < 0.1);
        // Reversed Z with a float buffer is fine even with the near plane that close.
        let reversed = DepthRange {
            reverse: true,
            ..bad
        };
        assert!(reversed.separates(20.0, 20.1, DepthFormat::Float32));
        assert!(
            reversed.resolution(20.0, DepthFormat::Float32)
                < bad.resolution(20.0, DepthFormat::Float32) / 100.0
        );
    }

    #[test]
    fn quantizing_keeps_a_stored_value_and_float_steps_grow_with_the_value() {
        for f in DepthFormat::ALL {
            let q = f.quantize(0.3);
            assert_eq!(f.quantize(q), q);
            assert!(f.step_at(0.3) > 0.0);
        }
        assert!(DepthFormat::Float32.step_at(0.9) > DepthFormat::Float32.step_at(0.001) * 100.0);
    }
}
