//! The walkers of section 12.1 in the world: the box figure's eight poses in a storage buffer,
//! blended in the vertex shader (`shaders/animation/poses.wgsl`) by eq. 12.1 with the time on
//! the time line, moved forward by the planted foot's advance, its head turning; and beside
//! it the same poses written as glTF morph targets, and the box figure itself as a skinned
//! glTF whose clip turns its bones through the same eight poses (section 12.2's skeletal
//! animation), both loaded back and played by Bevy's animation player. Scene `walk`; the
//! palette's walker.

use super::gltf_out;
use super::poses::{self, Walk};
use crate::sandbox::{Help, ParamRange};
use crate::sandbox::{SceneCtx, camera::View, toast};
use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::gltf::{Gltf, GltfAssetLabel};
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::render::storage::ShaderBuffer;
use bevy::world_serialization::WorldAssetRoot;

pub const SHADER: &str = "shaders://animation/poses.wgsl";

/// The knobs of the walk cycle (the `walk` scene): sub-section "walk" of the chapter's panel,
/// still written `animation.pose_period` on the command line.
#[derive(Resource, Reflect, Clone, Debug)]
pub struct WalkParams {
    #[reflect(@ParamRange::new(0.03, 2.0), @Help("walk: seconds from one pose to the next (t_{i+1} - t_i of eq. 12.1)"))]
    pub pose_period: f32,
    #[reflect(@Help("walk: move the figure forward by the planted foot's slide (off: it moonwalks on the spot)"))]
    pub root_motion: bool,
    #[reflect(@Help("walk: turn the head in the vertex shader (rotation above the neck, faded in by a smooth step)"))]
    pub head_turn: bool,
    #[reflect(@ParamRange::new(0.0, 1.6), @Help("walk: largest head turn, radians"))]
    pub head_angle: f32,
    #[reflect(@ParamRange::new(0.0, 3.0), @Help("walk: head turns a second"))]
    pub head_rate: f32,
    #[reflect(@Help("walk: stop the walkers"))]
    pub walk_paused: bool,
    #[reflect(@Help("walk: colour of the shader-blended walker"))]
    pub walker_color: Srgba,
    #[reflect(@Help("walk: colour of the glTF morph-target copy"))]
    pub morph_color: Srgba,
    #[reflect(@Help("walk: colour of the skinned glTF copy"))]
    pub skinned_color: Srgba,
}

impl Default for WalkParams {
    fn default() -> Self {
        Self {
            pose_period: MORPH_PERIOD,
            root_motion: true,
            head_turn: true,
            head_angle: 0.7,
            head_rate: 0.3,
            walk_paused: false,
            walker_color: Srgba::new(0.3, 0.55, 0.85, 1.0),
            morph_color: Srgba::new(0.85, 0.55, 0.3, 1.0),
            skinned_color: Srgba::new(0.4, 0.7, 0.35, 1.0),
        }
    }
}

