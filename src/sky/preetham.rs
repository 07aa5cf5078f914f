//! Preetham, Shirley and Smits (1999), "A practical analytic model for daylight": the sky's
//! luminance Y and chromaticity (x, y) in a direction, from the sun's zenith angle and the
//! turbidity T of the atmosphere (2 clear, 10 hazy).
//!
//! Each of Y, x, y follows the Perez distribution
//! F(theta, gamma) = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) + E cos^2 gamma), theta the
//! view direction's zenith angle and gamma its angle to the sun, scaled to the zenith value:
//! Y = Y_z F(theta, gamma) / F(0, theta_s). The coefficients A..E are linear in T (the paper's
//! appendix A.2); Y_z is in kcd/m^2 and kept absolute, so an exposure maps it to the screen.
//! Plain math, no Bevy types beyond glam's vectors.

use bevy::math::{DVec3, Vec3};

/// Turbidities the model was fitted for.
pub const TURBIDITY_RANGE: (f64, f64) = (1.7, 10.0);

/// The five Perez coefficients A, B, C, D, E of one of Y, x, y.
pub type Perez = [f64; 5];

/// The Perez coefficients of Y, x and y at turbidity `t` (Preetham et al., appendix A.2).
pub fn perez(t: f64) -> [Perez; 3] {
    [
        [
            0.1787 * t - 1.4630,
            -0.3554 * t + 0.4275,
            -0.0227 * t + 5.3251,
            0.1206 * t - 2.5771,
            -0.0670 * t + 0.3703,
        ],
        [
            -0.0193 * t - 0.2592,
            -0.0665 * t + 0.0008,
            -0.0004 * t + 0.2125,
            -0.0641 * t - 0.8989,
            -0.0033 * t + 0.0452,
        ],
        [
            -0.0167 * t - 0.2608,
            -0.0950 * t + 0.0092,
            -0.0079 * t + 0.2102,
            -0.0441 * t - 1.6537,
            -0.0109 * t + 0.0529,
        ],
    ]
}

/// The Perez distribution at view zenith angle `theta` and angle to the sun `gamma` (radians).
/// A direction at or below the horizon is taken at the horizon (cos theta is clamped to a small
/// positive value), as the model has no ground.
pub fn perez_f(c: &Perez, theta: f64, gamma: f64) -> f64 {
    let cos_theta = theta.cos().max(0.01);
    let cos_gamma = gamma.cos();
    (1.0 + c[0] * (c[1] / cos_theta).exp())
        * (1.0 + c[2] * (c[3] * gamma).exp() + c[4] * cos_gamma * cos_gamma)
}

