//! Scenes: named compositions, built by plain functions through a [`SceneCtx`].
//!
//! Everything a scene builder spawns is marked [`SceneEntity`], so switching scenes despawns
//! exactly the old scene (and whatever the user spawned into it) and nothing the core owns.

use super::camera::{CameraRig, View};
use super::ground::GroundMaterial;
use super::registry::Registry;
use bevy::prelude::*;

/// Marks an entity that belongs to the current scene.
#[derive(Component, Default, Clone, Copy)]
pub struct SceneEntity;

/// Marks an entity as belonging to a chapter: it is hidden while that chapter is off.
#[derive(Component, Clone, Copy, Debug)]
pub struct OwnedBy(pub &'static str);

/// The chapters that hide an entity now: a level of detail not chosen, a chunk not selected,
/// a tree replaced by its impostor (hidden by chapter 13 though chapter 4 owns it), a brush
/// cursor with no tool. Chapters write this, never `Visibility`: the core alone writes the
/// `Visibility` of every entity that has [`OwnedBy`] or `HiddenBy`, hidden while its owner is
/// off or while a chapter that is on hides it. So switching a chapter off and on puts back
/// what every chapter had chosen, and a chapter switched off stops hiding other chapters'
/// entities (the trees come back when chapter 13 is off, and go again when it is on).
#[derive(Component, Clone, Debug, Default, PartialEq, Eq)]
#[require(Visibility)]
pub struct HiddenBy(Vec<&'static str>);

impl HiddenBy {
    /// Hidden by `chapter` from the start.
    pub fn chapter(chapter: &'static str) -> Self {
        Self(vec![chapter])
    }

    /// Does `chapter` hide it?
    pub fn by(&self, chapter: &str) -> bool {
        self.0.contains(&chapter)
    }

    /// The chapters hiding it.
    pub fn chapters(&self) -> &[&'static str] {
        &self.0
    }
}

/// Has `chapter` hide the entity or not; leaves the component unchanged (no change tick) when
/// it already says so.
pub fn set_hidden(hidden: &mut Mut<HiddenBy>, chapter: &'static str, hide: bool) {
    if hidden.by(chapter) == hide {
        return;
    }
    if hide {
        hidden.0.push(chapter);
    } else {
        hidden.0.retain(|c| *c != chapter);
    }
}

/// The scene now loaded.
#[derive(Resource, Default, Debug, Clone)]
pub struct CurrentScene(pub String);

/// Asks for a scene by name; handled at the start of the next update.
#[derive(Message, Debug, Clone)]
pub struct LoadScene(pub String);

/// What a scene builder works with: the world, plus helpers that mark what it spawns.
pub struct SceneCtx<'w> {
    pub world: &'w mut World,
    /// The chapter the builder belongs to; spawned entities get [`OwnedBy`] with it.
    pub group: &'static str,
    /// A view the scene suggests for the camera.
    pub view: Option<View>,
}

impl<'w> SceneCtx<'w> {
    pub fn new(world: &'w mut World, group: &'static str) -> Self {
        Self {
            world,
            group,
            view: None,
        }
    }

    /// Spawns an entity that belongs to the scene (and to the builder's chapter).
    pub fn spawn<B: Bundle>(&mut self, bundle: B) -> EntityWorldMut<'_> {
        let group = self.group;
        let mut e = self.world.spawn(bundle);
        e.insert(SceneEntity);
        if group != super::CORE_GROUP {
            e.insert(OwnedBy(group));
        }
        e
    }

    pub fn mesh(&mut self, mesh: impl Into<Mesh>) -> Handle<Mesh> {
        self.world.resource_mut::<Assets<Mesh>>().add(mesh.into())
    }

    pub fn material(&mut self, material: StandardMaterial) -> Handle<StandardMaterial> {
        self.world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(material)
    }

    pub fn color(&mut self, color: Color) -> Handle<StandardMaterial> {
        self.material(StandardMaterial {
            base_color: color,
            perceptual_roughness: 0.6,
            ..default()
        })
    }

    /// Suggests where the camera looks when this scene loads.
    pub fn set_view(&mut self, view: View) {
        self.view = Some(view);
    }

    /// A ground plane of the given size centred at the origin: the core's grid material when a
    /// renderer is present, a plain material otherwise.
    pub fn ground(&mut self, size: f32) -> Entity {
        let mesh = self.mesh(Plane3d::default().mesh().size(size, size).build());
        let base = StandardMaterial {
            base_color: Color::srgb(0.42, 0.45, 0.40),
            perceptual_roughness: 0.95,
            ..default()
        };

        if let Some(mut grid) = self.world.get_resource_mut::<Assets<GroundMaterial>>() {
            let handle = grid.add(super::ground::ground_material(base));
            self.spawn((Mesh3d(mesh), MeshMaterial3d(handle), Ground))
                .id()
        } else {
            let handle = self.material(base);
            self.spawn((Mesh3d(mesh), MeshMaterial3d(handle), Ground))
                .id()
        }
    }

    /// The sun: a shadow-casting directional light of `lux`, placed by the core's
    /// `sun_elevation` and `sun_azimuth` parameters (which keep steering it afterwards).
    pub fn sun(&mut self, lux: f32) -> Entity {
        let (elevation_deg, azimuth_deg) = self
            .world
            .get_resource::<super::SandboxParams>()
            .map(|p| (p.sun_elevation, p.sun_azimuth))
            .unwrap_or((40.0, 145.0));
        let dir = sun_direction(elevation_deg, azimuth_deg);
        self.spawn((
            DirectionalLight {
                illuminance: lux,
                shadow_maps_enabled: true,
                ..default()
            },
            Transform::from_translation(dir * 50.0).looking_at(Vec3::ZERO, Vec3::Y),
            Sun,
        ))
        .id()
    }
}