/// How far a walker walks before it starts again where it was placed.
pub const LANE: f32 = 10.0;

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default, PartialEq)]
pub struct BlendUniform {
    pub color: Vec4,
    pub light: Vec4,
    pub pose_a: u32,
    pub pose_b: u32,
    pub weight: f32,
    pub vertex_count: u32,
    pub head_angle: f32,
    pub neck_low: f32,
    pub neck_high: f32,
    pub _pad: f32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct PoseMaterial {
    #[uniform(0)]
    pub blend: BlendUniform,
    #[storage(1, read_only, visibility(vertex))]
    pub poses: Handle<ShaderBuffer>,
}

crate::shader_material!(PoseMaterial, SHADER, AlphaMode::Opaque, Some(bevy::render::render_resource::Face::Back), [Mesh::ATTRIBUTE_POSITION => 0]);

/// A walker: its place, its time on the time line, and what the last frame showed.
#[derive(Component, Debug, Clone)]
pub struct Walker {
    pub origin: Vec3,
    pub t: f32,
    pub pose: (usize, usize, f32),
    pub head_angle: f32,
    /// Blends on the CPU when there is no renderer (tests): the vertices now.
    pub cpu_positions: Option<Vec<Vec3>>,
    /// Where the last frame put it: a translation that differs was moved by someone else (a
    /// drag in the window), and the walk goes on from there.
    pub placed: Option<Vec3>,
}

/// A glTF copy of the walker (morph targets, or the skinned figure): played by Bevy's
/// animation player, moved like the walker.
#[derive(Component)]
pub struct GltfWalker {
    pub origin: Vec3,
    pub gltf: Handle<Gltf>,
    /// The skinned figure (section 12.2), not the morph targets (section 12.1).
    pub skinned: bool,
}

#[derive(Resource)]
pub struct WalkData(pub Walk);

/// The neck: the head turn fades in from y0 to y1.
pub const NECK: (f32, f32) = (1.55, 1.68);

fn walk(world: &mut World) -> Walk {
    if world.get_resource::<WalkData>().is_none() {
        world.insert_resource(WalkData(Walk::new()));
    }
    world.resource::<WalkData>().0.clone()
}

/// The box every pose fits in: the walker is picked by it, since its mesh (vertex indices
/// the shader poses) lives in the render world and says nothing of its shape.
fn pick_shape(w: &Walk) -> crate::sandbox::spawn::PickShape {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for p in w.poses.iter().flat_map(|(p, _)| p) {
        min = min.min(*p);
        max = max.max(*p);
    }
    if min.cmpgt(max).any() {
        return crate::sandbox::spawn::PickShape::cuboid(Vec3::Y, Vec3::new(0.4, 1.0, 0.4));
    }
    crate::sandbox::spawn::PickShape::between(min, max)
}

/// The vertex mesh: each vertex (index, 0, 0); the shader reads the poses.
fn index_mesh(w: &Walk) -> Mesh {
    let n = w.poses[0].0.len();
    let positions: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, 0.0, 0.0]).collect();
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_indices(Indices::U32(w.indices.clone()))
}

fn poses_buffer(w: &Walk) -> ShaderBuffer {
    let data: Vec<u8> = w
        .poses
        .iter()
        .flat_map(|(p, n)| {
            p.iter()
                .zip(n)
                .flat_map(|(p, n)| [p.x, p.y, p.z, 1.0, n.x, n.y, n.z, 0.0])
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    ShaderBuffer::new(&data, RenderAssetUsages::RENDER_WORLD)
}

pub fn spawn_walker(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let w = walk(ctx.world);
    let p = ctx
        .world
        .get_resource::<WalkParams>()
        .cloned()
        .unwrap_or_default();
    let walker = Walker {
        origin: at,
        t: 0.0,
        pose: (0, 1, 0.0),
        head_angle: 0.0,
        cpu_positions: None,
        placed: None,
    };
    let shape = pick_shape(&w);
    let renderer = ctx.world.get_resource::<Assets<PoseMaterial>>().is_some();
    if !renderer {
        return ctx
            .spawn((
                walker,
                shape,
                Transform::from_translation(at),
                Name::new("walker"),
            ))
            .id();
    }
    let buffer = ctx
        .world
        .resource_mut::<Assets<ShaderBuffer>>()
        .add(poses_buffer(&w));
    let material = ctx
        .world
        .resource_mut::<Assets<PoseMaterial>>()
        .add(PoseMaterial {
            blend: uniform(&p, &w, (0, 1, 0.0), 0.0),
            poses: buffer,
        });
    let mesh = ctx.mesh(index_mesh(&w));
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(material),
        walker,
        shape,
        Transform::from_translation(at),
        NoFrustumCulling,
        Name::new("walker"),
    ))
    .id()
}

fn uniform(p: &WalkParams, w: &Walk, pose: (usize, usize, f32), head: f32) -> BlendUniform {
    let c = LinearRgba::from(p.walker_color);
    BlendUniform {
        color: Vec4::new(c.red, c.green, c.blue, 1.0),
        light: Vec3::new(0.4, 1.0, 0.6).normalize().extend(0.0),
        pose_a: pose.0 as u32,
        pose_b: pose.1 as u32,
        weight: pose.2,
        vertex_count: w.poses[0].0.len() as u32,
        head_angle: head,
        neck_low: NECK.0,
        neck_high: NECK.1,
        _pad: 0.0,
    }
}

/// The `walk` scene: our walker and, beside it, its poses as glTF morph targets and the
/// skinned figure.
pub(super) fn build_scene(ctx: &mut SceneCtx) {
    ctx.ground(200.0);
    ctx.sun(9000.0);
    spawn_walker(ctx, Vec3::new(-5.0, 0.0, 0.8));
    spawn_morph_walker(ctx, Vec3::new(-5.0, 0.0, -0.8));
    spawn_skinned_walker(ctx, Vec3::new(-5.0, 0.0, -2.4));
    ctx.set_view(View {
        focus: Vec3::new(0.0, 0.9, 0.0),
        yaw: 0.25,
        pitch: 0.18,
        distance: 8.0,
    });
}

