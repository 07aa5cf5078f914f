//! The room of the exercise: four walls, a floor and a ceiling, each a flat quad with a colour
//! texture and a height map (bricks, cobbles, tiles or a PNG), and a finely tessellated copy of
//! each for the displacement mode; a point light the user moves. The surfaces carry their
//! normal map and depth map into the core's G-buffer too, so the deferred modes shade them.

use super::heightmap::{self, HeightMap, Pattern};
use super::mapping::Mode;
use super::material::{self, RoomMaterial, RoomUniform};
use super::params::DetailParams;
use crate::sandbox::camera::View;
use crate::sandbox::lighting::{GBufferColor, GBufferTextures};
use crate::sandbox::{ForwardOnly, SceneCtx};
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

/// Half the room's width and length, and its height (metres).
pub const HALF: f32 = 5.0;
pub const HEIGHT: f32 = 3.5;

/// Which of the three looks a surface has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Walls,
    Floor,
    Ceiling,
}

/// One of the room's six quads: where it is, how its texture runs, its two meshes.
#[derive(Component, Clone, Copy, Debug)]
pub struct RoomSurface {
    pub kind: Kind,
    /// true for the tessellated copy drawn in the displacement mode.
    pub fine: bool,
    pub plane: Plane,
}

/// A rectangle: origin, the unit directions of u and v (dS/du, dS/dv; a texture unit is a
/// metre), its size along them, the normal (into the room).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub origin: Vec3,
    pub du: Vec3,
    pub dv: Vec3,
    pub size: Vec2,
    pub normal: Vec3,
}

/// The six surfaces, facing into the room. On the walls v runs down (as an image's rows).
pub fn planes() -> [(Kind, Plane); 6] {
    let (h, y) = (HALF, HEIGHT);
    let wall = |origin: Vec3, du: Vec3, normal: Vec3| Plane {
        origin,
        du,
        dv: Vec3::NEG_Y,
        size: Vec2::new(2.0 * h, y),
        normal,
    };
    [
        (Kind::Walls, wall(Vec3::new(-h, y, -h), Vec3::X, Vec3::Z)),
        (
            Kind::Walls,
            wall(Vec3::new(h, y, h), Vec3::NEG_X, Vec3::NEG_Z),
        ),
        (Kind::Walls, wall(Vec3::new(-h, y, h), Vec3::NEG_Z, Vec3::X)),
        (Kind::Walls, wall(Vec3::new(h, y, -h), Vec3::Z, Vec3::NEG_X)),
        (
            Kind::Floor,
            Plane {
                origin: Vec3::new(-h, 0.0, -h),
                du: Vec3::X,
                dv: Vec3::Z,
                size: Vec2::splat(2.0 * h),
                normal: Vec3::Y,
            },
        ),
        (
            Kind::Ceiling,
            Plane {
                origin: Vec3::new(-h, y, h),
                du: Vec3::X,
                dv: Vec3::NEG_Z,
                size: Vec2::splat(2.0 * h),
                normal: Vec3::NEG_Y,
            },
        ),
    ]
}

/// The plane as a mesh of `segments` quads along u and v: positions, normals, uvs (metres) and
/// tangents (dS/du, with w such that Bevy's bitangent cross(N, T) w is -dS/dv, as Bevy's normal
/// maps and the core's G-buffer expect), wound counter-clockwise seen from the normal's side.
pub fn plane_mesh(p: &Plane, segments: UVec2) -> Mesh {
    let (su, sv) = (segments.x.max(1), segments.y.max(1));
    let w = if p.normal.cross(p.du).dot(-p.dv) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=sv {
        for i in 0..=su {
            let uv = Vec2::new(
                i as f32 / su as f32 * p.size.x,
                j as f32 / sv as f32 * p.size.y,
            );
            positions.push((p.origin + p.du * uv.x + p.dv * uv.y).to_array());
            uvs.push(uv.to_array());
        }
    }
    let n = positions.len();
    let front = p.du.cross(p.dv).dot(p.normal) > 0.0;
    let mut indices = Vec::with_capacity((su * sv * 6) as usize);
    let row = su + 1;
    for j in 0..sv {
        for i in 0..su {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            if front {
                indices.extend_from_slice(&[a, b, c, b, d, c]);
            } else {
                indices.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
    }
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, vec![p.normal.to_array(); n])
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uvs)
    .with_inserted_attribute(Mesh::ATTRIBUTE_TANGENT, vec![p.du.extend(w).to_array(); n])
    .with_inserted_indices(Indices::U32(indices))
}

