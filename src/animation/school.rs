//! Schools of fish in the world: the state in two GPU buffers stepped by the compute passes of
//! [`super::boids_gpu`] when there is a renderer, by the CPU reference [`super::boids`]
//! otherwise; the cursor over the basin as the predator; the draw mesh and material.

use super::boids::{self, Fish, Rules};
use super::boids_gpu::{BoidsGpu, SchoolJob, fish_bytes};
use super::fish::{self, FishLook};
use super::fish_draw::FishInstances;
use super::{AnimationParams, ID};
use crate::sandbox::SceneCtx;
use crate::sandbox::clock::FixedClock;
use bevy::asset::RenderAssetUsages;
use bevy::camera::primitives::Aabb;
use bevy::camera::visibility::NoAutoAabb;
use bevy::prelude::*;
use bevy::render::render_resource::BufferUsages;
use bevy::render::storage::ShaderBuffer;

/// A school: its basin (centre and half extents in x, z, at height `depth`) and its state.
#[derive(Component)]
pub struct FishSchool {
    pub count: u32,
    pub centre: Vec2,
    pub half: Vec2,
    pub depth: f32,
    pub seed: u32,
    /// GPU state: two buffers, `cur` the one that holds the latest step; the grid's buffers.
    pub state: Option<[Handle<ShaderBuffer>; 2]>,
    pub grid: Option<[Handle<ShaderBuffer>; 4]>,
    pub grid_cells: u32,
    pub cur: usize,
    /// CPU state when there is no renderer.
    pub cpu: Option<boids::School>,
    pub steps: u32,
    /// Steps a frame: [`STEP`] seconds each, at most 4 (its `fixed_steps` fix them for tests).
    pub clock: FixedClock,
}

/// The length of a step of the school, seconds.
pub const STEP: f32 = 1.0 / 60.0;

impl FishSchool {
    /// A school with no state: a basin for checking rules.
    pub fn probe() -> Self {
        Self {
            count: 0,
            centre: Vec2::ZERO,
            half: Vec2::splat(8.0),
            depth: 0.0,
            seed: 1,
            state: None,
            grid: None,
            grid_cells: 0,
            cur: 0,
            cpu: None,
            steps: 0,
            clock: FixedClock::new(STEP, 4),
        }
    }
}

/// The school's draw child.
#[derive(Component)]
pub struct SchoolFish;

/// Where the predator is: the cursor on the fish's plane, or set by a test.
#[derive(Resource, Default, Debug, Clone, Copy)]
pub struct FishPredator {
    pub at: Option<Vec3>,
}

/// The rules for a school from the panel's values.
pub fn rules(p: &AnimationParams, s: &FishSchool, predator: Option<Vec3>, dt: f32) -> Rules {
    Rules {
        dt,
        speed: p.fish_speed,
        sigma_sep: p.sigma_separation,
        sigma_align: p.sigma_alignment,
        sigma_coh: p.sigma_cohesion,
        sigma_wall: p.sigma_wall,
        sigma_predator: p.sigma_predator,
        w_sep: p.w_separation,
        w_align: p.w_alignment,
        w_coh: p.w_cohesion,
        w_wall: p.w_wall,
        w_predator: if p.chase { p.w_predator } else { 0.0 },
        w_random: p.w_random,
        inertia: p.inertia,
        max_turn: if p.turn_limit { p.max_turn } else { 0.0 },
        reach: p.reach,
        centre: s.centre,
        half: s.half,
        predator: predator.filter(|_| p.chase).map(|q| Vec2::new(q.x, q.z)),
        seed: s.seed,
        grid_above: p.grid_above.min(super::boids::MAX_ALL_PAIRS),
    }
}

fn storage(bytes: &[u8], state: bool) -> ShaderBuffer {
    let mut b = ShaderBuffer::new(bytes, RenderAssetUsages::RENDER_WORLD);
    if state {
        // Read back by tests, and bound as the instanced draw's per-instance vertex buffer.
        b.buffer_description.usage |= BufferUsages::COPY_SRC | BufferUsages::VERTEX;
    }
    b
}

