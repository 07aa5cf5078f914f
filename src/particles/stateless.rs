//! Stateless particles (section 13.3): every particle's position is a function of time alone,
//! p(t) = 1/2 a t^2 + v0 t + p0, with its start time, start offset and start velocity drawn
//! from a hash of its index, and its age recycled modulo the lifetime. This is the CPU
//! reference of the vertex shader `shaders/particles/fountain.wgsl`: the same random numbers
//! (the core's [`random`], `sandbox::random` in WGSL) and the same formulas.

use crate::sandbox::random::random;
use bevy::math::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fountain {
    /// Where the jet leaves the nozzle.
    pub origin: Vec3,
    /// Acceleration a (gravity).
    pub gravity: Vec3,
    /// Mean start speed, straight up.
    pub speed: f32,
    /// Half-angle of the jet's cone, radians.
    pub spread: f32,
    /// Random change of the start speed, as a fraction.
    pub speed_jitter: f32,
    /// Radius of the nozzle (random start offset).
    pub nozzle: f32,
    /// Seconds a particle lives before it is emitted again.
    pub lifetime: f32,
}

impl Default for Fountain {
    fn default() -> Self {
        Self {
            origin: Vec3::ZERO,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            speed: 7.0,
            spread: 0.16,
            speed_jitter: 0.15,
            nozzle: 0.05,
            lifetime: 1.6,
        }
    }
}

/// A particle's start: phase in [0, 1), offset p0 - origin, velocity v0.
pub fn start(f: &Fountain, id: u32) -> (f32, Vec3, Vec3) {
    let phase = random(id, 0);
    let a = random(id, 1) * std::f32::consts::TAU;
    let tilt = f.spread * random(id, 2).sqrt();
    let speed = f.speed * (1.0 + f.speed_jitter * (2.0 * random(id, 3) - 1.0));
    let dir = Vec3::new(tilt.sin() * a.cos(), tilt.cos(), tilt.sin() * a.sin());
    let r = f.nozzle * random(id, 4).sqrt();
    let b = random(id, 5) * std::f32::consts::TAU;
    (phase, Vec3::new(r * b.cos(), 0.0, r * b.sin()), dir * speed)
}

/// Age of particle `id` at time `t`: it was (re)emitted `age` seconds ago.
pub fn age(f: &Fountain, id: u32, t: f32) -> f32 {
    let (phase, _, _) = start(f, id);
    let life = f.lifetime.max(1e-3);
    let x = t / life + phase;
    (x - x.floor()) * life
}

/// Position of particle `id` at time `t` (world space).
pub fn position(f: &Fountain, id: u32, t: f32) -> Vec3 {
    let (_, p0, v0) = start(f, id);
    let tau = age(f, id, t);
    f.origin + p0 + v0 * tau + 0.5 * f.gravity * tau * tau
}

/// Where and when (age) particle `id` first comes down through the plane y = `level`, if it
/// does within its lifetime.
pub fn landing(f: &Fountain, id: u32, level: f32) -> Option<(Vec3, f32)> {
    let (_, p0, v0) = start(f, id);
    let (a, b, c) = (0.5 * f.gravity.y, v0.y, f.origin.y + p0.y - level);
    if a == 0.0 {
        return None;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The later root is the way down (a < 0).
    let tau = (-b - disc.sqrt()) / (2.0 * a);
    if !(0.0..=f.lifetime).contains(&tau) {
        return None;
    }
    Some((f.origin + p0 + v0 * tau + 0.5 * f.gravity * tau * tau, tau))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn particles_follow_the_parabola_and_recycle() {
        let f = Fountain::default();
        for id in [0, 1, 77, 123_456] {
            let (phase, p0, v0) = start(&f, id);
            assert!((0.0..1.0).contains(&phase));
            assert!(p0.length() <= f.nozzle + 1e-6);
            assert!(v0.y > 0.0 && v0.normalize().y >= f.spread.cos() - 1e-5);
            // Just after (re)emission it is at the nozzle, and one lifetime later again.
            let t0 = (1.0 - phase) * f.lifetime;
            assert!(position(&f, id, t0 + 1e-4).distance(f.origin + p0) < 0.01);
            assert!(position(&f, id, t0 + f.lifetime + 1e-4).distance(f.origin + p0) < 0.01);
            // In between, p = 1/2 a t^2 + v0 t + p0.
            let p = position(&f, id, t0 + 0.5);
            let want = f.origin + p0 + v0 * 0.5 + 0.5 * f.gravity * 0.25;
            assert!(p.distance(want) < 1e-3, "{p} {want}");
        }
    }

    #[test]
    fn the_jet_lands_around_the_nozzle_on_the_way_down() {
        let f = Fountain {
            origin: Vec3::new(0.0, 0.5, 0.0),
            ..Default::default()
        };
        let hits: Vec<(Vec3, f32)> = (0..2000).filter_map(|id| landing(&f, id, 0.0)).collect();
        assert!(hits.len() > 1500, "{}", hits.len());
        for (p, tau) in &hits {
            assert!(p.y.abs() < 1e-3);
            // v0 is at most 1.15 * 7: the way up takes v0 / g, the fall longer.
            assert!(*tau > 7.0 * 0.85 / 9.81);
            assert!(p.x.hypot(p.z) < 8.05 * f.spread.sin() * 1.75 + f.nozzle + 1e-3);
        }
    }

    #[test]
    fn the_hash_spreads_draws_evenly() {
        let n = 20_000;
        let mean = (0..n).map(|i| random(i, 3)).sum::<f32>() / n as f32;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let buckets = (0..n).fold([0u32; 10], |mut b, i| {
            b[(random(i, 0) * 10.0) as usize] += 1;
            b
        });
        assert!(
            buckets.iter().all(|&c| (1800..2200).contains(&c)),
            "{buckets:?}"
        );
    }
}