/// The tessellated copy's rectangle: the plane grown by `margin` on every side, so that where
/// two displaced surfaces meet, each reaches behind the other and no seam opens at the corner
/// (the margins lie outside the room, hidden behind the neighbour). Its uvs run on past 0.
pub fn grown(p: &Plane, margin: f32) -> Plane {
    Plane {
        origin: p.origin - (p.du + p.dv) * margin,
        size: p.size + Vec2::splat(2.0 * margin),
        ..*p
    }
}

/// Quads of the tessellated copy at `per_metre` vertices a metre.
pub fn fine_segments(p: &Plane, per_metre: u32) -> UVec2 {
    let k = per_metre.clamp(1, 400) as f32;
    UVec2::new((p.size.x * k).ceil() as u32, (p.size.y * k).ceil() as u32)
}

/// The room in the main world: what its textures and fine meshes were made from, and the
/// materials of the three looks.
#[derive(Resource, Default)]
pub struct Room {
    pub textures_key: Option<(Pattern, Pattern, Pattern, u32, String)>,
    /// The depth scale the G-buffer's normal maps were made for (x 10,000).
    pub normal_depth: Option<u32>,
    pub tessellation: Option<u32>,
    pub materials: Vec<(Kind, Handle<RoomMaterial>)>,
    pub height_maps: Vec<(Kind, HeightMap)>,
    /// Why the PNG height map could not be used, while it cannot.
    pub png_error: Option<String>,
}

/// The room's point light.
#[derive(Component)]
pub struct RoomLight;

pub(super) fn build_room(ctx: &mut SceneCtx) {
    let has_meshes = ctx.world.get_resource::<Assets<Mesh>>().is_some();
    for (kind, plane) in planes() {
        for fine in [false, true] {
            let mut e = ctx.spawn((
                RoomSurface { kind, fine, plane },
                Transform::default(),
                if fine {
                    crate::sandbox::HiddenBy::chapter(super::ID)
                } else {
                    crate::sandbox::HiddenBy::default()
                },
                Name::new(format!(
                    "room {kind:?}{}",
                    if fine { " (tessellated)" } else { "" }
                )),
            ));
            if fine {
                // The G-buffer does not displace: in the deferred modes the displaced surfaces
                // keep their forward shading.
                e.insert(ForwardOnly);
            }
            if has_meshes && !fine {
                let id = e.id();
                let mesh = ctx.mesh(plane_mesh(&plane, UVec2::ONE));
                ctx.world.entity_mut(id).insert(Mesh3d(mesh));
            }
        }
    }
    ctx.spawn((
        PointLight {
            intensity: 400_000.0,
            range: 30.0,
            shadow_maps_enabled: false,
            ..default()
        },
        Transform::from_xyz(1.5, 2.6, 1.0),
        RoomLight,
        Name::new("room light"),
    ));
    let mut room = ctx.world.resource_mut::<Room>();
    room.textures_key = None;
    room.tessellation = None;
    ctx.set_view(view_middle());
}

/// A view from an eye position, its yaw and pitch, and how far ahead it looks.
fn view_from_eye(eye: Vec3, yaw: f32, pitch: f32, distance: f32) -> View {
    let mut v = View {
        focus: Vec3::ZERO,
        yaw,
        pitch,
        distance,
    };
    v.focus = eye + v.forward() * distance;
    v
}

/// Part 3's first viewpoint: close to the west wall, looking along it.
pub fn view_wall() -> View {
    view_from_eye(Vec3::new(-4.45, 1.45, 4.2), 0.16, 0.04, 4.0)
}

/// Part 3's second viewpoint: in the middle of the room.
pub fn view_middle() -> View {
    view_from_eye(Vec3::new(0.3, 1.7, 3.2), 0.45, 0.18, 3.0)
}