fn grid_buffers(
    sb: &mut Assets<ShaderBuffer>,
    count: u32,
    cells: u32,
) -> [Handle<ShaderBuffer>; 4] {
    let zeros = |n: u32| vec![0u8; 4 * n.max(1) as usize];
    [
        sb.add(storage(&zeros(cells + 1), false)),
        sb.add(storage(&zeros(cells + 1), false)),
        sb.add(storage(&zeros(count), false)),
        sb.add(storage(&zeros(count), false)),
    ]
}

fn look(p: &AnimationParams, time: f32, depth: f32) -> FishLook {
    let c = LinearRgba::from(p.fish_color);
    let b = LinearRgba::from(p.belly_color);
    FishLook {
        color: Vec4::new(c.red, c.green, c.blue, 1.0),
        belly: Vec4::new(b.red, b.green, b.blue, 1.0),
        light: Vec3::new(0.3, 1.0, 0.4).normalize().extend(0.0),
        time,
        size: p.fish_size,
        depth,
        wag_amplitude: p.wag_amplitude,
        wag_frequency: p.wag_frequency,
        wag_waves: p.wag_waves,
        wag_start: p.wag_start,
        _pad: 0,
    }
}

/// Gives a school its state for `count` fish (new buffers, mesh and CPU state).
pub fn fill(world: &mut World, entity: Entity, count: u32) {
    let p = world.resource::<AnimationParams>().clone();
    let Some(mut s) = world.get_mut::<FishSchool>(entity) else {
        return;
    };
    s.count = count;
    s.steps = 0;
    s.cur = 0;
    s.clock.reset();
    let r = rules(&p, &s, None, STEP);
    let init = boids::initial(count, &r);
    let (nx, nz) = r.cells();
    let depth = s.depth;
    // BoidsGpu exists only with a renderer (its plugin is added with the render app).
    let renderer = world.contains_resource::<super::boids_gpu::BoidsGpu>()
        && world.get_resource::<Assets<ShaderBuffer>>().is_some();
    // Drop the old draw child.
    let children: Vec<Entity> = world
        .get::<Children>(entity)
        .map(|c| c.iter().collect())
        .unwrap_or_default();
    for c in children {
        if world.get::<SchoolFish>(c).is_some() {
            world.despawn(c);
        }
    }
    if !renderer {
        let mut s = world.get_mut::<FishSchool>(entity).unwrap();
        s.cpu = Some(boids::School::new(count, &r));
        return;
    }
    let t = fish::template();
    let (state, grid) = {
        let mut sb = world.resource_mut::<Assets<ShaderBuffer>>();
        let bytes = fish_bytes(&init);
        let state = [sb.add(storage(&bytes, true)), sb.add(storage(&bytes, true))];
        let grid = grid_buffers(&mut sb, count, nx * nz);
        (state, grid)
    };
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(fish::template_mesh(&t));
    let instances = FishInstances {
        state: state[0].clone(),
        count,
        look: look(&p, 0.0, depth),
    };
    // Drawn by our instanced draw only (not by a material, and not into the G-buffer).
    let child = world
        .spawn((
            Mesh3d(mesh),
            instances,
            Transform::IDENTITY,
            // Culled by the basin the fish swim in (`fit_bounds`), not by the one fish of the
            // template: a camera that cannot see the basin draws none of them.
            NoAutoAabb,
            Aabb::default(),
            SchoolFish,
            crate::sandbox::ForwardOnly,
            Name::new("fish"),
        ))
        .id();
    world.entity_mut(entity).add_child(child);
    let mut s = world.get_mut::<FishSchool>(entity).unwrap();
    s.state = Some(state);
    s.grid = Some(grid);
    s.grid_cells = nx * nz;
    s.cpu = None;
}

