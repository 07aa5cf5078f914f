//! Playing skinned and morphing glTF models through Bevy's glTF loader and animation player:
//! the `skinning` scene opens the two-bone cylinder of Fig. 12.3 (built in [`super::skin`],
//! written by [`super::gltf_out`], loaded back) or any file given with `--model` or dropped on
//! the window that holds skins, animations or morph targets. The panel chooses the clip and
//! scrubs it; `animation.clip_speed` and `animation.clip_paused` drive it; the bones are drawn
//! as balls and sticks.

use super::{gltf_out, skin};
use crate::sandbox::camera::{CameraRig, View};
use crate::sandbox::{Help, ParamRange};
use crate::sandbox::{SceneCtx, scene::LoadScene, toast};
use bevy::camera::primitives::Aabb;
use bevy::gltf::{Gltf, GltfAssetLabel};
use bevy::mesh::skinning::SkinnedMesh;
use bevy::prelude::*;
use bevy::world_serialization::WorldAssetRoot;
use std::path::{Path, PathBuf};

use crate::sandbox::shaders::FILES;

/// What the `skinning` scene shows and how far its loading has come.
#[derive(Resource, Default)]
pub struct ModelPlayer {
    /// A file opened by the user; `None`: the generated two-bone cylinder.
    pub file: Option<PathBuf>,
    pub gltf: Option<Handle<Gltf>>,
    /// Clip names and handles, in the file's order.
    pub clips: Vec<(String, Handle<AnimationClip>)>,
    pub graph: Option<Handle<AnimationGraph>>,
    pub nodes: Vec<AnimationNodeIndex>,
    pub current: usize,
    /// Asked for by the panel: play this clip.
    pub switch_to: Option<usize>,
    /// Asked for by the panel: jump to this time in the clip.
    pub seek: Option<f32>,
    pub framed: bool,
    pub players: usize,
    /// Why the file did not load, once it failed.
    pub failed: Option<String>,
}

/// The spawned model's root.
#[derive(Component)]
pub struct ModelRoot;

/// Where the generated two-bone cylinder is written.
pub fn two_bone_path() -> PathBuf {
    super::generated_dir().join("two_bone_cylinder.glb")
}

/// Builds Fig. 12.3's cylinder and writes it with its clips.
pub fn write_two_bone(path: &Path) -> Result<(), String> {
    let (s, m) = skin::two_bone_cylinder(0.35, 1.5, 0.45, 24, 24);
    let bytes = gltf_out::skinned_glb(
        "two-bone cylinder",
        &s,
        &m,
        &skin::two_bone_clips(),
        [0.85, 0.45, 0.2, 1.0],
    )?;
    gltf_out::write(path, &bytes)
}

/// The asset path of a file on disk, through the `files` source.
pub fn asset_path(path: &Path) -> String {
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    format!(
        "{FILES}://{}",
        abs.to_string_lossy().trim_start_matches('/')
    )
}

pub(super) fn build_scene(ctx: &mut SceneCtx) {
    ctx.ground(200.0);
    ctx.sun(9000.0);
    ctx.set_view(View {
        focus: Vec3::new(0.0, 1.5, 0.0),
        yaw: 0.5,
        pitch: 0.25,
        distance: 7.0,
    });
    let file = ctx
        .world
        .get_resource::<ModelPlayer>()
        .and_then(|p| p.file.clone());
    let path = match file.clone() {
        Some(f) => f,
        None => {
            let p = two_bone_path();
            if let Err(e) = write_two_bone(&p) {
                toast::push(
                    ctx.world,
                    format!("the two-bone cylinder could not be written: {e}"),
                );
                return;
            }
            p
        }
    };
    ctx.world.insert_resource(ModelPlayer { file, ..default() });
    // Without Bevy's glTF loader (no renderer, as in tests) there is nothing to play.
    if ctx.world.get_resource::<Assets<Gltf>>().is_none() {
        return;
    }
    let asset = asset_path(&path);
    let server = ctx.world.resource::<AssetServer>().clone();
    let gltf: Handle<Gltf> = server.load(asset.clone());
    let scene = server.load(GltfAssetLabel::Scene(0).from_asset(asset));
    ctx.world.resource_mut::<ModelPlayer>().gltf = Some(gltf);
    ctx.spawn((
        WorldAssetRoot(scene),
        Transform::IDENTITY,
        ModelRoot,
        Name::new("animated model"),
    ));
}