/// The textures: made again when the patterns, their size or the PNG change; the materials and
/// the surfaces' G-buffer inputs follow.
pub(super) fn update_textures(
    mut room: ResMut<Room>,
    params: Res<DetailParams>,
    mut surfaces: Query<(Entity, &RoomSurface, Option<&mut GBufferTextures>)>,
    mut images: Option<ResMut<Assets<Image>>>,
    mut materials: Option<ResMut<Assets<RoomMaterial>>>,
    requests: Option<Res<crate::sandbox::lighting::LightingRequests>>,
    mut commands: Commands,
    mut toasts: ResMut<crate::sandbox::toast::Toasts>,
) {
    if surfaces.is_empty() {
        return;
    }
    let key = (
        params.walls,
        params.floor,
        params.ceiling,
        params.texture_size.clamp(64, 2048),
        params.wall_height_png.clone(),
    );
    let depth_key = (params.depth_scale * 10_000.0) as u32;
    if room.textures_key.as_ref() == Some(&key) {
        // Only the G-buffer's normal maps depend on the depth: made again when it changes,
        // and only while someone reads the G-buffer (a slider drag stays light otherwise).
        let wanted = requests.is_some_and(|r| r.gbuffer_wanted());
        if room.normal_depth != Some(depth_key)
            && wanted
            && let Some(images) = images.as_mut()
        {
            room.normal_depth = Some(depth_key);
            let normals: Vec<(Kind, Handle<Image>)> = room
                .height_maps
                .iter()
                .map(|(k, m)| {
                    (
                        *k,
                        images.add(material::normal_image(m, params.depth_scale)),
                    )
                })
                .collect();
            for (_, s, textures) in &mut surfaces {
                if let (Some(mut t), Some((_, h))) =
                    (textures, normals.iter().find(|(k, _)| *k == s.kind))
                {
                    t.normal_map = Some(h.clone());
                }
            }
        }
        return;
    }
    room.normal_depth = Some(depth_key);
    let size = key.3;
    let png = key.4.trim().to_string();
    let mut made = Vec::new();
    room.png_error = None;
    for (kind, pattern) in [
        (Kind::Walls, key.0),
        (Kind::Floor, key.1),
        (Kind::Ceiling, key.2),
    ] {
        let mut surface = heightmap::generate(pattern, size, 1);
        if kind == Kind::Walls && !png.is_empty() {
            match HeightMap::from_png(std::path::Path::new(&png)) {
                Ok(map) => {
                    // The colour stays the pattern's; the map is resampled to its size.
                    let n = surface.height.size;
                    surface.height.heights = (0..n * n)
                        .map(|k| {
                            map.sample(Vec2::new(
                                ((k % n) as f32 + 0.5) / n as f32,
                                ((k / n) as f32 + 0.5) / n as f32,
                            ))
                        })
                        .collect();
                }
                Err(e) => {
                    toasts.push(format!("{e}; the walls keep the {pattern:?} pattern"));
                    room.png_error = Some(e);
                }
            }
        }
        made.push((kind, surface));
    }
    room.textures_key = Some(key);
    room.height_maps = made.iter().map(|(k, s)| (*k, s.height.clone())).collect();
    let (Some(images), Some(materials)) = (images.as_mut(), materials.as_mut()) else {
        return;
    };
    room.materials.clear();
    let mut inputs = Vec::new();
    for (kind, surface) in &made {
        let color = images.add(material::color_image(surface));
        let height = images.add(material::height_image(&surface.height));
        let normal = images.add(material::normal_image(&surface.height, params.depth_scale));
        let depth = images.add(material::depth_image(&surface.height));
        let handle = materials.add(RoomMaterial {
            settings: uniform(&params, surface.height.size, Vec3::ZERO),
            color: color.clone(),
            height,
        });
        room.materials.push((*kind, handle.clone()));
        inputs.push((*kind, handle, color, normal, depth));
    }
    for (e, s, _) in &surfaces {
        let Some((_, handle, color, normal, depth)) = inputs.iter().find(|(k, ..)| *k == s.kind)
        else {
            continue;
        };
        commands.entity(e).insert((
            MeshMaterial3d(handle.clone()),
            GBufferColor {
                color: LinearRgba::WHITE,
                specular: 0.25,
            },
            GBufferTextures {
                base_color: Some(color.clone()),
                normal_map: Some(normal.clone()),
                depth_map: Some(depth.clone()),
                parallax_depth_scale: params.depth_scale,
                parallax_layers: params.max_steps.clamp(1, 128),
            },
        ));
    }
}

/// The shader's constants from the parameters.
pub fn uniform(p: &DetailParams, texels: u32, light: Vec3) -> RoomUniform {
    RoomUniform {
        light: light.extend(p.light_intensity),
        march: Vec4::new(
            p.depth_scale.clamp(0.0, 1.0),
            p.step_length.clamp(0.01, 64.0),
            texels.max(1) as f32,
            p.max_steps.clamp(1, 4096) as f32,
        ),
        mode: Vec4::new(p.mode.index() as f32, 0.0, 0.0, 0.0),
    }
}

