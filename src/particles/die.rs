//! Cast the die (section 13.8): a die in a box as a rigid body (position, orientation, linear
//! and angular velocity), stepped by semi-implicit Euler; a corner that goes through one of the
//! box's six walls gets an impulse that sends its normal velocity back times the restitution r
//! and takes f of its tangential velocity (friction, which is also what makes it roll). The
//! tilt vector (the phone's accelerometer) turns gravity.

use bevy::math::{Mat3, Quat, Vec2, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct Die {
    pub centre: Vec3,
    pub rotation: Quat,
    pub velocity: Vec3,
    /// Angular velocity, world axis, rad/s.
    pub spin: Vec3,
    /// Side length.
    pub size: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DieBox {
    /// Half extents of the box's inside in x and z, and its height in y.
    pub half: Vec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DieSettings {
    pub dt: f32,
    pub gravity: Vec3,
    /// Fraction of the velocities lost per second in the air.
    pub drag: f32,
    pub friction: f32,
    pub restitution: f32,
    /// Impulse passes over the contacts per step.
    pub iterations: u32,
}

impl Default for DieSettings {
    fn default() -> Self {
        Self {
            dt: 1.0 / 120.0,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            drag: 0.05,
            friction: 0.25,
            restitution: 0.4,
            iterations: 6,
        }
    }
}

/// Gravity turned by the tilt (radians): positive `tilt.x` sends the die towards +x, positive
/// `tilt.y` towards +z.
pub fn tilted_gravity(tilt: Vec2, g: f32) -> Vec3 {
    Quat::from_rotation_z(tilt.x) * Quat::from_rotation_x(-tilt.y) * Vec3::new(0.0, -g, 0.0)
}

impl Die {
    pub fn new(size: f32, centre: Vec3, rotation: Quat, velocity: Vec3, spin: Vec3) -> Self {
        Self {
            centre,
            rotation,
            velocity,
            spin,
            size,
        }
    }

    /// The eight corners in world space.
    pub fn corners(&self) -> [Vec3; 8] {
        let h = self.size / 2.0;
        std::array::from_fn(|i| {
            let local = Vec3::new(
                if i & 1 != 0 { h } else { -h },
                if i & 2 != 0 { h } else { -h },
                if i & 4 != 0 { h } else { -h },
            );
            self.centre + self.rotation * local
        })
    }

    /// Kinetic plus potential energy per unit mass.
    pub fn energy(&self, g: Vec3) -> f32 {
        let inertia = self.size * self.size / 6.0;
        0.5 * self.velocity.length_squared() + 0.5 * inertia * self.spin.length_squared()
            - g.dot(self.centre)
    }

    pub fn step(&mut self, b: &DieBox, s: &DieSettings) {
        let dt = s.dt;
        let keep = (1.0 - s.drag * dt).max(0.0);
        self.velocity = (self.velocity + s.gravity * dt) * keep;
        self.spin *= keep;
        // A cube's inertia is isotropic: I = m s^2 / 6 about any axis (unit mass).
        let inv_inertia = 6.0 / (self.size * self.size);
        let walls = [
            (Vec3::Y, 0.0),
            (-Vec3::Y, b.half.y),
            (Vec3::X, b.half.x),
            (-Vec3::X, b.half.x),
            (Vec3::Z, b.half.z),
            (-Vec3::Z, b.half.z),
        ];
        // Contacts now or within this step (speculative), moving in: corner offset, normal,
        // and the normal velocity to reach, -r times the one before.
        let mut contacts = Vec::new();
        for corner in self.corners() {
            let r = corner - self.centre;
            for (n, offset) in walls {
                let vn = (self.velocity + self.spin.cross(r)).dot(n);
                if vn < 0.0 && n.dot(corner) + offset + vn * dt < 0.0 {
                    contacts.push((r, n, -s.restitution * vn, 0.0f32, 0.0f32));
                }
            }
        }
        // Sequential impulses, accumulated and kept pushing (never pulling) per contact.
        for _ in 0..s.iterations {
            for (r, n, target, acc_n, acc_t) in contacts.iter_mut() {
                let vc = self.velocity + self.spin.cross(*r);
                let rn = r.cross(*n);
                let k = 1.0 + inv_inertia * rn.length_squared();
                let new_n = (*acc_n + (*target - vc.dot(*n)) / k).max(0.0);
                let jn = new_n - *acc_n;
                *acc_n = new_n;
                self.velocity += *n * jn;
                self.spin += inv_inertia * r.cross(*n * jn);
                // Friction: take f of the tangential velocity, at most the normal impulse.
                let vc = self.velocity + self.spin.cross(*r);
                let vt = vc - *n * vc.dot(*n);
                let t = vt.normalize_or_zero();
                let rt = r.cross(t);
                let kt = 1.0 + inv_inertia * rt.length_squared();
                let want = (*acc_t + s.friction * vt.length() / kt).min(*acc_n);
                let jt = want - *acc_t;
                *acc_t = want;
                self.velocity -= t * jt;
                self.spin -= inv_inertia * r.cross(t * jt);
            }
        }
        self.centre += self.velocity * dt;
        let w = self.spin;
        if w.length_squared() > 0.0 {
            self.rotation = (Quat::from_scaled_axis(w * dt) * self.rotation).normalize();
        }
        // Push out of the walls whatever still sticks through.
        for _ in 0..2 {
            for corner in self.corners() {
                for (n, offset) in walls {
                    let depth = n.dot(corner) + offset;
                    if depth < 0.0 {
                        self.centre -= n * depth;
                    }
                }
            }
        }
    }

    /// Which face is up: +x 1, +y 2, +z 3, -z 4, -y 5, -x 6 (opposite faces sum to 7).
    pub fn face_up(&self) -> u32 {
        let m = Mat3::from_quat(self.rotation);
        let faces = [
            (m.x_axis, 1),
            (-m.x_axis, 6),
            (m.y_axis, 2),
            (-m.y_axis, 5),
            (m.z_axis, 3),
            (-m.z_axis, 4),
        ];
        faces
            .iter()
            .max_by(|a, b| a.0.y.total_cmp(&b.0.y))
            .map_or(1, |f| f.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thrown_die_stays_in_its_box_and_settles_flat_on_a_face() {
        let s = DieSettings::default();
        let b = DieBox {
            half: Vec3::new(2.0, 2.0, 1.5),
        };
        let mut die = Die::new(
            0.4,
            Vec3::new(-0.5, 1.2, 0.3),
            Quat::from_euler(bevy::math::EulerRot::XYZ, 0.4, 0.9, 0.2),
            Vec3::new(3.0, 0.0, -1.5),
            Vec3::new(4.0, 9.0, -6.0),
        );
        let e0 = die.energy(s.gravity);
        for step in 0..(120 * 10) {
            die.step(&b, &s);
            for p in die.corners() {
                assert!(
                    p.y >= -1e-3 && p.x.abs() <= b.half.x + 1e-3 && p.z.abs() <= b.half.z + 1e-3,
                    "corner left the box at step {step}: {p}"
                );
            }
        }
        assert!(
            die.velocity.length() < 0.05 && die.spin.length() < 0.2,
            "{} {}",
            die.velocity,
            die.spin
        );
        assert!(
            (die.centre.y - die.size / 2.0).abs() < 0.01,
            "{}",
            die.centre.y
        );
        let m = Mat3::from_quat(die.rotation);
        let flat = [m.x_axis, m.y_axis, m.z_axis]
            .iter()
            .map(|a| a.y.abs())
            .fold(0.0, f32::max);
        assert!(flat > 0.995, "not flat on a face: {flat}");
        assert!(die.energy(s.gravity) < e0);
        assert!((1..=6).contains(&die.face_up()));
    }

    #[test]
    fn a_die_dropped_flat_bounces_back_with_the_restitution() {
        let s = DieSettings {
            restitution: 0.5,
            friction: 0.0,
            drag: 0.0,
            ..Default::default()
        };
        let b = DieBox {
            half: Vec3::splat(3.0),
        };
        let mut die = Die::new(
            0.4,
            Vec3::new(0.0, 1.2, 0.0),
            Quat::IDENTITY,
            Vec3::ZERO,
            Vec3::ZERO,
        );
        let (mut impact, mut rebound) = (0.0f32, 0.0f32);
        for _ in 0..240 {
            let v = die.velocity.y;
            die.step(&b, &s);
            if v < 0.0 && die.velocity.y > 0.0 && impact == 0.0 {
                (impact, rebound) = (-v, die.velocity.y);
            }
        }
        // Falling 1 m: about 4.4 m/s down, then half of it up.
        assert!((impact - 4.43).abs() < 0.15, "{impact}");
        assert!(
            (rebound / impact - 0.5).abs() < 0.03,
            "{rebound} / {impact}"
        );
    }

    #[test]
    fn tilting_the_box_rolls_the_die_downhill() {
        let s = DieSettings::default();
        let b = DieBox {
            half: Vec3::new(2.0, 2.0, 2.0),
        };
        let mut die = Die::new(
            0.4,
            Vec3::new(0.0, 0.2, 0.0),
            Quat::IDENTITY,
            Vec3::ZERO,
            Vec3::ZERO,
        );
        for _ in 0..120 {
            die.step(&b, &s);
        }
        assert!(die.centre.x.abs() < 0.01);
        let tilted = DieSettings {
            gravity: tilted_gravity(Vec2::new(0.85, 0.0), 9.81),
            ..s
        };
        for _ in 0..240 {
            die.step(&b, &tilted);
        }
        // Past 45 degrees a cube on a grippy floor tumbles over its edge: it rolls downhill.
        assert!(
            die.centre.x > 0.5,
            "tilted towards +x, the die should move there: {}",
            die.centre.x
        );
        let other = DieSettings {
            gravity: tilted_gravity(Vec2::new(0.0, 0.85), 9.81),
            ..s
        };
        let z0 = die.centre.z;
        for _ in 0..240 {
            die.step(&b, &other);
        }
        assert!(
            die.centre.z > z0 + 0.5,
            "tilted towards +z: {} -> {}",
            z0,
            die.centre.z
        );
    }
}