/// The knobs of the glTF player (the `skinning` scene): sub-section "skinning" of the
/// chapter's panel, still written `animation.clip_speed` on the command line.
#[derive(Resource, Reflect, Clone, Debug)]
pub struct SkinningParams {
    #[reflect(@ParamRange::new(-3.0, 3.0), @Help("glTF clip playback speed (negative plays backwards)"))]
    pub clip_speed: f32,
    #[reflect(@Help("pause the glTF clip (scrub it with the time slider)"))]
    pub clip_paused: bool,
    #[reflect(@Help("draw the skeleton: a ball per joint, a stick to each child"))]
    pub show_bones: bool,
}

impl Default for SkinningParams {
    fn default() -> Self {
        Self {
            clip_speed: 1.0,
            clip_paused: false,
            show_bones: true,
        }
    }
}

/// Files with skins, animations or morph targets are this chapter's (they play in the
/// `skinning` scene), claimed above the turntable of `intro`; other files are left to it.
pub(super) fn claim_model(path: &std::path::Path) -> Option<i32> {
    let gltf_file = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    (gltf_file && gltf_out::contents(path).is_ok_and(|c| c.animated())).then_some(10)
}

/// Plays a claimed file in the `skinning` scene. The claim (on the task pool) has read the
/// file's JSON; Bevy loads the rest in its own task, and [`prepare_clips`] says what it holds.
pub(super) fn open_model(world: &mut World, path: &std::path::Path) {
    toast::push(
        world,
        format!("opening {} in the skinning scene", file_name(path)),
    );
    world.resource_mut::<ModelPlayer>().file = Some(path.to_path_buf());
    world.write_message(LoadScene("skinning".into()));
}

fn file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// What a loaded file holds, for its toast: skins, joints, clips, morph targets.
fn loaded_contents(
    gltf: &Gltf,
    skins: Option<&Assets<bevy::gltf::GltfSkin>>,
    gltf_meshes: Option<&Assets<bevy::gltf::GltfMesh>>,
    meshes: Option<&Assets<Mesh>>,
) -> gltf_out::Contents {
    let joints = skins.map_or(0, |skins| {
        gltf.skins
            .iter()
            .filter_map(|h| skins.get(h))
            .map(|s| s.joints.len())
            .sum()
    });
    let morph_targets = match (gltf_meshes, meshes) {
        (Some(gm), Some(meshes)) => gltf
            .meshes
            .iter()
            .filter_map(|h| gm.get(h))
            .flat_map(|m| m.primitives.iter())
            .filter_map(|p| meshes.get(&p.mesh))
            .filter_map(|m| m.morph_target_names().map(<[String]>::len))
            .max()
            .unwrap_or(0),
        _ => 0,
    };
    gltf_out::Contents {
        skins: gltf.skins.len(),
        joints,
        animations: Vec::new(),
        morph_targets,
    }
}

/// Once the file is loaded: its clips, in an animation graph.
pub(super) fn prepare_clips(
    mut player: ResMut<ModelPlayer>,
    server: Res<AssetServer>,
    mut toasts: ResMut<toast::Toasts>,
    gltfs: Option<Res<Assets<Gltf>>>,
    mut graphs: Option<ResMut<Assets<AnimationGraph>>>,
    (skins, gltf_meshes, meshes): (
        Option<Res<Assets<bevy::gltf::GltfSkin>>>,
        Option<Res<Assets<bevy::gltf::GltfMesh>>>,
        Option<Res<Assets<Mesh>>>,
    ),
) {
    let (Some(gltfs), Some(graphs)) = (gltfs, graphs.as_mut()) else {
        return;
    };
    if player.graph.is_some() || player.failed.is_some() {
        return;
    }
    if let Some(bevy::asset::LoadState::Failed(e)) =
        player.gltf.as_ref().map(|h| server.load_state(h))
    {
        let why = e.to_string();
        error!("model not loaded: {why}");
        toasts.push(format!("model not loaded: {why}"));
        player.failed = Some(why);
        return;
    }
    let Some(gltf) = player.gltf.as_ref().and_then(|h| gltfs.get(h)) else {
        return;
    };
    let clips: Vec<(String, Handle<AnimationClip>)> = gltf
        .animations
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let name = gltf
                .named_animations
                .iter()
                .find(|(_, n)| *n == h)
                .map(|(k, _)| k.to_string())
                .unwrap_or_else(|| format!("animation {i}"));
            (name, h.clone())
        })
        .collect();
    if let Some(file) = player.file.as_deref() {
        let c = loaded_contents(
            gltf,
            skins.as_deref(),
            gltf_meshes.as_deref(),
            meshes.as_deref(),
        );
        toasts.push(format!(
            "playing {}: {} skin(s), {} joint(s), {} clip(s), {} morph target(s)",
            file_name(file),
            c.skins,
            c.joints,
            clips.len(),
            c.morph_targets
        ));
    }
    let (graph, nodes) = AnimationGraph::from_clips(clips.iter().map(|(_, h)| h.clone()));
    player.graph = Some(graphs.add(graph));
    player.nodes = nodes;
    player.clips = clips;
    player.current = 0;
}