/// Where the morph-target copy is written.
pub fn morph_path() -> std::path::PathBuf {
    super::generated_dir().join("walker_morph.glb")
}

fn spawn_morph_walker(ctx: &mut SceneCtx, at: Vec3) {
    if ctx.world.get_resource::<Assets<Gltf>>().is_none() {
        return;
    }
    let w = walk(ctx.world);
    let p = ctx
        .world
        .get_resource::<WalkParams>()
        .cloned()
        .unwrap_or_default();
    let c = LinearRgba::from(p.morph_color);
    let bytes = gltf_out::morph_glb(
        "walker",
        (&w.poses[0].0, &w.poses[0].1),
        &w.poses[1..],
        &w.indices,
        MORPH_PERIOD * w.poses.len() as f32,
        [c.red, c.green, c.blue, 1.0],
    );
    spawn_gltf_walker(
        ctx,
        at,
        bytes,
        &morph_path(),
        false,
        "walker (glTF morph targets)",
    );
}

/// Where the skinned copy is written.
pub fn skinned_path() -> std::path::PathBuf {
    super::generated_dir().join("walker_skinned.glb")
}

/// The walk as the skinned figure's clip: every bone's rotation at the eight poses
/// `MORPH_PERIOD` apart and the first again at the end (so it loops), and the pelvis's
/// translation lifting the figure so its lowest vertex stays on the ground, as in the poses.
pub fn walk_clip(
    skeleton: &super::skin::Skeleton,
    mesh: &super::skin::SkinnedMesh,
) -> Vec<gltf_out::BoneClip> {
    let mut keys = poses::walk_rotations(skeleton.rest.len());
    keys.push(keys[0].clone());
    let times: Vec<f32> = (0..keys.len()).map(|k| k as f32 * MORPH_PERIOD).collect();
    let rest = skeleton.rest[poses::PELVIS]
        .to_scale_rotation_translation()
        .2;
    let lift: Vec<Vec3> = keys
        .iter()
        .map(|rot| rest + Vec3::Y * poses::pose(skeleton, mesh, rot).2)
        .collect();
    let mut clip: Vec<gltf_out::BoneClip> = (0..skeleton.rest.len())
        .map(|bone| {
            let r = keys.iter().map(|k| k[bone]).collect();
            ("walk", bone, times.clone(), gltf_out::BoneKeys::Rotation(r))
        })
        .collect();
    clip.push((
        "walk",
        poses::PELVIS,
        times,
        gltf_out::BoneKeys::Translation(lift),
    ));
    clip
}

/// The skinned walker: the box figure as a skinned glTF (each box bound to its bone) whose
/// clip poses the skeleton; Bevy skins it on the GPU. Nothing without glTF support.
pub fn spawn_skinned_walker(ctx: &mut SceneCtx, at: Vec3) -> Option<Entity> {
    ctx.world.get_resource::<Assets<Gltf>>()?;
    let p = ctx
        .world
        .get_resource::<WalkParams>()
        .cloned()
        .unwrap_or_default();
    let c = LinearRgba::from(p.skinned_color);
    let (s, m) = poses::box_figure();
    let bytes = gltf_out::skinned_glb(
        "skinned walker",
        &s,
        &m,
        &walk_clip(&s, &m),
        [c.red, c.green, c.blue, 1.0],
    );
    spawn_gltf_walker(
        ctx,
        at,
        bytes,
        &skinned_path(),
        true,
        "walker (skinned glTF)",
    )
}

/// Writes a walker's file and spawns it, loaded back by Bevy's glTF loader.
fn spawn_gltf_walker(
    ctx: &mut SceneCtx,
    at: Vec3,
    bytes: Result<Vec<u8>, String>,
    path: &std::path::Path,
    skinned: bool,
    name: &'static str,
) -> Option<Entity> {
    if let Err(e) = bytes.and_then(|b| gltf_out::write(path, &b)) {
        toast::push(ctx.world, format!("the {name} could not be written: {e}"));
        return None;
    }
    let asset = super::player::asset_path(path);
    let server = ctx.world.resource::<AssetServer>().clone();
    let gltf = server.load(asset.clone());
    let scene = server.load(GltfAssetLabel::Scene(0).from_asset(asset));
    Some(
        ctx.spawn((
            WorldAssetRoot(scene),
            Transform::from_translation(at),
            GltfWalker {
                origin: at,
                gltf,
                skinned,
            },
            Name::new(name),
        ))
        .id(),
    )
}

