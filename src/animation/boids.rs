//! Boids (section 12.3 and the chapter's project): a school of fish swimming in the plane of a
//! rectangular basin. This is the CPU reference of `shaders/animation/boids.wgsl`: the same
//! state, the same rules in the same order, the same random numbers (the core's
//! `random_step`, `sandbox::random` in WGSL).
//!
//! Each step, for fish i at p with velocity v (speed s), with d_j = p - p_j and the Gaussian
//! G_σ(d) = exp(-|d|² / σ²) of the book:
//! - separation  S = Σ_j G_sep(d_j) d_j / σ_sep            (repulsion from fish too close)
//! - alignment   A = Σ_j G_ali(d_j) v_j / (Σ_j G_ali(d_j) + ε) / s   (velocity matching)
//! - cohesion    C = -Σ_j G_coh(d_j) d_j / (Σ_j G_coh(d_j) + ε) / σ_coh (towards the neighbours)
//! - walls       W = Σ_walls G_wall(distance to the wall) n_wall  (the separation rule, with the
//!   distance to the wall)
//! - predator    P = G_pred(p - c) (p - c) / |p - c|          (the cursor c, when it is over the basin)
//! - random      R = a unit vector drawn from (fish, step, seed)
//!
//! The heading becomes normalize(inertia v/s + w_sep S + w_ali A + w_coh C + w_wall W +
//! w_pred P + w_rand R), turned at most `max_turn` dt from the old heading when a turn limit is
//! set; the velocity is the heading times the constant speed s, and p += v dt. A fish that would
//! still leave the basin is put back on its edge with that velocity component reflected.
//!
//! Neighbours count within `reach` times the largest σ (beyond 2.5σ a Gaussian weighs less than
//! 0.2 %). With more than `grid_above` fish, they are found through a uniform grid of cells that
//! size, built each step by counting sort (count, prefix sum, scatter), as on the GPU.

use crate::sandbox::random::random_step;
use bevy::math::Vec2;

/// One fish: 16 bytes, as on the GPU (x, z of the position, then of the velocity).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C)]
pub struct Fish {
    pub pos: Vec2,
    pub vel: Vec2,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Rules {
    pub dt: f32,
    pub speed: f32,
    pub sigma_sep: f32,
    pub sigma_align: f32,
    pub sigma_coh: f32,
    pub sigma_wall: f32,
    pub sigma_predator: f32,
    pub w_sep: f32,
    pub w_align: f32,
    pub w_coh: f32,
    pub w_wall: f32,
    pub w_predator: f32,
    pub w_random: f32,
    /// Weight of the old heading ("a lot of the old velocity").
    pub inertia: f32,
    /// Radians a second; 0: no limit.
    pub max_turn: f32,
    /// Neighbours count within reach times the largest σ.
    pub reach: f32,
    /// Basin centre and half extents (x, z).
    pub centre: Vec2,
    pub half: Vec2,
    pub predator: Option<Vec2>,
    pub seed: u32,
    /// Above this many fish, neighbours come from the grid.
    pub grid_above: u32,
}

/// The most fish whose neighbours may be found by testing all pairs (a step costs the square
/// of the count): above it the grid is used whatever `grid_above` says.
pub const MAX_ALL_PAIRS: u32 = 8192;

impl Default for Rules {
    fn default() -> Self {
        Self {
            dt: 1.0 / 60.0,
            speed: 1.6,
            sigma_sep: 0.35,
            sigma_align: 1.0,
            sigma_coh: 1.6,
            sigma_wall: 0.8,
            sigma_predator: 2.5,
            w_sep: 1.2,
            w_align: 0.35,
            w_coh: 0.25,
            w_wall: 3.0,
            w_predator: 4.0,
            w_random: 0.15,
            inertia: 6.0,
            max_turn: 4.0,
            reach: 2.5,
            centre: Vec2::ZERO,
            half: Vec2::splat(8.0),
            predator: None,
            seed: 1,
            grid_above: 2048,
        }
    }
}

impl Rules {
    /// The neighbourhood radius, and the grid's cell size.
    pub fn radius(&self) -> f32 {
        self.reach * self.sigma_sep.max(self.sigma_align).max(self.sigma_coh)
    }

    /// Grid cells along x and z: the basin in cells of the radius, at least one, at most 512.
    pub fn cells(&self) -> (u32, u32) {
        let r = self.radius().max(1e-3);
        let n = |h: f32| ((2.0 * h / r).ceil() as u32).clamp(1, 512);
        (n(self.half.x), n(self.half.y))
    }

