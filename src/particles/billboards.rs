//! Billboards (section 13.1): a grove of alpha-masked tree sprites, each quad built in the
//! vertex shader around its foot, axial (about the up axis) or view oriented
//! (`particles.billboard_mode`).

use crate::sandbox::SceneCtx;
use crate::sandbox::random::random;
use crate::sandbox::{Help, ParamRange};
use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, Extent3d, ShaderType, TextureDimension, TextureFormat,
};

pub const SHADER: &str = "shaders://particles/billboard.wgsl";

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BillboardMode {
    /// Turned about the up axis only (tree impostors).
    #[default]
    Axial,
    /// Perpendicular to the view vector.
    View,
}

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default)]
pub struct BoardsUniform {
    pub size: Vec2,
    pub mode: u32,
    pub _pad: u32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct BillboardMaterial {
    #[uniform(0)]
    pub boards: BoardsUniform,
    #[texture(1)]
    #[sampler(2)]
    pub sprite: Handle<Image>,
}

crate::shader_material!(BillboardMaterial, SHADER, AlphaMode::Opaque, None, [Mesh::ATTRIBUTE_POSITION => 0, Mesh::ATTRIBUTE_UV_0 => 2], [Mesh::ATTRIBUTE_COLOR => 5]);

/// Billboards and impostors: sub-section of the chapter's panel (`particles.billboard_mode`, `particles.impostor_distance`).
#[derive(Resource, Reflect, Clone, Debug)]
pub struct BillboardParams {
    #[reflect(@ParamRange::new(1.0, 100000.0), @Help("billboards in a new grove"))]
    pub billboards: u32,
    #[reflect(@ParamRange::new(0.5, 10.0), @Help("billboard height (width is half of it)"))]
    pub billboard_size: f32,
    #[reflect(@Help("axial (about the up axis) or view oriented (perpendicular to the view vector)"))]
    pub billboard_mode: BillboardMode,
    #[reflect(@Help("with procedural on: far L-system trees are drawn as billboards of themselves"))]
    pub impostors: bool,
    #[reflect(@ParamRange::new(5.0, 500.0), @Help("trees farther than this from the camera become billboards"))]
    pub impostor_distance: f32,
}

impl Default for BillboardParams {
    fn default() -> Self {
        Self {
            billboards: 60,
            billboard_size: 3.0,
            billboard_mode: BillboardMode::Axial,
            impostors: true,
            impostor_distance: 40.0,
        }
    }
}

/// A grove: where its boards stand (in its own space).
#[derive(Component, Debug, Clone)]
pub struct Grove {
    pub feet: Vec<[f32; 3]>,
}

/// A grove's radius, metres.
pub const GROVE_RADIUS: f32 = 8.0;

/// A tree sprite: a trunk and a crown of overlapping discs, transparent around them.
pub fn tree_sprite() -> Image {
    let (w, h) = (128u32, 256u32);
    let blobs: Vec<(f32, f32, f32)> = (0..14)
        .map(|k| {
            (
                0.5 + 0.28 * (random(k, 0) - 0.5) * 2.0,
                0.35 + 0.3 * random(k, 1),
                0.12 + 0.1 * random(k, 2),
            )
        })
        .collect();
    let mut data = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            let trunk = (u - 0.5).abs() < 0.05 + 0.03 * (v - 0.6).max(0.0) && v > 0.5;
            let crown = blobs
                .iter()
                .any(|(cx, cy, r)| ((u - cx) * 1.0).hypot((v - cy) * 0.5) < *r);
            let n = random(x * 7 + y * 131, 3);
            let c: [u8; 4] = if crown {
                [
                    (40.0 + 40.0 * n) as u8,
                    (95.0 + 60.0 * n * (1.0 - v)) as u8,
                    (35.0 + 20.0 * n) as u8,
                    255,
                ]
            } else if trunk {
                [(85.0 + 20.0 * n) as u8, (60.0 + 15.0 * n) as u8, 40, 255]
            } else {
                [0, 0, 0, 0]
            };
            data.extend_from_slice(&c);
        }
    }
    Image::new(
        Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::all(),
    )
}