/// Marks the ground plane (what the cursor falls back onto).
#[derive(Component)]
pub struct Ground;

/// Marks the scene's sun, which the core's sun parameters steer.
#[derive(Component)]
pub struct Sun;

/// The world's compass: north is -z, east +x, up +y (a right-handed frame seen from above
/// with north at the top). Azimuths are degrees from north, clockwise: 90 is east.
pub const NORTH: Vec3 = Vec3::NEG_Z;
/// East, +x (see [`NORTH`]).
pub const EAST: Vec3 = Vec3::X;

/// Unit vector towards the sun at an elevation above the horizon and an azimuth from north,
/// clockwise (degrees): azimuth 90 is east (+x), 180 south (+z).
pub fn sun_direction(elevation_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    (NORTH * a.cos() + EAST * a.sin()) * e.cos() + Vec3::Y * e.sin()
}

/// Despawns the current scene and builds the named one. Unknown names are reported and change
/// nothing.
pub fn load_scene(world: &mut World, name: &str) -> Result<(), String> {
    let (build, group) = {
        let registry = world.resource::<Registry>();
        let Some(def) = registry.scene(name) else {
            return Err(format!(
                "unknown scene '{name}'; known scenes: {}",
                registry.scene_names().join(", ")
            ));
        };
        (def.build, def.group)
    };
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<SceneEntity>>()
        .iter(world)
        .collect();
    for e in old {
        // Children of scene entities may already be gone with their parent.
        if let Ok(e) = world.get_entity_mut(e) {
            e.despawn();
        }
    }
    world.resource_mut::<Registry>().set_enabled(group, true);
    world.insert_resource(super::spawn::Selection::default());
    // Sites belong to the scene that names them (the `world`).
    world.insert_resource(super::placement::Sites::default());
    let mut ctx = SceneCtx::new(world, group);
    build(&mut ctx);
    let view = ctx.view.unwrap_or_default();
    world.insert_resource(CurrentScene(name.to_string()));
    let mut rigs = world.query::<&mut CameraRig>();
    for mut rig in rigs.iter_mut(world) {
        rig.snap_to(view);
    }
    info!("scene '{name}' loaded");
    Ok(())
}

pub(crate) fn handle_load_requests(world: &mut World) {
    let requests: Vec<LoadScene> = world
        .resource_mut::<Messages<LoadScene>>()
        .drain()
        .collect();
    if let Some(last) = requests.last()
        && let Err(e) = load_scene(world, &last.0)
    {
        error!("{e}");
        super::toast::push(world, e);
    }
}

