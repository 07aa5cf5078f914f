//! Billboards as impostors (section 13.1, Fig. 13.2) for objects marked
//! [`crate::sandbox::ImpostorCandidate`] (the L-system trees of `procedural`): each is drawn
//! once, from the side, by an orthographic camera into a texture with a transparent background; beyond `particles.impostor_distance` from the camera the tree is
//! hidden and an axial billboard of that texture stands in its place.

use super::billboards::BillboardParams;
use super::billboards::{BillboardMaterial, BoardsUniform, grove_mesh};
use crate::sandbox::ImpostorCandidate;
use crate::sandbox::camera::SandboxCamera;
use bevy::asset::RenderAssetUsages;
use bevy::camera::primitives::MeshAabb;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::camera::{RenderTarget, ScalingMode};
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat, TextureUsages};

/// Where the trees are posed for their portraits: far below the world, out of every view.
const STUDIO: Vec3 = Vec3::new(0.0, -5000.0, 0.0);
/// Frames a portrait camera renders before it is removed.
const PORTRAIT_FRAMES: u32 = 3;

/// A tree's impostor: the billboard that stands in for it, and the portrait it shows.
#[derive(Component, Debug, Clone)]
pub struct Impostor {
    pub billboard: Entity,
    pub image: Handle<Image>,
    pub size: Vec2,
    /// Drawn instead of the tree now.
    pub active: bool,
}

/// The camera and tree copy of a portrait being taken; removed after a few frames.
#[derive(Component)]
pub struct Portrait {
    frames: u32,
}