/// Gives the model's animation players the graph and starts the current clip; applies the
/// panel's clip, seek, speed and pause.
pub(super) fn drive_players(
    mut commands: Commands,
    params: Res<SkinningParams>,
    mut player: ResMut<ModelPlayer>,
    roots: Query<Entity, With<ModelRoot>>,
    children: Query<&Children>,
    mut players: Query<(Entity, &mut AnimationPlayer, Option<&AnimationGraphHandle>)>,
) {
    let Some(graph) = player.graph.clone() else {
        return;
    };
    let Some(&node) = player.nodes.get(player.current) else {
        return;
    };
    let switch = player.switch_to.take().filter(|&i| i < player.nodes.len());
    let seek = player.seek.take();
    let mut count = 0;
    for root in &roots {
        for e in children.iter_descendants(root) {
            let Ok((entity, mut p, has_graph)) = players.get_mut(e) else {
                continue;
            };
            count += 1;
            if has_graph.is_none() {
                commands
                    .entity(entity)
                    .insert(AnimationGraphHandle(graph.clone()));
                p.play(node).repeat();
            }
            if let Some(i) = switch {
                p.stop_all();
                p.play(player.nodes[i]).repeat();
            }
            let node = switch.map(|i| player.nodes[i]).unwrap_or(node);
            if let Some(a) = p.animation_mut(node) {
                a.set_speed(params.clip_speed);
                if let Some(t) = seek {
                    a.seek_to(t);
                }
                if params.clip_paused && !a.is_paused() {
                    a.pause();
                } else if !params.clip_paused && a.is_paused() {
                    a.resume();
                }
            }
        }
    }
    if let Some(i) = switch {
        player.current = i;
    }
    player.players = count;
}

/// The size a model is scaled to: its bounding sphere's radius.
pub const MODEL_RADIUS: f32 = 1.6;