/// The box the school's fish can be in, in its draw child's space (the school's own): the
/// basin grown by a fish length and a metre, a fish length high about its depth. Kept in step
/// with the basin and `animation.fish_size`, so Bevy culls the school for each camera that
/// cannot see it (a view away from the pool, a mirror's rectangle beside it).
pub fn fit_bounds(
    params: Res<AnimationParams>,
    schools: Query<(&FishSchool, &GlobalTransform, &Children)>,
    mut fish: Query<&mut Aabb, With<SchoolFish>>,
) {
    for (school, at, children) in &schools {
        let reach = params.fish_size + 1.0;
        let world = Aabb::from_min_max(
            Vec3::new(
                school.centre.x - school.half.x - reach,
                school.depth - params.fish_size,
                school.centre.y - school.half.y - reach,
            ),
            Vec3::new(
                school.centre.x + school.half.x + reach,
                school.depth + params.fish_size,
                school.centre.y + school.half.y + reach,
            ),
        );
        let local = Aabb {
            center: at.affine().inverse().transform_point3a(world.center),
            half_extents: world.half_extents,
        };
        for c in children.iter() {
            if let Ok(mut aabb) = fish.get_mut(c)
                && *aabb != local
            {
                *aabb = local;
            }
        }
    }
}

/// A school whose root was moved (dragged in the window) swims in its basin's new place: the
/// basin's centre follows the root.
pub fn follow_moves(mut schools: Query<(&mut FishSchool, &Transform), Changed<Transform>>) {
    for (mut school, t) in &mut schools {
        let at = Vec2::new(t.translation.x, t.translation.z);
        if at.distance(school.centre) > 1e-4 {
            school.centre = at;
        }
    }
}

/// Spawns a school in a basin centred at `at` (its fish at height `depth`). With `walls`, the
/// basin is drawn: a floor and four low walls.
pub fn spawn_school_in(
    ctx: &mut SceneCtx,
    centre: Vec3,
    half: Vec2,
    depth: f32,
    walls: bool,
) -> Entity {
    let p = ctx
        .world
        .get_resource::<AnimationParams>()
        .cloned()
        .unwrap_or_default();
    let seed = ctx.world.query::<&FishSchool>().iter(ctx.world).count() as u32 + 1;
    let school = FishSchool {
        centre: Vec2::new(centre.x, centre.z),
        half,
        depth,
        seed,
        ..FishSchool::probe()
    };
    // The fish live in the render world: the school is picked by the layer they swim in, the
    // basin's square a fish length (and a little) above and below their depth.
    let reach = p.fish_size + 0.3;
    let shape = crate::sandbox::spawn::PickShape::cuboid(
        Vec3::new(0.0, depth - centre.y, 0.0),
        Vec3::new(half.x, reach, half.y),
    );
    let root = ctx
        .spawn((
            school,
            shape,
            Transform::from_translation(centre),
            Visibility::default(),
            Name::new("fish school"),
        ))
        .id();
    if walls {
        let floor_y = depth - centre.y - 0.6;
        let sand = ctx.color(Color::srgb(0.62, 0.58, 0.45));
        let stone = ctx.color(Color::srgb(0.45, 0.5, 0.55));
        let floor = ctx.mesh(Cuboid::new(half.x * 2.0 + 0.6, 0.1, half.y * 2.0 + 0.6));
        let long = ctx.mesh(Cuboid::new(half.x * 2.0 + 0.6, 1.0, 0.3));
        let short = ctx.mesh(Cuboid::new(0.3, 1.0, half.y * 2.0));
        let parts = [
            (floor, sand, Vec3::new(0.0, floor_y, 0.0)),
            (
                long.clone(),
                stone.clone(),
                Vec3::new(0.0, floor_y + 0.5, half.y + 0.15),
            ),
            (
                long,
                stone.clone(),
                Vec3::new(0.0, floor_y + 0.5, -half.y - 0.15),
            ),
            (
                short.clone(),
                stone.clone(),
                Vec3::new(half.x + 0.15, floor_y + 0.5, 0.0),
            ),
            (short, stone, Vec3::new(-half.x - 0.15, floor_y + 0.5, 0.0)),
        ];
        for (mesh, mat, at) in parts {
            let e = ctx
                .world
                .spawn((
                    Mesh3d(mesh),
                    MeshMaterial3d(mat),
                    Transform::from_translation(at),
                    Name::new("basin"),
                ))
                .id();
            ctx.world.entity_mut(root).add_child(e);
        }
    }
    fill(ctx.world, root, p.fish_count);
    root
}