/// `n` billboards scattered over a disc of `radius`: four corners each, the foot in the
/// position and the corner in the UV.
pub fn grove_mesh(n: u32, radius: f32) -> Mesh {
    let (pos, uv, idx) = board_quads(&grove_feet(n, radius));
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, pos)
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uv)
    .with_inserted_indices(Indices::U32(idx))
}

/// Where the `n` boards of a grove of `radius` stand.
pub fn grove_feet(n: u32, radius: f32) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let r = radius * random(i, 0).sqrt();
            let a = random(i, 1) * std::f32::consts::TAU;
            [r * a.cos(), 0.0, r * a.sin()]
        })
        .collect()
}

/// The grove's pick shape: a box about each board as drawn (its mesh has every corner at the
/// board's foot, which no ray meets), `size` high and half as wide, as [`uniform`] draws it.
pub fn grove_pick_shape(feet: &[[f32; 3]], size: f32) -> crate::sandbox::spawn::PickShape {
    let half = Vec3::new(size * 0.25, 0.0, size * 0.25);
    crate::sandbox::spawn::PickShape {
        boxes: feet
            .iter()
            .map(|f| {
                let f = Vec3::from(*f);
                [f - half, f + half + Vec3::Y * size]
            })
            .collect(),
    }
}

/// Boards standing at `feet`: four corners each at its foot (the vertex shader spreads them),
/// the corner in the uv, two triangles.
pub fn board_quads(feet: &[[f32; 3]]) -> (Vec<[f32; 3]>, Vec<[f32; 2]>, Vec<u32>) {
    let (mut pos, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for foot in feet {
        let base = pos.len() as u32;
        for c in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            pos.push(*foot);
            uv.push(c);
        }
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    (pos, uv, idx)
}

pub fn spawn_grove(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<BillboardParams>()
        .cloned()
        .unwrap_or_default();
    let mesh = ctx.mesh(grove_mesh(p.billboards, GROVE_RADIUS));
    let feet = grove_feet(p.billboards, GROVE_RADIUS);
    let entity = ctx
        .spawn((
            Mesh3d(mesh),
            Transform::from_translation(at),
            grove_pick_shape(&feet, p.billboard_size),
            Grove { feet },
            NoFrustumCulling,
            Name::new("billboard grove"),
        ))
        .id();
    if ctx
        .world
        .get_resource::<Assets<BillboardMaterial>>()
        .is_some()
    {
        let sprite = ctx.world.resource_mut::<Assets<Image>>().add(tree_sprite());
        let m = ctx
            .world
            .resource_mut::<Assets<BillboardMaterial>>()
            .add(BillboardMaterial {
                boards: uniform(&p),
                sprite,
            });
        ctx.world.entity_mut(entity).insert(MeshMaterial3d(m));
    }
    entity
}

pub fn uniform(p: &BillboardParams) -> BoardsUniform {
    BoardsUniform {
        size: Vec2::new(p.billboard_size * 0.5, p.billboard_size),
        mode: (p.billboard_mode == BillboardMode::View) as u32,
        _pad: 0,
    }
}

pub(super) fn update_groves(
    params: Res<BillboardParams>,
    materials: Option<ResMut<Assets<BillboardMaterial>>>,
    mut groves: Query<(&Grove, &mut crate::sandbox::spawn::PickShape)>,
) {
    if !params.is_changed() {
        return;
    }
    // The boards grow and shrink with billboard_size, and so do the boxes they are picked by.
    for (grove, mut shape) in &mut groves {
        let want = grove_pick_shape(&grove.feet, params.billboard_size);
        if *shape != want {
            *shape = want;
        }
    }
    let Some(mut materials) = materials else {
        return;
    };
    for (_, m) in materials.iter_mut() {
        m.boards = uniform(&params);
    }
}