/// Once the model's meshes have bounds: scales it to [`MODEL_RADIUS`], stands it on the
/// ground at the origin, and points the camera at it.
pub(super) fn frame_model(
    mut player: ResMut<ModelPlayer>,
    mut roots: Query<(Entity, &mut Transform), With<ModelRoot>>,
    children: Query<&Children>,
    boxes: Query<(&Aabb, &GlobalTransform)>,
    mut rigs: Query<&mut CameraRig>,
) {
    if player.framed {
        return;
    }
    for (root, mut t) in &mut roots {
        let (mut lo, mut hi) = (Vec3::MAX, Vec3::MIN);
        for e in children.iter_descendants(root) {
            let Ok((aabb, gt)) = boxes.get(e) else {
                continue;
            };
            for corner in 0..8 {
                let s = Vec3::new(
                    if corner & 1 == 0 { -1.0 } else { 1.0 },
                    if corner & 2 == 0 { -1.0 } else { 1.0 },
                    if corner & 4 == 0 { -1.0 } else { 1.0 },
                );
                let p =
                    gt.transform_point(Vec3::from(aabb.center) + Vec3::from(aabb.half_extents) * s);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        if lo.x > hi.x {
            return;
        }
        // The bounds are in the world with the root where it is now: undo that first.
        let inv = t.compute_affine().inverse();
        let (lo, hi) = (inv.transform_point3(lo), inv.transform_point3(hi));
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        let radius = ((hi - lo).length() / 2.0).max(1e-4);
        let scale = MODEL_RADIUS / radius;
        let centre = (lo + hi) / 2.0;
        *t = Transform::from_translation(Vec3::new(-centre.x, -lo.y, -centre.z) * scale)
            .with_scale(Vec3::splat(scale));
        player.framed = true;
        let height = (hi.y - lo.y) * scale;
        for mut rig in &mut rigs {
            rig.target = View {
                focus: Vec3::new(0.0, height / 2.0, 0.0),
                distance: MODEL_RADIUS * 2.8,
                ..rig.target
            };
        }
    }
}

/// The skeleton's gizmos: drawn over the skin (a negative depth bias), as bones are.
#[derive(Default, Reflect, GizmoConfigGroup)]
pub struct BoneGizmos;

pub(super) fn init_bone_gizmos(mut store: ResMut<GizmoConfigStore>) {
    let (config, _) = store.config_mut::<BoneGizmos>();
    config.depth_bias = -1.0;
    config.line.width = 3.0;
}

/// Fig. 12.3's balls and sticks: a ball at each joint, a stick to each child joint, on the
/// skinning scene's model (not on skinned things elsewhere, such as the skinned walker).
pub(super) fn draw_bones(
    params: Res<SkinningParams>,
    meshes: Query<(Entity, &SkinnedMesh)>,
    parents: Query<&ChildOf>,
    roots: Query<(), With<ModelRoot>>,
    joints: Query<(&GlobalTransform, Option<&Children>)>,
    mut gizmos: Gizmos<BoneGizmos>,
) {
    if !params.show_bones {
        return;
    }
    for (e, skinned) in &meshes {
        if !parents.iter_ancestors(e).any(|a| roots.contains(a)) {
            continue;
        }
        let set: Vec<Entity> = skinned.joints.clone();
        let scale = set
            .iter()
            .filter_map(|j| joints.get(*j).ok())
            .map(|(g, _)| g.translation())
            .collect::<Vec<_>>();
        let span = scale
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
        let r = ((span.1 - span.0).length() * 0.012).clamp(0.004, 0.2);
        for j in &set {
            let Ok((g, kids)) = joints.get(*j) else {
                continue;
            };
            let at = g.translation();
            gizmos.sphere(
                Isometry3d::from_translation(at),
                r,
                Color::srgb(1.0, 0.85, 0.2),
            );
            for k in kids.into_iter().flatten() {
                if set.contains(k)
                    && let Ok((kg, _)) = joints.get(*k)
                {
                    gizmos.line(at, kg.translation(), Color::srgb(1.0, 0.6, 0.1));
                }
            }
        }
    }
}

/// The panel's part: the clips, a scrub bar, what was loaded.
pub fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let Some(player) = world.get_resource::<ModelPlayer>() else {
        return;
    };
    if player.gltf.is_none() {
        return;
    }
    let name = player
        .file
        .as_ref()
        .and_then(|f| f.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "two-bone cylinder (Fig. 12.3)".into());
    ui.small(format!(
        "model: {name}; {} animation player(s)",
        player.players
    ));
    if let Some(why) = &player.failed {
        ui.small(format!("not loaded: {why}"));
        return;
    }
    if player.clips.is_empty() {
        ui.small(if player.graph.is_some() {
            "no clips in this file"
        } else {
            "loading..."
        });
        return;
    }
    let clips: Vec<String> = player.clips.iter().map(|(n, _)| n.clone()).collect();
    let current = player.current;
    let handle = player.clips[current].1.clone();
    let node = player.nodes[current];
    let mut chosen = None;
    ui.horizontal_wrapped(|ui| {
        ui.label("clip:");
        for (i, c) in clips.iter().enumerate() {
            if ui.selectable_label(i == current, c).clicked() && i != current {
                chosen = Some(i);
            }
        }
    });
    let duration = world
        .get_resource::<Assets<AnimationClip>>()
        .and_then(|a| a.get(&handle))
        .map(|c| c.duration())
        .unwrap_or(0.0);
    let mut q = world.query::<&AnimationPlayer>();
    let mut t = q
        .iter(world)
        .find_map(|p| p.animation(node).map(|a| a.seek_time()))
        .unwrap_or(0.0);
    if duration > 0.0 {
        t = t.rem_euclid(duration);
    }
    let mut seek = None;
    if ui
        .add(bevy_egui::egui::Slider::new(&mut t, 0.0..=duration.max(1e-3)).text("time (s)"))
        .changed()
    {
        seek = Some(t);
    }
    // Speed and pause here too (they are also `animation.clip_speed` and `clip_paused`).
    let (mut speed, mut paused) = world
        .get_resource::<SkinningParams>()
        .map(|p| (p.clip_speed, p.clip_paused))
        .unwrap_or((1.0, false));
    let changed = ui
        .horizontal(|ui| {
            ui.checkbox(&mut paused, "paused").changed()
                | ui.add(bevy_egui::egui::Slider::new(&mut speed, -3.0..=3.0).text("speed"))
                    .changed()
        })
        .inner;
    if changed && let Some(mut p) = world.get_resource_mut::<SkinningParams>() {
        p.clip_speed = speed;
        p.clip_paused = paused;
    }
    let mut p = world.resource_mut::<ModelPlayer>();
    if chosen.is_some() {
        p.switch_to = chosen;
    }
    if seek.is_some() {
        p.seek = seek;
    }
}
