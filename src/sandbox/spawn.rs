//! The spawn palette, selection, moving and deleting.
//!
//! Everything goes through plain functions on the world ([`spawn_at`], [`pick`], [`select`],
//! [`move_selected_to`], [`delete_selected`]) so the window's mouse handling, the tests and any
//! chapter use the same paths.

use super::pick::{self, RayHit};
use super::registry::{Registry, SpawnableDef};
use super::scene::{SceneCtx, SceneEntity};
use bevy::prelude::*;

/// Marks a root entity that was spawned from the palette; such entities can be selected.
#[derive(Component, Debug, Clone)]
pub struct Spawned {
    pub kind: &'static str,
}

/// The selected spawned entity, if any.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq)]
pub struct Selection(pub Option<Entity>);

/// The palette entry that the next click in the world places, if any.
#[derive(Resource, Default, Debug, Clone)]
pub struct Palette {
    pub armed: Option<&'static str>,
}

/// Asks for a spawnable to be placed at a point; handled in the next update.
#[derive(Message, Debug, Clone)]
pub struct SpawnRequest {
    pub id: String,
    pub at: Vec3,
}

/// Spawns a registered spawnable at `at`; it becomes the selection.
pub fn spawn_at(world: &mut World, id: &str, at: Vec3) -> Result<Entity, String> {
    let (spawn, group, kind) = {
        let registry = world.resource::<Registry>();
        let Some(SpawnableDef {
            spawn,
            group,
            id: kind,
            ..
        }) = registry.spawnable(id)
        else {
            let known: Vec<_> = registry.spawnables.iter().map(|s| s.id).collect();
            return Err(format!(
                "unknown spawnable '{id}'; known: {}",
                known.join(", ")
            ));
        };
        if !registry.is_enabled(group) {
            return Err(format!(
                "cannot spawn '{id}': plugin '{group}' is switched off"
            ));
        }
        (*spawn, *group, *kind)
    };
    let mut ctx = SceneCtx::new(world, group);
    let entity = spawn(&mut ctx, at);
    world
        .entity_mut(entity)
        .insert((Spawned { kind }, SceneEntity));
    world.insert_resource(Selection(Some(entity)));
    Ok(entity)
}

/// Spawns a registered spawnable as part of the scene being built, if it exists and its plugin
/// is on (a scene can offer other chapters' objects without depending on their features).
pub fn spawn_into_scene(ctx: &mut SceneCtx, id: &str, at: Vec3) -> Option<Entity> {
    let (spawn, group) = {
        let registry = ctx.world.resource::<Registry>();
        let def = registry.spawnable(id)?;
        if !registry.is_enabled(def.group) {
            return None;
        }
        (def.spawn, def.group)
    };
    let mut inner = SceneCtx::new(ctx.world, group);
    let entity = spawn(&mut inner, at);
    ctx.world.entity_mut(entity).insert(SceneEntity);
    Some(entity)
}

pub(crate) fn handle_spawn_requests(world: &mut World) {
    let requests: Vec<SpawnRequest> = world
        .resource_mut::<Messages<SpawnRequest>>()
        .drain()
        .collect();
    for r in requests {
        if let Err(e) = spawn_at(world, &r.id, r.at) {
            warn!("{e}");
            super::toast::push(world, e);
        }
    }
}

/// What a pick found: the entity whose mesh was hit, the spawned root it belongs to (if any),
/// and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pick {
    pub entity: Entity,
    pub spawned_root: Option<Entity>,
    pub point: Vec3,
    pub normal: Vec3,
}

/// Boxes to pick an entity by, in the entity's own space (each its min and max corner). An
/// entity with them is picked by them instead of by its mesh: a chapter gives them to whatever
/// a person should be able to click whose mesh is kept only in the render world (a particle
/// system, a school of fish, a figure posed in the vertex shader), or whose drawn shape is far
/// from its mesh (billboards whose corners the vertex shader spreads from their feet).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct PickShape {
    pub boxes: Vec<[Vec3; 2]>,
}