fn portrait_image() -> Image {
    let mut image = Image::new_fill(
        Extent3d {
            width: 256,
            height: 512,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        &[0, 0, 0, 0],
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.usage =
        TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING | TextureUsages::COPY_SRC;
    image
}

/// Takes a portrait of `mesh` (whose bounds are `lo`, `hi`) in `material`, posed at `studio`
/// far below the world: an orthographic camera from +z into a new texture with a transparent
/// background, removed with the copy after a few frames. The image, the billboard's size
/// (width, height) and the height of the picture's bottom edge in the mesh's own space.
pub fn take_portrait(
    commands: &mut Commands,
    images: &mut Assets<Image>,
    (mesh, material): (&Handle<Mesh>, &Handle<StandardMaterial>),
    (lo, hi): (Vec3, Vec3),
    studio: Vec3,
) -> Option<(Handle<Image>, Vec2, f32)> {
    let bottom = lo.y.min(0.0);
    let height = (hi.y - bottom) * 1.05;
    let width = ((hi.x - lo.x).max(hi.z - lo.z) * 1.1).max(height * 0.2);
    if !(height > 0.0 && width > 0.0) {
        return None;
    }
    let image = images.add(portrait_image());
    commands.spawn((
        Mesh3d(mesh.clone()),
        MeshMaterial3d(material.clone()),
        Transform::from_translation(studio),
        Portrait { frames: 0 },
    ));
    let centre = studio
        + Vec3::new(
            0.5 * (lo.x + hi.x),
            bottom + height / 2.0,
            0.5 * (lo.z + hi.z),
        );
    commands.spawn((
        Camera3d::default(),
        Camera {
            order: -20,
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
        RenderTarget::Image(image.clone().into()),
        Projection::Orthographic(OrthographicProjection {
            scaling_mode: ScalingMode::Fixed { width, height },
            near: 0.0,
            far: 200.0,
            ..OrthographicProjection::default_3d()
        }),
        Transform::from_translation(centre + Vec3::Z * 100.0).looking_at(centre, Vec3::Y),
        Portrait { frames: 0 },
        crate::sandbox::camera_span::TimedCamera("impostor_portrait_camera"),
        // Waits, not rendering, while the chapter is off (its frames are counted when on).
        crate::sandbox::gpu_job::ChapterCamera(super::ID),
    ));
    Some((image, Vec2::new(width, height), bottom))
}

/// The billboard standing in for a tree.
#[derive(Component, Debug, Clone, Copy)]
pub struct ImpostorOf(pub Entity);

/// A portrait and a hidden billboard for every tree that has none.
#[allow(clippy::type_complexity)]
pub(super) fn make_impostors(
    mut commands: Commands,
    trees: Query<
        (
            Entity,
            &Mesh3d,
            &MeshMaterial3d<StandardMaterial>,
            &GlobalTransform,
        ),
        (With<ImpostorCandidate>, Without<Impostor>),
    >,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut boards: ResMut<Assets<BillboardMaterial>>,
    mut quad: Local<Option<Handle<Mesh>>>,
) {
    for (tree, mesh, material, gt) in &trees {
        let Some(aabb) = meshes.get(&mesh.0).and_then(|m| m.compute_aabb()) else {
            continue;
        };
        let (lo, hi) = (Vec3::from(aabb.min()), Vec3::from(aabb.max()));
        // The copy of the tree posed in the studio, each tree at its own place there.
        let studio = STUDIO + Vec3::new(tree.index().index() as f32 * 100.0, 0.0, 0.0);
        let Some((image, size, bottom)) = take_portrait(
            &mut commands,
            &mut images,
            (&mesh.0, &material.0),
            (lo, hi),
            studio,
        ) else {
            continue;
        };
        let (width, height) = (size.x, size.y);
        let quad = quad
            .get_or_insert_with(|| meshes.add(grove_mesh(1, 0.0)))
            .clone();
        let material = boards.add(BillboardMaterial {
            boards: BoardsUniform {
                size: Vec2::new(width, height),
                mode: 0,
                _pad: 0,
            },
            sprite: image.clone(),
        });
        let board = commands
            .spawn((
                Mesh3d(quad),
                MeshMaterial3d(material),
                Transform::from_translation(
                    gt.translation() + Vec3::new(0.5 * (lo.x + hi.x), bottom, 0.5 * (lo.z + hi.z)),
                ),
                crate::sandbox::OwnedBy(super::ID),
                crate::sandbox::HiddenBy::chapter(super::ID),
                NoFrustumCulling,
                crate::sandbox::scene::SceneEntity,
                ImpostorOf(tree),
                Name::new("tree impostor"),
            ))
            .id();
        commands
            .entity(tree)
            .insert(Impostor {
                billboard: board,
                image,
                size: Vec2::new(width, height),
                active: false,
            })
            .insert_if_new(crate::sandbox::HiddenBy::default());
    }
}

/// Billboards whose tree was deleted go too.
pub(super) fn drop_orphans(
    mut commands: Commands,
    boards: Query<(Entity, &ImpostorOf)>,
    trees: Query<(), With<ImpostorCandidate>>,
) {
    for (e, of) in &boards {
        if trees.get(of.0).is_err() {
            commands.entity(e).despawn();
        }
    }
}

/// Removes portrait cameras and copies once they have rendered.
pub(super) fn finish_portraits(mut commands: Commands, mut q: Query<(Entity, &mut Portrait)>) {
    for (e, mut p) in &mut q {
        p.frames += 1;
        if p.frames > PORTRAIT_FRAMES {
            commands.entity(e).despawn();
        }
    }
}

/// Far trees become billboards, near ones trees again.
pub(super) fn swap_impostors(
    params: Res<BillboardParams>,
    camera: Query<&GlobalTransform, With<SandboxCamera>>,
    mut trees: Query<
        (
            &GlobalTransform,
            &mut Impostor,
            &mut crate::sandbox::HiddenBy,
        ),
        With<ImpostorCandidate>,
    >,
    mut boards: Query<&mut crate::sandbox::HiddenBy, Without<ImpostorCandidate>>,
) {
    let Ok(cam) = camera.single() else { return };
    for (t, mut imp, mut vis) in &mut trees {
        let far = params.impostors
            && t.translation().distance(cam.translation()) > params.impostor_distance;
        if far != imp.active {
            imp.active = far;
            // The tree is chapter 4's: this chapter hides it while its board stands in, and
            // while this chapter is off the core shows it whatever this says.
            crate::sandbox::set_hidden(&mut vis, super::ID, far);
            if let Ok(mut b) = boards.get_mut(imp.billboard) {
                crate::sandbox::set_hidden(&mut b, super::ID, !far);
            }
        }
    }
}