/// The clip of the morph-target copy has its poses this far apart (seconds).
pub const MORPH_PERIOD: f32 = 0.16;

/// Advances every walker on the time line and sets its blend, place and head.
pub(super) fn animate_walkers(
    time: Res<Time>,
    params: Res<WalkParams>,
    data: Option<Res<WalkData>>,
    mut walkers: Query<(
        &mut Walker,
        &mut Transform,
        Option<&MeshMaterial3d<PoseMaterial>>,
    )>,
    mut materials: Option<ResMut<Assets<PoseMaterial>>>,
) {
    let Some(data) = data else { return };
    let w = &data.0;
    let period = params.pose_period.max(1e-3);
    for (mut walker, mut t, mat) in &mut walkers {
        if !params.walk_paused {
            walker.t += time.delta_secs();
        }
        walker.pose = poses::timeline(walker.t, w.poses.len(), period);
        walker.head_angle = if params.head_turn {
            params.head_angle * (std::f32::consts::TAU * params.head_rate * walker.t).sin()
        } else {
            0.0
        };
        let forward = if params.root_motion {
            w.distance(walker.t, period).rem_euclid(LANE)
        } else {
            0.0
        };
        if let Some(last) = walker.placed
            && t.translation != last
        {
            let moved = t.translation - last;
            walker.origin += Vec3::new(moved.x, 0.0, moved.z);
        }
        t.translation = walker.origin + Vec3::X * forward;
        walker.placed = Some(t.translation);
        match (mat, materials.as_mut()) {
            (Some(m), Some(mats)) => {
                if let Some(mut m) = mats.get_mut(&m.0) {
                    m.blend = uniform(&params, w, walker.pose, walker.head_angle);
                }
            }
            _ => {
                let (a, b, k) = walker.pose;
                let (p, _) = poses::blend(&w.poses[a], &w.poses[b], k);
                let angle = walker.head_angle;
                walker.cpu_positions = Some(
                    p.into_iter()
                        .map(|v| poses::head_turn(v, angle, NECK.0, NECK.1))
                        .collect(),
                );
            }
        }
    }
}

/// Starts the glTF copies' clips once loaded, keeps their speed with the pose period, and
/// moves them forward like the walker.
pub(super) fn drive_morph_walkers(
    mut commands: Commands,
    params: Res<WalkParams>,
    data: Option<Res<WalkData>>,
    gltfs: Option<Res<Assets<Gltf>>>,
    mut graphs: Option<ResMut<Assets<AnimationGraph>>>,
    mut roots: Query<(Entity, &GltfWalker, &mut Transform)>,
    children: Query<&Children>,
    mut players: Query<(&mut AnimationPlayer, Option<&AnimationGraphHandle>)>,
) {
    let (Some(data), Some(gltfs), Some(graphs)) = (data, gltfs, graphs.as_mut()) else {
        return;
    };
    let period = params.pose_period.max(1e-3);
    for (root, mw, mut t) in &mut roots {
        let Some(clip) = gltfs
            .get(&mw.gltf)
            .and_then(|g| g.animations.first().cloned())
        else {
            continue;
        };
        for e in children.iter_descendants(root) {
            let Ok((mut player, has)) = players.get_mut(e) else {
                continue;
            };
            if has.is_none() {
                let (graph, node) = AnimationGraph::from_clip(clip.clone());
                commands
                    .entity(e)
                    .insert(AnimationGraphHandle(graphs.add(graph)));
                player.play(node).repeat();
            }
            let speed = MORPH_PERIOD / period;
            let mut elapsed = 0.0;
            let duration = MORPH_PERIOD * data.0.poses.len() as f32;
            for (_, a) in player.playing_animations_mut() {
                a.set_speed(speed);
                if params.walk_paused {
                    a.pause()
                } else {
                    a.resume()
                };
                elapsed = a.completions() as f32 * duration + a.seek_time().rem_euclid(duration);
            }
            // The clip's time in our time line's seconds: the same root motion.
            let forward = if params.root_motion {
                data.0.distance(elapsed / speed, period).rem_euclid(LANE)
            } else {
                0.0
            };
            t.translation = mw.origin + Vec3::X * forward;
        }
    }
}