impl PickShape {
    /// One box of half size `half` about `centre`.
    pub fn cuboid(centre: Vec3, half: Vec3) -> Self {
        let half = half.abs();
        Self {
            boxes: vec![[centre - half, centre + half]],
        }
    }

    /// One box from its corners.
    pub fn between(min: Vec3, max: Vec3) -> Self {
        Self {
            boxes: vec![[min.min(max), min.max(max)]],
        }
    }

    /// The middle of all its boxes, in the entity's space.
    pub fn centre(&self) -> Vec3 {
        let (lo, hi) = self.boxes.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), [a, b]| (lo.min(*a), hi.max(*b)),
        );
        if lo.cmple(hi).all() {
            0.5 * (lo + hi)
        } else {
            Vec3::ZERO
        }
    }

    /// The nearest box a ray enters, in world space.
    pub fn ray_cast(
        &self,
        origin: Vec3,
        dir: Vec3,
        to_world: &bevy::math::Affine3A,
    ) -> Option<RayHit> {
        self.boxes
            .iter()
            .filter_map(|[min, max]| pick::ray_box_world(origin, dir, to_world, *min, *max))
            .min_by(|a, b| a.t.total_cmp(&b.t))
    }
}

/// Casts a ray against every visible pick shape and every visible mesh whose vertices the main
/// world still holds and, failing that, the ground plane y = 0 (then `entity` is
/// `Entity::PLACEHOLDER`). A mesh kept only in the render world (its data gone to the GPU) is
/// never read: its entity is picked by its [`PickShape`], or not at all.
pub fn pick(world: &mut World, origin: Vec3, dir: Vec3) -> Option<Pick> {
    let dir = dir.normalize_or_zero();
    if dir == Vec3::ZERO {
        return None;
    }
    let mut best: Option<(Entity, RayHit)> = None;
    {
        let mut q = world.query_filtered::<(
            Entity,
            Option<&Mesh3d>,
            Option<&PickShape>,
            &GlobalTransform,
            Option<&InheritedVisibility>,
        ), Or<(With<Mesh3d>, With<PickShape>)>>();
        let meshes = world.resource::<Assets<Mesh>>();
        for (entity, mesh3d, shape, gt, vis) in q.iter(world) {
            if vis.is_some_and(|v| !v.get()) {
                continue;
            }
            let hit = match (shape, mesh3d) {
                (Some(s), _) => s.ray_cast(origin, dir, &gt.affine()),
                (None, Some(m)) => meshes
                    .get(&m.0)
                    .and_then(|mesh| ray_cast_mesh(origin, dir, mesh, &gt.affine())),
                (None, None) => None,
            };
            let Some(hit) = hit else {
                continue;
            };
            if best.is_none_or(|(_, b)| hit.t < b.t) {
                best = Some((entity, hit));
            }
        }
    }
    match best {
        Some((entity, hit)) => Some(Pick {
            entity,
            spawned_root: spawned_root_of(world, entity),
            point: origin + dir * hit.t,
            normal: hit.normal,
        }),
        None => pick::ray_plane_y(origin, dir, 0.0).map(|t| Pick {
            entity: Entity::PLACEHOLDER,
            spawned_root: None,
            point: origin + dir * t,
            normal: Vec3::Y,
        }),
    }
}

/// A ray against a mesh's triangles, if the main world still has them: `None` for a mesh whose
/// data went to the render world (Bevy's `attribute` and `indices` panic on such a mesh; the
/// `try_` forms say so instead).
fn ray_cast_mesh(
    origin: Vec3,
    dir: Vec3,
    mesh: &Mesh,
    to_world: &bevy::math::Affine3A,
) -> Option<RayHit> {
    if mesh.primitive_topology() != bevy::mesh::PrimitiveTopology::TriangleList {
        return None;
    }
    let positions = mesh
        .try_attribute(Mesh::ATTRIBUTE_POSITION)
        .ok()?
        .as_float3()?;
    let aabb = bevy::camera::primitives::MeshAabb::compute_aabb(mesh)?;
    let bounds = (Vec3::from(aabb.min()), Vec3::from(aabb.max()));
    let indices: Option<Vec<u32>> = mesh
        .try_indices_option()
        .ok()?
        .map(|i| i.iter().map(|x| x as u32).collect());
    pick::ray_mesh_world(origin, dir, to_world, bounds, positions, indices.as_deref())
}