/// The zenith luminance Y_z (kcd/m^2) and chromaticity (x_z, y_z) at turbidity `t` for a sun
/// at zenith angle `theta_s` (radians), by the paper's formulas:
/// chi = (4/9 - T/120)(pi - 2 theta_s), Y_z = (4.0453 T - 4.9710) tan chi - 0.2155 T + 2.4192,
/// x_z = [T^2 T 1] M_x [theta_s^3 theta_s^2 theta_s 1]^T and likewise y_z.
pub fn zenith(t: f64, theta_s: f64) -> (f64, f64, f64) {
    let chi = (4.0 / 9.0 - t / 120.0) * (std::f64::consts::PI - 2.0 * theta_s);
    let yz = (4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192;
    let tv = [t * t, t, 1.0];
    let sv = [theta_s.powi(3), theta_s.powi(2), theta_s, 1.0];
    const MX: [[f64; 4]; 3] = [
        [0.00166, -0.00375, 0.00209, 0.0],
        [-0.02903, 0.06377, -0.03202, 0.00394],
        [0.11693, -0.21196, 0.06052, 0.25886],
    ];
    const MY: [[f64; 4]; 3] = [
        [0.00275, -0.00610, 0.00317, 0.0],
        [-0.04214, 0.08970, -0.04153, 0.00516],
        [0.15346, -0.26756, 0.06670, 0.26688],
    ];
    let form = |m: &[[f64; 4]; 3]| -> f64 {
        (0..3)
            .map(|i| tv[i] * (0..4).map(|j| m[i][j] * sv[j]).sum::<f64>())
            .sum()
    };
    (yz, form(&MX), form(&MY))
}

/// CIE xyY to XYZ.
pub fn xyy_to_xyz(x: f64, y: f64, lum: f64) -> DVec3 {
    if y <= 0.0 {
        return DVec3::ZERO;
    }
    DVec3::new(x * lum / y, lum, (1.0 - x - y) * lum / y)
}

/// CIE XYZ to linear sRGB (D65 white; IEC 61966-2-1's matrix).
pub fn xyz_to_linear_srgb(c: DVec3) -> DVec3 {
    DVec3::new(
        3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
        -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
        0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z,
    )
}

/// A sky: the model evaluated for one turbidity and sun direction (y up).
#[derive(Clone, Debug, PartialEq)]
pub struct Sky {
    pub turbidity: f64,
    /// Unit vector towards the sun.
    pub sun: DVec3,
    pub coefficients: [Perez; 3],
    /// (Y_z kcd/m^2, x_z, y_z).
    pub zenith: (f64, f64, f64),
    /// F(0, theta_s) of Y, x, y: the zenith's own Perez value, which the model divides by.
    norm: [f64; 3],
}

impl Sky {
    /// The sky for turbidity `t` (clamped to [`TURBIDITY_RANGE`]) and the sun towards `sun`
    /// (normalised; a sun below the horizon is evaluated as on the horizon: the caller dims
    /// the night, see [`night_factor`]).
    pub fn new(t: f64, sun: Vec3) -> Self {
        let t = if t.is_nan() {
            TURBIDITY_RANGE.0
        } else {
            t.clamp(TURBIDITY_RANGE.0, TURBIDITY_RANGE.1)
        };
        let sun = sun.as_dvec3().try_normalize().unwrap_or(DVec3::Y);
        let theta_s = sun.y.clamp(0.0, 1.0).acos();
        let coefficients = perez(t);
        let zenith = zenith(t, theta_s);
        let norm = coefficients.map(|c| perez_f(&c, 0.0, theta_s));
        Self {
            turbidity: t,
            sun,
            coefficients,
            zenith,
            norm,
        }
    }

    /// F(0, theta_s) of Y, x and y: what the model divides by.
    pub fn norm(&self) -> [f64; 3] {
        self.norm
    }

    /// The sun's zenith angle (radians) as the model takes it.
    pub fn theta_s(&self) -> f64 {
        self.sun.y.clamp(0.0, 1.0).acos()
    }

    /// Y (kcd/m^2), x, y seen in direction `dir` (any length; y up).
    pub fn xyy(&self, dir: DVec3) -> (f64, f64, f64) {
        let d = dir.try_normalize().unwrap_or(DVec3::Y);
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let gamma = d.dot(self.sun).clamp(-1.0, 1.0).acos();
        let f = |k: usize| perez_f(&self.coefficients[k], theta, gamma) / self.norm[k];
        (
            self.zenith.0 * f(0),
            self.zenith.1 * f(1),
            self.zenith.2 * f(2),
        )
    }

    /// The sky's radiance in direction `dir` as linear sRGB, in kcd/m^2 (luminance units:
    /// white of luminance Y has every channel Y), negative channels clamped to zero.
    pub fn radiance(&self, dir: DVec3) -> DVec3 {
        let (lum, x, y) = self.xyy(dir);
        xyz_to_linear_srgb(xyy_to_xyz(x, y, lum)).max(DVec3::ZERO)
    }
}

/// The sun's solid angle seen from the Earth, steradians.
pub const SUN_SOLID_ANGLE: f64 = 6.74e-5;
/// The sun's luminance outside the atmosphere, kcd/m^2 (about 1.6e9 cd/m^2).
pub const SUN_LUMINANCE: f64 = 1.6e6;

/// Kasten and Young's relative optical air mass for a sun at zenith angle `theta_s` (radians),
/// the one Preetham et al. use: m = 1 / (cos theta_s + 0.15 (93.885 - theta_s deg)^-1.253).
pub fn air_mass(theta_s: f64) -> f64 {
    let deg = theta_s.to_degrees().min(93.8);
    1.0 / (theta_s.cos().max(0.0) + 0.15 * (93.885 - deg).powf(-1.253))
}

/// The sun's radiance after the atmosphere, linear sRGB in kcd/m^2: a documented simpler form
/// of the paper's spectral transmittance, evaluated at one wavelength per channel (680, 550,
/// 440 nm): Rayleigh scattering exp(-0.008735 lambda^-4.08 m) and aerosols by Angstrom's law
/// exp(-beta lambda^-1.3 m) with beta = 0.04608 T - 0.04586 (the paper's), lambda in
/// micrometres. The sun reddens towards the horizon and in haze.
pub fn sun_radiance(theta_s: f64, t: f64) -> DVec3 {
    let m = air_mass(theta_s);
    let beta = (0.04608 * t - 0.04586).max(0.0);
    let tau = |lambda: f64| {
        (-0.008735 * lambda.powf(-4.08) * m).exp() * (-beta * lambda.powf(-1.3) * m).exp()
    };
    DVec3::new(tau(0.68), tau(0.55), tau(0.44)) * SUN_LUMINANCE
}

/// How much of the day's light is left with the sun at `elevation` (radians): 1 above the
/// horizon, falling smoothly to a night floor of 0.002 six degrees below it (civil twilight).
pub fn night_factor(elevation: f64) -> f64 {
    let six = 6f64.to_radians();
    let s = ((elevation + six) / six).clamp(0.0, 1.0);
    0.002 + (1.0 - 0.002) * s * s * (3.0 - 2.0 * s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Hand computation, T = 2 and T = 6 (the coefficients are linear, so each is
    /// slope * T + intercept, read off the paper's appendix A.2):
    /// T = 2: A_Y = 0.1787*2 - 1.4630 = -1.1056; B_Y = -0.3554*2 + 0.4275 = -0.2833;
    ///        C_Y = -0.0227*2 + 5.3251 = 5.2797; D_Y = 0.1206*2 - 2.5771 = -2.3359;
    ///        E_Y = -0.0670*2 + 0.3703 = 0.2363; A_x = -0.0193*2 - 0.2592 = -0.2978;
    ///        D_y = -0.0441*2 - 1.6537 = -1.7419.
    /// T = 6: A_Y = 1.0722 - 1.4630 = -0.3908; E_Y = -0.4020 + 0.3703 = -0.0317;
    ///        B_x = -0.3990 + 0.0008 = -0.3982; E_y = -0.0654 + 0.0529 = -0.0125.
    #[test]
    fn perez_coefficients_match_the_hand_computation() {
        let p = perez(2.0);
        let want_y = [-1.1056, -0.2833, 5.2797, -2.3359, 0.2363];
        for (a, b) in p[0].iter().zip(want_y) {
            assert!(close(*a, b, 1e-9), "{a} vs {b}");
        }
        assert!(close(p[1][0], -0.2978, 1e-9));
        assert!(close(p[2][3], -1.7419, 1e-9));
        let p = perez(6.0);
        assert!(close(p[0][0], -0.3908, 1e-9));
        assert!(close(p[0][4], -0.0317, 1e-9));
        assert!(close(p[1][1], -0.3982, 1e-9));
        assert!(close(p[2][4], -0.0125, 1e-9));
    }

    /// Hand computation of the zenith values.
    /// T = 2, theta_s = 60 deg = pi/3 = 1.047198:
    ///   chi = (4/9 - 2/120)(pi - 2pi/3) = (0.444444 - 0.016667)(1.047198) = 0.447967;
    ///   tan chi = 0.480551; Y_z = (8.0906 - 4.9710)(0.480551) - 0.4310 + 2.4192
    ///         = 3.1196 * 0.480551 + 1.9882 = 1.499127 + 1.9882 = 3.487327 kcd/m^2.
    ///   theta_s^2 = 1.096623, theta_s^3 = 1.148381.
    ///   x_z: T^2 row 0.00166*1.148381 - 0.00375*1.096623 + 0.00209*1.047198
    ///          = 0.001906 - 0.004112 + 0.002189 = -0.0000172 (times 4 = -0.0000688);
    ///        T row -0.02903*1.148381 + 0.06377*1.096623 - 0.03202*1.047198 + 0.00394
    ///          = -0.033337 + 0.069932 - 0.033531 + 0.00394 = 0.007004 (times 2 = 0.014008);
    ///        1 row 0.11693*1.148381 - 0.21196*1.096623 + 0.06052*1.047198 + 0.25886
    ///          = 0.134280 - 0.232440 + 0.063376 + 0.25886 = 0.224076;
    ///        x_z = -0.0000688 + 0.014008 + 0.224076 = 0.238015 (0.238013 unrounded).
    /// T = 6, theta_s = 30 deg = 0.523599:
    ///   chi = (0.444444 - 0.05)(pi - pi/3) = 0.394444 * 2.094395 = 0.826123;
    ///   tan chi = 1.084955; Y_z = (24.2718 - 4.9710)(1.084955) - 1.2930 + 2.4192
    ///         = 19.3008 * 1.084955 + 1.1262 = 20.940506 + 1.1262 = 22.066706 kcd/m^2.
    #[test]
    fn zenith_values_match_the_hand_computation() {
        let (yz, xz, _) = zenith(2.0, PI / 3.0);
        assert!(close(yz, 3.487327, 1e-4), "Y_z {yz}");
        assert!(close(xz, 0.238015, 1e-5), "x_z {xz}");
        let (yz, _, _) = zenith(6.0, PI / 6.0);
        assert!(close(yz, 22.066706, 1e-4), "Y_z {yz}");
    }

    #[test]
    fn the_zenith_direction_has_the_zenith_values_and_the_sky_is_bright_near_the_sun() {
        let sun = Vec3::new(0.0, 0.5, -(0.75f32).sqrt());
        let sky = Sky::new(2.5, sun);
        let (y, x, yy) = sky.xyy(DVec3::Y);
        assert!(close(y, sky.zenith.0, 1e-9) && close(x, sky.zenith.1, 1e-9));
        assert!(close(yy, sky.zenith.2, 1e-9));
        let near_sun = sky.xyy(sky.sun + DVec3::new(0.05, 0.0, 0.0)).0;
        let away = sky.xyy(DVec3::new(0.0, 0.5, 0.8)).0;
        assert!(near_sun > 3.0 * away, "{near_sun} vs {away}");
        // The sky is blue away from the sun on a clear day.
        let c = sky.radiance(DVec3::new(0.0, 0.6, 0.8));
        assert!(c.z > c.x, "{c:?}");
        // Hazier skies are brighter and whiter at the zenith.
        let hazy = Sky::new(8.0, sun);
        assert!(hazy.zenith.0 > sky.zenith.0);
    }

    #[test]
    fn white_converts_to_equal_channels_and_bad_input_stays_finite() {
        // D65 white point x = 0.3127, y = 0.3290 gives r = g = b = Y (within the matrix's
        // four decimals).
        let c = xyz_to_linear_srgb(xyy_to_xyz(0.3127, 0.3290, 1.0));
        assert!((c - DVec3::ONE).abs().max_element() < 2e-3, "{c:?}");
        let sky = Sky::new(f64::NAN, Vec3::ZERO);
        assert!(sky.radiance(DVec3::new(1.0, -1.0, 0.0)).is_finite());
        assert_eq!(sky.turbidity, TURBIDITY_RANGE.0);
    }

    #[test]
    fn the_sun_reddens_towards_the_horizon_and_gives_daylight_irradiance() {
        let high = sun_radiance(0.3, 2.5);
        let low = sun_radiance(1.5, 2.5);
        assert!(high.z / high.x > low.z / low.x, "{high:?} {low:?}");
        // High sun through a clear sky: around 100 klx (kcd/m^2 sr) of direct sunlight.
        let e = high.y * SUN_SOLID_ANGLE;
        assert!((50.0..130.0).contains(&e), "{e} klx");
        assert!(air_mass(0.0) > 0.99 && air_mass(0.0) < 1.01);
        assert!(air_mass(std::f64::consts::FRAC_PI_2) > 30.0);
        assert!(sun_radiance(2.0, 2.5).is_finite());
    }

    #[test]
    fn night_falls_smoothly_below_the_horizon() {
        assert_eq!(night_factor(0.1), 1.0);
        assert!(night_factor(-0.03) < 1.0 && night_factor(-0.03) > 0.1);
        assert!(close(night_factor(-0.2), 0.002, 1e-12));
    }
}
