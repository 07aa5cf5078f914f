//! Stateful emitters in the world: the state (three buffers) stepped on the GPU when there is
//! a renderer and by the CPU reference otherwise, the colliders gathered from the scene
//! (ground planes, [`ParticleCollider`] spheres, the water's height field), drawing straight
//! from the state buffer, and, with `water` on, splashes where particles hit the water.

use super::gpu::{EmitterJob, SimUniform, StatefulGpu, parse_particles, particle_bytes};
use super::stateful::{self, HIT_HEIGHTMAP, Particle, Settings, System};
use super::{ID, ParticlesParams};
use crate::sandbox::SceneCtx;
use crate::sandbox::clock::FixedClock;
use crate::sandbox::gpu_job::ChapterReadback;
use crate::sandbox::gpu_job::data::to_bytes;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::prelude::*;
use bevy::render::gpu_readback::{Readback, ReadbackComplete};
use bevy::render::render_resource::{AsBindGroup, BufferUsages, ShaderType};
use bevy::render::storage::ShaderBuffer;

pub const DRAW_SHADER: &str = "shaders://particles/stateful_draw.wgsl";
/// At most this many splashes a frame from one emitter.
pub const SPLASHES_PER_FRAME: usize = 4;

/// Something particles bounce off: a sphere of this radius at the entity.
#[derive(Component, Debug, Clone, Copy)]
pub struct ParticleCollider {
    pub radius: f32,
}

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default)]
pub struct Look {
    pub color: Vec4,
    pub blur: f32,
    pub width: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct StatefulMaterial {
    #[uniform(0)]
    pub look: Look,
    #[storage(1, read_only, visibility(vertex))]
    pub particles: Handle<ShaderBuffer>,
}

crate::shader_material!(StatefulMaterial, DRAW_SHADER, AlphaMode::Add, None, [Mesh::ATTRIBUTE_POSITION => 0]);

/// A stateful emitter: the nozzle at the entity, its state on the GPU or the CPU.
#[derive(Component)]
pub struct StatefulEmitter {
    pub count: u32,
    /// GPU state: three buffers, the current one, and the heights the height map reads.
    pub buffers: Option<[Handle<ShaderBuffer>; 3]>,
    pub heights: Option<Handle<ShaderBuffer>>,
    pub cur: usize,
    /// CPU state when there is no renderer.
    pub cpu: Option<System>,
    /// Steps so far.
    pub steps: u64,
    /// Steps a frame: 60 a second, at most 4 (its `fixed_steps` fix them for tests).
    pub clock: FixedClock,
    /// Where particles hit the height map, from the last readback or CPU step.
    pub hits: Vec<Vec3>,
    readback: Option<Entity>,
}

/// The particle mesh child of a stateful emitter.
#[derive(Component)]
pub struct EmitterParticles;

fn particle_buffer(data: &[Particle]) -> ShaderBuffer {
    let mut b = ShaderBuffer::new(
        &particle_bytes(data),
        bevy::asset::RenderAssetUsages::RENDER_WORLD,
    );
    b.buffer_description.usage |= BufferUsages::COPY_SRC;
    b
}

pub fn spawn_emitter(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<ParticlesParams>()
        .cloned()
        .unwrap_or_default();
    let n = p.stateful_count;
    let nozzle = ctx.mesh(Cylinder::new(0.15, 0.5).mesh().resolution(16));
    let metal = ctx.color(Color::srgb(0.45, 0.47, 0.5));
    let has_renderer = ctx
        .world
        .get_resource::<Assets<StatefulMaterial>>()
        .is_some()
        && ctx.world.get_resource::<Assets<ShaderBuffer>>().is_some();
    let mut emitter = StatefulEmitter {
        count: n,
        buffers: None,
        heights: None,
        cur: 1,
        cpu: None,
        steps: 0,
        clock: FixedClock::new(1.0 / 60.0, 4),
        hits: Vec::new(),
        readback: None,
    };
    let root = ctx
        .spawn((
            Mesh3d(nozzle),
            MeshMaterial3d(metal),
            Transform::from_translation(at + Vec3::Y * 0.25),
            // Its particles live in the render world: picked by the nozzle, a little larger.
            crate::sandbox::spawn::PickShape::cuboid(Vec3::Y * 0.1, Vec3::new(0.35, 0.4, 0.35)),
            Name::new("particle emitter"),
        ))
        .id();
    if has_renderer {
        let init = stateful::initial(n, p.stateful_lifetime);
        let (buffers, heights) = {
            let mut sb = ctx.world.resource_mut::<Assets<ShaderBuffer>>();
            let b = [
                sb.add(particle_buffer(&init)),
                sb.add(particle_buffer(&init)),
                sb.add(particle_buffer(&init)),
            ];
            let h = sb.add(ShaderBuffer::new(
                &[0u8; 16],
                bevy::asset::RenderAssetUsages::RENDER_WORLD,
            ));
            (b, h)
        };
        let material = ctx
            .world
            .resource_mut::<Assets<StatefulMaterial>>()
            .add(StatefulMaterial {
                look: look(&p),
                particles: buffers[1].clone(),
            });
        let mesh = ctx.mesh(super::fountain::particle_mesh(n));
        let child = ctx
            .world
            .spawn((
                Mesh3d(mesh),
                MeshMaterial3d(material),
                Transform::IDENTITY,
                NoFrustumCulling,
                EmitterParticles,
                bevy::camera::visibility::RenderLayers::layer(
                    crate::sandbox::camera::EFFECTS_LAYER,
                ),
                Name::new("emitter particles"),
            ))
            .id();
        ctx.world.entity_mut(root).add_child(child);
        let rb = ctx
            .world
            .spawn((
                Readback::buffer(buffers[1].clone()),
                ChapterReadback(ID),
                Name::new("emitter readback"),
            ))
            .observe(read_hits(root))
            .id();
        ctx.world.entity_mut(root).add_child(rb);
        emitter.buffers = Some(buffers);
        emitter.heights = Some(heights);
        emitter.readback = Some(rb);
    } else {
        emitter.cpu = Some(System::new(n, p.stateful_lifetime));
    }
    ctx.world.entity_mut(root).insert(emitter);
    root
}

fn read_hits(emitter: Entity) -> impl Fn(On<ReadbackComplete>, Query<&mut StatefulEmitter>) {
    move |ev: On<ReadbackComplete>, mut q: Query<&mut StatefulEmitter>| {
        let Ok(mut e) = q.get_mut(emitter) else {
            return;
        };
        let hits: Vec<Vec3> = parse_particles(&ev.data)
            .iter()
            .filter(|p| p.generation & HIT_HEIGHTMAP != 0 && p.age >= 0.0)
            .map(|p| p.pos)
            .take(SPLASHES_PER_FRAME)
            .collect();
        e.hits = hits;
    }
}

fn look(p: &ParticlesParams) -> Look {
    let c = LinearRgba::from(p.stateful_color);
    Look {
        color: Vec4::new(c.red, c.green, c.blue, p.alpha * 2.0),
        blur: p.blur,
        width: p.width * 1.5,
        _pad0: 0.0,
        _pad1: 0.0,
    }
}

/// The simulation settings for an emitter at `origin`, with the scene's colliders.
pub fn settings(
    p: &ParticlesParams,
    origin: Vec3,
    planes: Vec<Vec4>,
    spheres: Vec<Vec4>,
    heightmap: Option<stateful::HeightMap>,
) -> Settings {
    Settings {
        integrator: if p.verlet {
            stateful::Integrator::Verlet
        } else {
            stateful::Integrator::Euler
        },
        dt: 1.0 / 60.0,
        gravity: Vec3::new(0.0, -p.gravity, 0.0),
        drag: p.drag,
        friction: p.friction,
        restitution: p.restitution,
        lifetime: p.stateful_lifetime,
        origin,
        direction: Vec3::new(p.jet_tilt.sin(), p.jet_tilt.cos(), 0.0),
        spread: p.spread,
        speed: p.jet_speed,
        speed_jitter: p.speed_jitter,
        planes,
        spheres,
        heightmap,
    }
}

/// The scene's colliders for an emitter at `at`: every ground as a plane, [`ParticleCollider`]
/// spheres, and the surface under it from the core's height fields (the water in the pool, the
/// terrain, the voxel caves' top: whichever is highest there), so a fountain on the terrain and
/// one in the pool each collide with what is under them.
#[allow(clippy::type_complexity)]
pub fn colliders(
    world: &mut World,
    at: Vec3,
) -> (Vec<Vec4>, Vec<Vec4>, Option<stateful::HeightMap>) {
    let mut planes = Vec::new();
    let mut q = world.query_filtered::<&GlobalTransform, With<crate::sandbox::scene::Ground>>();
    for t in q.iter(world) {
        planes.push(Vec4::new(0.0, 1.0, 0.0, -t.translation().y));
    }
    let mut q = world.query::<(&GlobalTransform, &ParticleCollider)>();
    let spheres = q
        .iter(world)
        .map(|(t, c)| t.translation().extend(c.radius))
        .collect();
    let heightmap = world
        .get_resource::<crate::sandbox::HeightFields>()
        .and_then(|f| f.under(at.x, at.z))
        .map(|(_, f)| f.clone());
    (planes, spheres, heightmap)
}

/// Steps every emitter (CPU, or fills the GPU jobs), keeps the draw material on the current
/// buffer, and sends splashes where particles hit the water.
pub(super) fn step_emitters(world: &mut World) {
    // Nothing to do without emitters (and the colliders copy the water's heights).
    if world
        .query::<&StatefulEmitter>()
        .iter(world)
        .next()
        .is_none()
    {
        return;
    }
    let p = world.resource::<ParticlesParams>().clone();
    let dt = world.resource::<Time>().delta_secs();
    let mut jobs = Vec::new();
    let mut splashes: Vec<Vec3> = Vec::new();
    let origins: Vec<(Entity, Vec3)> = world
        .query::<(Entity, &GlobalTransform, &StatefulEmitter)>()
        .iter(world)
        .map(|(e, gt, _)| (e, gt.translation()))
        .collect();
    let colliders_of: std::collections::HashMap<Entity, _> = origins
        .into_iter()
        .map(|(e, at)| (e, colliders(world, at)))
        .collect();
    let mut q = world.query::<(Entity, &GlobalTransform, &Transform, &mut StatefulEmitter)>();
    let mut updates = Vec::new();
    for (entity, gt, t, mut e) in q.iter_mut(world) {
        // Just spawned: its global transform is not propagated yet, so the nozzle is unknown.
        if *gt == GlobalTransform::IDENTITY && *t != Transform::IDENTITY {
            continue;
        }
        let origin = gt.translation() + Vec3::Y * 0.25;
        let (planes, spheres, heightmap) = colliders_of.get(&entity).cloned().unwrap_or_default();
        let s = settings(&p, origin, planes, spheres, heightmap.clone());
        e.clock.step = s.dt;
        let steps = e.clock.advance(dt);
        e.steps += steps as u64;
        if let Some(sys) = e.cpu.as_mut() {
            for _ in 0..steps {
                sys.step(&s);
            }
            let hits: Vec<Vec3> = sys
                .current()
                .iter()
                .filter(|q| q.generation & HIT_HEIGHTMAP != 0 && q.age >= 0.0)
                .map(|q| q.pos)
                .take(SPLASHES_PER_FRAME)
                .collect();
            e.hits = hits;
        }
        if let (Some(buffers), Some(heights)) = (e.buffers.clone(), e.heights.clone()) {
            jobs.push(EmitterJob {
                buffers: buffers.clone(),
                heights: heights.clone(),
                sim: SimUniform::new(&s, e.count),
                cur: e.cur,
                steps,
            });
            e.cur = (e.cur + steps as usize) % 3;
            // The height map's data for this emitter's collider.
            let height_bytes: Vec<u8> = heightmap
                .as_ref()
                .map(|h| to_bytes(&h.heights))
                .unwrap_or_else(|| to_bytes(&[0f32; 4]));
            updates.push((
                entity,
                buffers[e.cur].clone(),
                heights,
                e.readback,
                height_bytes,
            ));
        }
        splashes.extend(e.hits.iter().copied());
    }
    if let Some(mut gpu) = world.get_resource_mut::<StatefulGpu>() {
        gpu.jobs = jobs;
    }
    // The height map's data, and the current buffer for drawing and reading back.
    for (entity, current, heights, readback, height_bytes) in updates {
        if let Some(mut sb) = world.get_resource_mut::<Assets<ShaderBuffer>>()
            && let Some(mut b) = sb.get_mut(&heights)
        {
            b.data = Some(height_bytes);
        }
        if let Some(rb) = readback {
            world
                .entity_mut(rb)
                .insert(Readback::buffer(current.clone()));
        }
        let children: Vec<Entity> = world
            .get::<Children>(entity)
            .map(|c| c.iter().collect())
            .unwrap_or_default();
        for c in children {
            let Some(m) = world
                .get::<MeshMaterial3d<StatefulMaterial>>(c)
                .map(|m| m.0.clone())
            else {
                continue;
            };
            if let Some(mut mats) = world.get_resource_mut::<Assets<StatefulMaterial>>()
                && let Some(mut mat) = mats.get_mut(&m)
            {
                mat.particles = current.clone();
                mat.look = look(&p);
            }
        }
    }
    // Hits on a liquid surface disturb it (whoever simulates it takes the core's splashes).
    for at in splashes {
        let liquid = world
            .get_resource::<crate::sandbox::HeightFields>()
            .is_some_and(|f| {
                f.under(at.x, at.z)
                    .is_some_and(|(source, _)| f.is_liquid(source))
            });
        if liquid {
            world.write_message(crate::sandbox::Splash {
                at,
                radius: 0.12,
                height: -0.02,
            });
        }
    }
    let _ = ID;
}