/// Where a school placed at `at` swims when a liquid surface is published there (the core's
/// height fields): the liquid's square less a margin, and half way between its level and the
/// floor below it. `None` on dry land.
pub fn liquid_basin(fields: &crate::sandbox::HeightFields, at: Vec3) -> Option<(Vec3, Vec2, f32)> {
    let (source, field) = fields.under(at.x, at.z)?;
    if !fields.is_liquid(source) {
        return None;
    }
    let level = field.level;
    let floor = fields
        .floor_below(at.x, at.z, level - 0.05)
        .unwrap_or(level - 2.0);
    let half = Vec2::splat((field.size / 2.0 - 0.4).max(0.5));
    Some((
        Vec3::new(field.centre.x, 0.0, field.centre.y),
        half,
        0.5 * (level + floor),
    ))
}

/// The palette's school: in the water when placed on a liquid surface (the pool, with `water`
/// on), else in a basin of its own.
pub fn spawn_school(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let basin = ctx
        .world
        .get_resource::<crate::sandbox::HeightFields>()
        .and_then(|f| liquid_basin(f, at));
    if let Some((centre, half, depth)) = basin {
        return spawn_school_in(ctx, centre, half, depth, false);
    }
    let p = ctx
        .world
        .get_resource::<AnimationParams>()
        .cloned()
        .unwrap_or_default();
    let half = Vec2::new(p.basin_x, p.basin_z) / 2.0;
    spawn_school_in(ctx, at + Vec3::Y * 0.6, half, at.y + 0.6, true)
}

/// The cursor on the fish's plane, when a window shows it and it is not over the panel.
pub(super) fn track_predator(world: &mut World) {
    let has_window = world
        .query_filtered::<(), With<bevy::window::PrimaryWindow>>()
        .iter(world)
        .next()
        .is_some();
    if !has_window {
        return;
    }
    let depth = world
        .query::<&FishSchool>()
        .iter(world)
        .next()
        .map(|s| s.depth);
    let ray = crate::sandbox::input::cursor_ray(world);
    let blocked = world
        .resource::<crate::sandbox::input::PointerState>()
        .blocks(ray.map(|(c, _)| c));
    let at = match (depth, ray) {
        (Some(y), Some((_, ray))) if !blocked && ray.direction.y.abs() > 1e-4 => {
            let t = (y - ray.origin.y) / ray.direction.y;
            (t > 0.0).then(|| ray.origin + *ray.direction * t)
        }
        _ => None,
    };
    world.resource_mut::<FishPredator>().at = at;
}