/// Walks up the hierarchy to the entity that carries [`Spawned`].
pub fn spawned_root_of(world: &World, mut entity: Entity) -> Option<Entity> {
    loop {
        let e = world.get_entity(entity).ok()?;
        if e.contains::<Spawned>() {
            return Some(entity);
        }
        entity = e.get::<ChildOf>()?.parent();
    }
}

/// Selects what the ray hits, if it is a spawned thing; otherwise clears the selection.
pub fn select(world: &mut World, origin: Vec3, dir: Vec3) -> Option<Entity> {
    let chosen = pick(world, origin, dir).and_then(|p| p.spawned_root);
    world.insert_resource(Selection(chosen));
    chosen
}

/// Moves the selected entity so that its origin is at `to`.
pub fn move_selected_to(world: &mut World, to: Vec3) -> bool {
    let Some(e) = world.resource::<Selection>().0 else {
        return false;
    };
    match world.get_mut::<Transform>(e) {
        Some(mut t) => {
            t.translation = to;
            true
        }
        None => false,
    }
}

/// Despawns the selected entity and its children.
pub fn delete_selected(world: &mut World) -> Option<Entity> {
    let e = world.resource_mut::<Selection>().0.take()?;
    let ok = world.get_entity_mut(e).map(|e| e.despawn()).is_ok();
    ok.then_some(e)
}

/// Clears a selection whose entity is gone.
pub(crate) fn prune_selection(mut selection: ResMut<Selection>, exists: Query<(), With<Spawned>>) {
    if let Some(e) = selection.0
        && exists.get(e).is_err()
    {
        selection.0 = None;
    }
}

// --- the core's own spawnables ------------------------------------------------------------

/// The core's spawnables: (id, label, spawn).
pub(crate) fn core_spawnables() -> [(&'static str, &'static str, super::registry::SpawnFn); 4] {
    [
        ("sphere", "Sphere", spawn_sphere),
        ("cube", "Cube", spawn_cube),
        ("torus", "Torus", spawn_torus),
        ("light", "Point light", spawn_light),
    ]
}

/// A pleasant colour that changes with every spawn, so neighbours differ.
fn next_color(world: &mut World) -> Color {
    let n = world.query::<&Spawned>().iter(world).count() as f32;
    Color::hsl((n * 137.5 + 20.0) % 360.0, 0.55, 0.55)
}

fn spawn_sphere(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let color = next_color(ctx.world);
    let mesh = ctx.mesh(Sphere::new(0.5).mesh().ico(4).unwrap());
    let mat = ctx.color(color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at + Vec3::Y * 0.5),
    ))
    .id()
}

fn spawn_cube(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let color = next_color(ctx.world);
    let mesh = ctx.mesh(Cuboid::new(1.0, 1.0, 1.0));
    let mat = ctx.color(color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at + Vec3::Y * 0.5),
    ))
    .id()
}

fn spawn_torus(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let color = next_color(ctx.world);
    let mesh = ctx.mesh(Torus::new(0.3, 0.7));
    let mat = ctx.color(color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at + Vec3::Y * 0.2),
    ))
    .id()
}

fn spawn_light(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let mesh = ctx.mesh(Sphere::new(0.12).mesh().ico(2).unwrap());
    let mat = ctx.material(StandardMaterial {
        base_color: Color::WHITE,
        emissive: LinearRgba::rgb(8.0, 7.0, 5.0),
        ..default()
    });
    ctx.spawn((
        PointLight {
            intensity: 400_000.0,
            range: 30.0,
            shadow_maps_enabled: true,
            color: Color::srgb(1.0, 0.9, 0.75),
            ..default()
        },
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at + Vec3::Y * 2.0),
    ))
    .id()
}