    /// Checks the rules: every σ and the speed positive and finite, every weight finite.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("speed", self.speed),
            ("sigma_sep", self.sigma_sep),
            ("sigma_align", self.sigma_align),
            ("sigma_coh", self.sigma_coh),
            ("sigma_wall", self.sigma_wall),
            ("sigma_predator", self.sigma_predator),
            ("reach", self.reach),
            ("dt", self.dt),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number, not {v}"));
            }
        }
        for (name, v) in [
            ("w_sep", self.w_sep),
            ("w_align", self.w_align),
            ("w_coh", self.w_coh),
            ("w_wall", self.w_wall),
            ("w_predator", self.w_predator),
            ("w_random", self.w_random),
            ("inertia", self.inertia),
            ("max_turn", self.max_turn),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("{name} must be zero or more, not {v}"));
            }
        }
        if !(self.half.x > 0.0 && self.half.y > 0.0) {
            return Err(format!(
                "the basin must have a positive size, not {:?}",
                self.half * 2.0
            ));
        }
        Ok(())
    }
}

/// A school placed at random in the basin, each fish heading a random way at the speed.
pub fn initial(count: u32, rules: &Rules) -> Vec<Fish> {
    (0..count)
        .map(|i| {
            let (a, b, c) = (
                random_step(rules.seed, i, u32::MAX, 0),
                random_step(rules.seed, i, u32::MAX, 1),
                random_step(rules.seed, i, u32::MAX, 2),
            );
            let pos = rules.centre
                + Vec2::new(
                    (a * 2.0 - 1.0) * rules.half.x,
                    (b * 2.0 - 1.0) * rules.half.y,
                ) * 0.9;
            let angle = c * std::f32::consts::TAU;
            Fish {
                pos,
                vel: Vec2::new(angle.cos(), angle.sin()) * rules.speed,
            }
        })
        .collect()
}

/// The counting-sort grid of one step: fish indices by cell, and each cell's start.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    pub nx: u32,
    pub nz: u32,
    /// Cell c holds sorted[start[c]..start[c + 1]].
    pub start: Vec<u32>,
    pub sorted: Vec<u32>,
}

/// The cell a position falls in (clamped into the grid).
pub fn cell_of(p: Vec2, rules: &Rules, nx: u32, nz: u32) -> (u32, u32) {
    let r = rules.radius().max(1e-3);
    let local = p - (rules.centre - rules.half);
    let cx = ((local.x / r).floor().max(0.0) as u32).min(nx - 1);
    let cz = ((local.y / r).floor().max(0.0) as u32).min(nz - 1);
    (cx, cz)
}