/// A red ring where the predator is.
pub(super) fn draw_predator(
    predator: Res<FishPredator>,
    params: Res<AnimationParams>,
    schools: Query<&FishSchool>,
    mut gizmos: Gizmos,
) {
    let Some(at) = predator.at else { return };
    if !params.chase {
        return;
    }
    for s in &schools {
        let d = Vec2::new(at.x, at.z) - s.centre;
        if d.x.abs() <= s.half.x + 1.0 && d.y.abs() <= s.half.y + 1.0 {
            gizmos.circle(
                Isometry3d::new(at, Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
                params.sigma_predator,
                Color::srgb(0.9, 0.2, 0.15),
            );
        }
    }
}

/// New counts refill the schools; a changed σ or reach that needs more grid cells gets new
/// grid buffers.
pub(super) fn resize_schools(world: &mut World) {
    let p = world.resource::<AnimationParams>().clone();
    let mut q = world.query::<(Entity, &FishSchool)>();
    let todo: Vec<(Entity, bool, u32)> = q
        .iter(world)
        .map(|(e, s)| {
            let (nx, nz) = rules(&p, s, None, 1.0 / 60.0).cells();
            (e, s.count != p.fish_count, nx * nz)
        })
        .collect();
    for (e, recount, cells) in todo {
        if recount {
            fill(world, e, p.fish_count);
            continue;
        }
        let need = world
            .get::<FishSchool>(e)
            .is_some_and(|s| s.grid.is_some() && s.grid_cells < cells);
        if need {
            let count = world.get::<FishSchool>(e).unwrap().count;
            let grid = grid_buffers(
                &mut world.resource_mut::<Assets<ShaderBuffer>>(),
                count,
                cells,
            );
            let mut s = world.get_mut::<FishSchool>(e).unwrap();
            s.grid = Some(grid);
            s.grid_cells = cells;
        }
    }
}

/// Steps every school as its clock says (CPU, or a GPU job) and keeps its draw on the buffer
/// that holds the latest step.
pub(super) fn step_schools(world: &mut World) {
    let p = world.resource::<AnimationParams>().clone();
    let predator = world.resource::<FishPredator>().at;
    let dt = world.resource::<Time>().delta_secs();
    let time = world.resource::<Time>().elapsed_secs_wrapped();
    let mut jobs = Vec::new();
    let mut draws = Vec::new();
    let mut q = world.query::<(Entity, &mut FishSchool)>();
    for (e, mut s) in q.iter_mut(world) {
        s.clock.paused = p.paused;
        let steps = s.clock.advance(dt);
        let r = rules(&p, &s, predator, s.clock.step);
        if let Some(cpu) = s.cpu.as_mut() {
            for _ in 0..steps {
                cpu.step(&r);
            }
        }
        if let (Some(state), Some(grid)) = (s.state.clone(), s.grid.clone()) {
            jobs.push(SchoolJob {
                state: state.clone(),
                grid,
                rules: r,
                count: s.count,
                first_step: s.steps,
                from: s.cur,
                steps,
            });
            s.cur = (s.cur + steps as usize) % 2;
            draws.push((e, state[s.cur].clone(), s.depth));
        }
        s.steps += steps;
    }
    if let Some(mut gpu) = world.get_resource_mut::<BoidsGpu>() {
        gpu.jobs = jobs;
    }
    for (e, current, depth) in draws {
        let children: Vec<Entity> = world
            .get::<Children>(e)
            .map(|c| c.iter().collect())
            .unwrap_or_default();
        for c in children {
            if let Some(mut f) = world.get_mut::<FishInstances>(c) {
                f.state = current.clone();
                f.look = look(&p, time, depth);
            }
        }
    }
    let _ = ID;
}

/// The fish of a school as the CPU holds them (without a renderer).
pub fn cpu_fish(s: &FishSchool) -> Option<&[Fish]> {
    s.cpu.as_ref().map(|c| c.fish.as_slice())
}

#[cfg(test)]
mod limit_tests {
    use super::*;

    #[test]
    fn all_pairs_stop_at_the_limit_whatever_grid_above_says() {
        let p = AnimationParams {
            grid_above: 200_000,
            ..default()
        };
        let r = rules(&p, &FishSchool::probe(), None, STEP);
        assert_eq!(r.grid_above, boids::MAX_ALL_PAIRS);
        let p = AnimationParams {
            grid_above: 1000,
            ..default()
        };
        assert_eq!(rules(&p, &FishSchool::probe(), None, STEP).grid_above, 1000);
    }
}