/// The one writer of chapter entities' `Visibility`: hidden while the entity's chapter
/// ([`OwnedBy`]) is off or while a chapter that is on hides it ([`HiddenBy`]), inherited
/// otherwise. Runs for every such entity when a chapter is switched, else only for those whose
/// `HiddenBy` changed or that are new.
pub(crate) fn apply_visibility(
    registry: Res<Registry>,
    mut entities: ParamSet<(
        Query<
            (Option<&OwnedBy>, Option<&HiddenBy>, &mut Visibility),
            Or<(With<OwnedBy>, With<HiddenBy>)>,
        >,
        Query<
            (Option<&OwnedBy>, Option<&HiddenBy>, &mut Visibility),
            Or<(Changed<HiddenBy>, Added<OwnedBy>)>,
        >,
    )>,
) {
    let apply =
        |(owner, hidden, mut vis): (Option<&OwnedBy>, Option<&HiddenBy>, Mut<Visibility>)| {
            let on = owner.is_none_or(|o| registry.is_enabled(o.0));
            let hidden = hidden.is_some_and(|h| h.0.iter().any(|c| registry.is_enabled(c)));
            let want = if on && !hidden {
                Visibility::Inherited
            } else {
                Visibility::Hidden
            };
            if *vis != want {
                *vis = want;
            }
        };
    // Every such entity only when a chapter was switched; else only those that changed (a
    // forest of plain entities is a million of them, not to be walked every frame).
    if registry.is_changed() {
        entities.p0().iter_mut().for_each(apply);
    } else {
        entities.p1().iter_mut().for_each(apply);
    }
}

// --- the core's own scenes ---------------------------------------------------------------

/// The core's scenes: (name, about, builder).
pub(crate) fn core_scenes() -> [(&'static str, &'static str, super::registry::SceneFn); 3] {
    [
        (
            "default",
            "ground, sun, sky and a few objects to look at",
            build_default,
        ),
        (
            "empty",
            "ground and sun only: a place to spawn into",
            build_empty,
        ),
        (
            "world",
            "every chapter in one place: terrain, forest, caves, the pool with its fountain and fish, the walker, the die, the sky",
            super::world_scene::build_world,
        ),
    ]
}

/// Builds another registered scene's content into the scene being built (`toon` shows the
/// `terrain` scene's hills behind its objects) and returns the entities it spawned; they belong
/// to that scene's chapter. Nothing is built when the scene is not registered in this build or
/// its chapter is switched off, so a scene can offer another chapter's part without depending on it.
pub fn include_scene(ctx: &mut SceneCtx, name: &str) -> Vec<Entity> {
    let (build, group) = {
        let registry = ctx.world.resource::<Registry>();
        match registry.scene(name) {
            Some(def) if registry.is_enabled(def.group) => (def.build, def.group),
            _ => return Vec::new(),
        }
    };
    let before: std::collections::HashSet<Entity> = ctx
        .world
        .query_filtered::<Entity, With<SceneEntity>>()
        .iter(ctx.world)
        .collect();
    let mut inner = SceneCtx::new(ctx.world, group);
    build(&mut inner);
    ctx.world
        .query_filtered::<Entity, With<SceneEntity>>()
        .iter(ctx.world)
        .filter(|e| !before.contains(e))
        .collect()
}

fn build_empty(ctx: &mut SceneCtx) {
    ctx.ground(2000.0);
    ctx.sun(9000.0);
    ctx.set_view(View::default());
}

fn build_default(ctx: &mut SceneCtx) {
    build_empty(ctx);
    let sphere = ctx.mesh(Sphere::new(1.0).mesh().ico(5).unwrap());
    let cube = ctx.mesh(Cuboid::new(1.6, 1.6, 1.6));
    let torus = ctx.mesh(Torus::new(0.55, 1.15));
    let cylinder = ctx.mesh(Cylinder::new(0.6, 2.4));
    let red = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.80, 0.18, 0.14),
        perceptual_roughness: 0.35,
        ..default()
    });
    let gold = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.95, 0.72, 0.30),
        metallic: 0.9,
        perceptual_roughness: 0.3,
        ..default()
    });
    let blue = ctx.color(Color::srgb(0.20, 0.38, 0.80));
    let white = ctx.color(Color::srgb(0.85, 0.85, 0.82));
    ctx.spawn((
        Mesh3d(sphere),
        MeshMaterial3d(red),
        Transform::from_xyz(-2.2, 1.0, 0.6),
    ));
    ctx.spawn((
        Mesh3d(cube),
        MeshMaterial3d(blue),
        Transform::from_xyz(1.6, 0.8, -1.4).with_rotation(Quat::from_rotation_y(0.6)),
    ));
    ctx.spawn((
        Mesh3d(torus),
        MeshMaterial3d(gold),
        Transform::from_xyz(1.9, 1.15, 1.9).with_rotation(Quat::from_rotation_x(1.2)),
    ));
    ctx.spawn((
        Mesh3d(cylinder),
        MeshMaterial3d(white),
        Transform::from_xyz(-0.4, 1.2, -3.0),
    ));
    ctx.set_view(View {
        focus: Vec3::new(0.0, 0.9, 0.0),
        yaw: 0.45,
        pitch: 0.36,
        distance: 9.0,
    });
}