impl Grid {
    pub fn build(fish: &[Fish], rules: &Rules) -> Self {
        let (nx, nz) = rules.cells();
        let cells = (nx * nz) as usize;
        let mut count = vec![0u32; cells + 1];
        let cell: Vec<usize> = fish
            .iter()
            .map(|f| {
                let (cx, cz) = cell_of(f.pos, rules, nx, nz);
                (cz * nx + cx) as usize
            })
            .collect();
        for &c in &cell {
            count[c + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut sorted = vec![0u32; fish.len()];
        for (i, &c) in cell.iter().enumerate() {
            sorted[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        Self {
            nx,
            nz,
            start: count,
            sorted,
        }
    }
}

fn gauss(d2: f32, sigma: f32) -> f32 {
    (-d2 / (sigma * sigma)).exp()
}

/// Sums of the three neighbour rules for one fish.
#[derive(Default, Clone, Copy)]
struct Sums {
    sep: Vec2,
    ali: Vec2,
    ali_w: f32,
    coh: Vec2,
    coh_w: f32,
}

impl Sums {
    #[inline]
    fn add(&mut self, me: &Fish, other: &Fish, r2: f32, rules: &Rules) {
        let d = me.pos - other.pos;
        let d2 = d.length_squared();
        if d2 >= r2 || d2 == 0.0 {
            return;
        }
        self.sep += d * (gauss(d2, rules.sigma_sep) / rules.sigma_sep);
        let ga = gauss(d2, rules.sigma_align);
        self.ali += other.vel * ga;
        self.ali_w += ga;
        let gc = gauss(d2, rules.sigma_coh);
        self.coh -= d * gc;
        self.coh_w += gc;
    }
}

/// The new state of fish `i` from the sums of its neighbours.
fn steer(i: u32, me: &Fish, s: &Sums, rules: &Rules, step: u32) -> Fish {
    let speed = rules.speed;
    let heading = if me.vel.length_squared() > 0.0 {
        me.vel.normalize()
    } else {
        Vec2::X
    };
    let align = s.ali / (s.ali_w + 1e-6) / speed;
    let cohesion = s.coh / (s.coh_w + 1e-6) / rules.sigma_coh;
    // The walls: x min, x max, z min, z max, each pushing inwards.
    let lo = rules.centre - rules.half;
    let hi = rules.centre + rules.half;
    let g = |d: f32| gauss(d * d, rules.sigma_wall);
    let wall = Vec2::new(
        g(me.pos.x - lo.x) - g(hi.x - me.pos.x),
        g(me.pos.y - lo.y) - g(hi.y - me.pos.y),
    );
    let mut predator = Vec2::ZERO;
    if let Some(c) = rules.predator {
        let d = me.pos - c;
        let d2 = d.length_squared();
        if d2 > 1e-12 {
            predator = d * (gauss(d2, rules.sigma_predator) / d2.sqrt());
        }
    }
    let a = random_step(rules.seed, i, step, 0) * std::f32::consts::TAU;
    let random = Vec2::new(a.cos(), a.sin());
    let desired = heading * rules.inertia
        + s.sep * rules.w_sep
        + align * rules.w_align
        + cohesion * rules.w_coh
        + wall * rules.w_wall
        + predator * rules.w_predator
        + random * rules.w_random;
    let mut new_heading = if desired.length_squared() > 1e-12 {
        desired.normalize()
    } else {
        heading
    };
    if rules.max_turn > 0.0 {
        let limit = rules.max_turn * rules.dt;
        let turn = heading
            .perp_dot(new_heading)
            .atan2(heading.dot(new_heading));
        if turn.abs() > limit {
            let t = turn.clamp(-limit, limit);
            let (sin, cos) = t.sin_cos();
            new_heading = Vec2::new(
                heading.x * cos - heading.y * sin,
                heading.x * sin + heading.y * cos,
            );
        }
    }
    let mut vel = new_heading * speed;
    let mut pos = me.pos + vel * rules.dt;
    // Containment: back on the edge, that component reflected.
    if pos.x < lo.x || pos.x > hi.x {
        pos.x = pos.x.clamp(lo.x, hi.x);
        vel.x = -vel.x;
    }
    if pos.y < lo.y || pos.y > hi.y {
        pos.y = pos.y.clamp(lo.y, hi.y);
        vel.y = -vel.y;
    }
    Fish { pos, vel }
}

/// One step of the school: every fish from the old state into `out`.
pub fn step_into(fish: &[Fish], out: &mut Vec<Fish>, rules: &Rules, step: u32) {
    out.clear();
    let r2 = rules.radius() * rules.radius();
    if fish.len() as u32 <= rules.grid_above {
        for (i, me) in fish.iter().enumerate() {
            let mut s = Sums::default();
            for (j, other) in fish.iter().enumerate() {
                if i != j {
                    s.add(me, other, r2, rules);
                }
            }
            out.push(steer(i as u32, me, &s, rules, step));
        }
        return;
    }
    let grid = Grid::build(fish, rules);
    out.extend(fish.iter().enumerate().map(|(i, me)| {
        steer(
            i as u32,
            me,
            &neighbour_sums(i, me, fish, &grid, r2, rules),
            rules,
            step,
        )
    }));
}

fn neighbour_sums(i: usize, me: &Fish, fish: &[Fish], grid: &Grid, r2: f32, rules: &Rules) -> Sums {
    let (cx, cz) = cell_of(me.pos, rules, grid.nx, grid.nz);
    let mut s = Sums::default();
    for z in cz.saturating_sub(1)..=(cz + 1).min(grid.nz - 1) {
        for x in cx.saturating_sub(1)..=(cx + 1).min(grid.nx - 1) {
            let c = (z * grid.nx + x) as usize;
            for &j in &grid.sorted[grid.start[c] as usize..grid.start[c + 1] as usize] {
                if j as usize != i {
                    s.add(me, &fish[j as usize], r2, rules);
                }
            }
        }
    }
    s
}

/// The school on the CPU: two states, ping-pong.
#[derive(Clone, Debug)]
pub struct School {
    pub fish: Vec<Fish>,
    back: Vec<Fish>,
    pub steps: u32,
}

impl School {
    pub fn new(count: u32, rules: &Rules) -> Self {
        let fish = initial(count, rules);
        Self {
            back: Vec::with_capacity(fish.len()),
            fish,
            steps: 0,
        }
    }

    pub fn step(&mut self, rules: &Rules) {
        step_into(&self.fish, &mut self.back, rules, self.steps);
        std::mem::swap(&mut self.fish, &mut self.back);
        self.steps += 1;
    }
}

/// Mean over fish of |mean heading of its neighbours within `r`|: 1 when neighbours swim
/// alike, near 0 for random headings. A measure of schooling.
pub fn polarisation(fish: &[Fish], r: f32) -> f32 {
    let mut total = 0.0;
    for me in fish {
        let mut sum = Vec2::ZERO;
        let mut n = 0;
        for o in fish {
            if me.pos.distance_squared(o.pos) < r * r {
                sum += o.vel.normalize_or_zero();
                n += 1;
            }
        }
        total += (sum / n.max(1) as f32).length();
    }
    total / fish.len().max(1) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules(grid_above: u32) -> Rules {
        Rules {
            grid_above,
            half: Vec2::new(12.0, 9.0),
            ..Default::default()
        }
    }

    #[test]
    fn speed_is_constant_and_no_fish_leaves() {
        let r = rules(10_000);
        let mut s = School::new(200, &r);
        for _ in 0..300 {
            s.step(&r);
            for f in &s.fish {
                assert!(
                    (f.vel.length() - r.speed).abs() < 1e-4,
                    "speed {}",
                    f.vel.length()
                );
                assert!(
                    f.pos.x.abs() <= r.half.x && f.pos.y.abs() <= r.half.y,
                    "left the basin: {:?}",
                    f.pos
                );
            }
        }
    }

    #[test]
    fn the_grid_finds_the_same_neighbours_as_all_pairs() {
        let all = rules(100_000);
        let grid = rules(0);
        let start = initial(1500, &all);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        step_into(&start, &mut a, &all, 0);
        step_into(&start, &mut b, &grid, 0);
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| x.pos.distance(y.pos).max(x.vel.distance(y.vel)))
            .fold(0.0, f32::max);
        assert!(worst < 1e-5, "grid and all pairs differ by {worst}");
    }

    #[test]
    fn the_grid_sorts_every_fish_into_its_cell() {
        let r = rules(0);
        let fish = initial(3000, &r);
        let g = Grid::build(&fish, &r);
        assert_eq!(g.sorted.len(), 3000);
        let mut seen = vec![false; 3000];
        for c in 0..(g.nx * g.nz) as usize {
            for &i in &g.sorted[g.start[c] as usize..g.start[c + 1] as usize] {
                let (x, z) = cell_of(fish[i as usize].pos, &r, g.nx, g.nz);
                assert_eq!((z * g.nx + x) as usize, c);
                seen[i as usize] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn alignment_makes_a_school_and_the_predator_scatters_it() {
        let r = Rules {
            w_random: 0.05,
            ..rules(10_000)
        };
        let mut s = School::new(150, &r);
        let before = polarisation(&s.fish, 1.5);
        for _ in 0..900 {
            s.step(&r);
        }
        let after = polarisation(&s.fish, 1.5);
        assert!(
            after > before + 0.25 && after > 0.7,
            "polarisation {before} -> {after}"
        );
        // A predator at the school's centre: the fish near it swim away from it.
        let centre = s.fish.iter().map(|f| f.pos).sum::<Vec2>() / s.fish.len() as f32;
        let chased = Rules {
            predator: Some(centre),
            ..r.clone()
        };
        let near: Vec<usize> = s
            .fish
            .iter()
            .enumerate()
            .filter(|(_, f)| f.pos.distance(centre) < 2.0)
            .map(|(i, _)| i)
            .collect();
        let mut free = s.clone();
        for _ in 0..60 {
            s.step(&chased);
            free.step(&r);
        }
        let d_chased: f32 = near.iter().map(|&i| s.fish[i].pos.distance(centre)).sum();
        let d_free: f32 = near
            .iter()
            .map(|&i| free.fish[i].pos.distance(centre))
            .sum();
        assert!(
            !near.is_empty() && d_chased > d_free * 1.2,
            "chased {d_chased} vs free {d_free}"
        );
    }

    #[test]
    fn the_turn_limit_holds() {
        let r = Rules {
            max_turn: 2.0,
            w_predator: 50.0,
            predator: Some(Vec2::ZERO),
            ..rules(10_000)
        };
        let mut s = School::new(100, &r);
        for _ in 0..120 {
            let before = s.fish.clone();
            s.step(&r);
            for (a, b) in before.iter().zip(&s.fish) {
                // A wall bounce reflects the velocity; the turn limit is about steering.
                let reflected = (b.pos.x.abs() - r.half.x).abs() < 1e-6
                    || (b.pos.y.abs() - r.half.y).abs() < 1e-6;
                if !reflected {
                    let turn = a.vel.angle_to(b.vel).abs();
                    assert!(turn <= r.max_turn * r.dt + 1e-4, "turned {turn}");
                }
            }
        }
    }

    #[test]
    fn bad_rules_are_named() {
        let r = Rules {
            sigma_sep: 0.0,
            ..Default::default()
        };
        assert!(r.check().unwrap_err().contains("sigma_sep"));
        let r = Rules {
            w_align: f32::NAN,
            ..Default::default()
        };
        assert!(r.check().unwrap_err().contains("w_align"));
        assert!(Rules::default().check().is_ok());
    }
}