/// Every frame: the light where the parameters put it (or on its circle), the materials'
/// constants, which copy of each surface is drawn, and the tessellated meshes when their
/// density changes.
#[allow(clippy::too_many_arguments)]
pub(super) fn update_room(
    time: Res<Time>,
    params: Res<DetailParams>,
    mut room: ResMut<Room>,
    mut lights: Query<&mut Transform, With<RoomLight>>,
    mut surfaces: Query<(
        Entity,
        &RoomSurface,
        &mut crate::sandbox::HiddenBy,
        Option<&mut GBufferTextures>,
    )>,
    mut materials: Option<ResMut<Assets<RoomMaterial>>>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut commands: Commands,
) {
    let mut light = Vec3::new(params.light_x, params.light_y, params.light_z);
    if params.light_orbit {
        let a = time.elapsed_secs() * 0.4;
        light = Vec3::new(3.2 * a.cos(), params.light_y, 3.2 * a.sin());
    }
    for mut t in &mut lights {
        if t.translation != light {
            t.translation = light;
        }
    }
    let texels = room.textures_key.as_ref().map_or(512, |k| k.3);
    if let Some(materials) = materials.as_mut() {
        let want = uniform(&params, texels, light);
        for (_, h) in &room.materials {
            if materials.get(h).is_some_and(|m| m.settings != want)
                && let Some(mut m) = materials.get_mut(h)
            {
                m.settings = want;
            }
        }
    }
    let displaced = params.mode == Mode::Displacement;
    let tess = params.tessellation.clamp(4, 160);
    let remesh = displaced && room.tessellation != Some(tess);
    for (e, s, mut vis, textures) in &mut surfaces {
        crate::sandbox::set_hidden(&mut vis, super::ID, s.fine != displaced);
        if let Some(mut t) = textures {
            let layers = params.max_steps.clamp(1, 128);
            if t.parallax_depth_scale != params.depth_scale || t.parallax_layers != layers {
                t.parallax_depth_scale = params.depth_scale;
                t.parallax_layers = layers;
            }
        }
        if remesh
            && s.fine
            && let Some(meshes) = meshes.as_mut()
        {
            let plane = grown(&s.plane, 0.25);
            let mut mesh = plane_mesh(&plane, fine_segments(&plane, tess));
            // The uvs keep the room's: the grown plane starts a margin before u = 0.
            if let Some(bevy::mesh::VertexAttributeValues::Float32x2(uvs)) =
                mesh.attribute_mut(Mesh::ATTRIBUTE_UV_0)
            {
                for uv in uvs.iter_mut() {
                    uv[0] -= 0.25;
                    uv[1] -= 0.25;
                }
            }
            let mesh = meshes.add(mesh);
            commands.entity(e).insert(Mesh3d(mesh));
        }
    }
    if remesh {
        room.tessellation = Some(tess);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_surface_faces_into_the_room_with_a_right_handed_frame_for_bevy() {
        for (_, p) in planes() {
            let mesh = plane_mesh(&p, UVec2::new(2, 3));
            let pos = mesh
                .attribute(Mesh::ATTRIBUTE_POSITION)
                .unwrap()
                .as_float3()
                .unwrap();
            assert_eq!(pos.len(), 3 * 4);
            // The centre lies on the room's boundary and the normal points to the middle.
            let centre = p.origin + p.du * p.size.x / 2.0 + p.dv * p.size.y / 2.0;
            let inward = Vec3::new(0.0, HEIGHT / 2.0, 0.0) - centre;
            assert!(inward.dot(p.normal) > 0.0);
            // Triangles wind counter-clockwise seen from the inside.
            let Some(Indices::U32(idx)) = mesh.indices() else {
                panic!()
            };
            let v = |i: u32| Vec3::from(pos[i as usize]);
            let n = (v(idx[1]) - v(idx[0])).cross(v(idx[2]) - v(idx[0]));
            assert!(n.dot(p.normal) > 0.0);
            // Bevy's bitangent cross(N, T) w runs against v.
            let Some(bevy::mesh::VertexAttributeValues::Float32x4(t)) =
                mesh.attribute(Mesh::ATTRIBUTE_TANGENT)
            else {
                panic!()
            };
            let t = Vec4::from(t[0]);
            assert!((p.normal.cross(t.truncate()) * t.w).distance(-p.dv) < 1e-6);
        }
        let wall = planes()[0].1;
        assert_eq!(fine_segments(&wall, 10), UVec2::new(100, 35));
    }
}
