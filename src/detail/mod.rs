//! Chapter 10, levels of detail and mapping: a room whose walls, floor and ceiling carry a colour
//! texture and a height map, drawn flat, normal mapped, parallax mapped, steep parallax mapped
//! (and its steps as grey) or displaced (the exercise's three parts); rocks in three discrete
//! levels cross-faded by dither masks; a large terrain under Ulrich's chunked LoD with skirts.
//!
//! - [`heightmap`]: the generated patterns (bricks, cobbles, tiles) and PNG height maps;
//! - [`mapping`]: normals by central differences, parallax and steep parallax on the CPU, the
//!   reference of `shaders/detail/room.wgsl`;
//! - [`lod`]: the discrete level and fade at a distance, the complementary dither masks;
//! - [`chunked`]: the quadtree, its geometric errors, the selection by projected error, the
//!   chunks' meshes with skirts;
//! - [`terrain_field`]: the 4097 x 4097 (and more) fractal field, on every core;
//! - [`material`], [`room`]: the room's material and images, its surfaces, scene and systems;
//! - [`lod_objects`]: the LoD rocks (spawnable `lod_rock`, scene `lod`);
//! - [`rock_field`]: a field of them, the chapter's part of the world (`rocks`);
//! - [`terrain_lod`]: the terrain LoD in the world (scene `terrain_lod`).

pub mod chunked;
pub mod heightmap;
pub mod lod;
pub mod lod_objects;
pub mod mapping;
pub mod material;
pub(crate) mod panel;
mod params;
pub mod rock_field;
pub mod room;
pub mod terrain_field;
pub mod terrain_lod;

pub use heightmap::Pattern;
pub use mapping::Mode;
pub use params::{DetailParams, LodView};

use crate::sandbox::diagnostics::FrameCounters;
use crate::sandbox::{BenchCase, SandboxAppExt, SandboxSystems};
use bevy::prelude::*;

pub const ID: &str = "detail";

pub struct DetailPlugin;

impl Plugin for DetailPlugin {
    fn build(&self, app: &mut App) {
        let mut chapter = app
            .add_chapter(
                ID,
                "Levels of detail and mapping (ch. 10)",
                "normal, parallax, steep parallax and displacement mapping; discrete LoD with dither fading; chunked terrain LoD",
            )
            .params::<DetailParams>()
            .quality("pixel_error", ["4", "2", "2"])
            .quality("texture_size", ["256", "512", "512"])
            .scene(
                "room",
                "a room of bricks, cobbles and tiles, lit by a point light: detail.mode switches the mapping",
                room::build_room,
            )
            .view("room", "wall", "close to a wall, looking along it (Part 3)", room::view_wall())
            .view("room", "middle", "in the middle of the room (Part 3)", room::view_middle())
            .scene(
                "lod",
                "rows of rocks in three levels of detail, cross-faded by dithering at detail.lod_near and detail.lod_far",
                lod_objects::build_lod_scene,
            )
            .scene(
                "terrain_lod",
                "a 4097 x 4097 terrain under chunked LoD with skirts (detail.pixel_error, detail.lod_view=levels)",
                terrain_lod::build_terrain_scene,
            )
            .view("terrain_lod", "terrain_low", "low over the terrain, looking to the horizon", terrain_lod::view_low())
            .view("terrain_lod", "terrain_high", "high above, the whole terrain in view", terrain_lod::view_high())
            .spawnable("lod_rock", "LoD rock (three levels)", lod_objects::spawn_rock)
            .part("rocks", "a field of LoD rocks on the ground", rock_field::build_rocks_part)
            .panel(panel::panel)
            .shortcut("Panel: detail.mode", "flat, normal, parallax, steep, steps, displacement")
            .shortcut("Panel: detail.lod_view", "colour the LoD rocks and terrain chunks by level")
            .systems(
                Update,
                (
                    room::update_textures,
                    room::update_room,
                    lod_objects::choose_levels,
                    terrain_lod::generate,
                    terrain_lod::refine,
                    publish_counters,
                )
                    .chain()
                    .after(SandboxSystems::Camera),
            );
        // Part 3: the four images from both viewpoints, and displacement beside them.
        for view in ["wall", "middle"] {
            for (mode, about) in BENCH_MODES {
                chapter = chapter.bench_case(
                    BenchCase::new(
                        &format!("{view}_{mode}"),
                        about,
                        "room",
                        &[&format!("detail.mode={mode}")],
                    )
                    .view(view)
                    .frames(8)
                    .with_image(),
                );
            }
        }
        let _ = chapter;
        app.add_systems(
            Update,
            terrain_lod::mark_busy
                .after(terrain_lod::refine)
                .after(SandboxSystems::Camera),
        );
        app.init_resource::<room::Room>()
            .init_resource::<lod_objects::LodStats>()
            .init_resource::<lod_objects::RockMeshes>()
            .init_resource::<terrain_lod::TerrainLod>();
        if app.get_sub_app(bevy::render::RenderApp).is_some() {
            app.add_plugins((
                MaterialPlugin::<material::RoomMaterial>::default(),
                MaterialPlugin::<lod_objects::LodMaterial>::default(),
                MaterialPlugin::<terrain_lod::ChunkMaterial>::default(),
            ));
        }
    }
}

/// The image types of Part 3 (and displacement): mode and what it shows.
const BENCH_MODES: &[(&str, &str)] = &[
    (
        "steps",
        "steep parallax's ray steps as grey (Part 2's view)",
    ),
    ("flat", "texture and shading, the original normal"),
    ("normal", "texture, normal mapped (Part 1)"),
    (
        "steep",
        "texture, normal and steep parallax mapped (Part 2)",
    ),
    (
        "displacement",
        "finely tessellated surfaces displaced in the vertex shader",
    ),
];

/// The chapter's counters for `--timings` and `sandbox bench`.
fn publish_counters(
    lod: Res<lod_objects::LodStats>,
    terrain: Res<terrain_lod::TerrainLod>,
    mut counters: ResMut<FrameCounters>,
) {
    if lod.objects > 0 {
        counters.set("detail.lod_objects", lod.objects as f64);
        counters.set("detail.lod_fading", lod.fading as f64);
        counters.set("detail.lod_triangles", lod.triangles as f64);
        counters.set("detail.lod_finest_triangles", lod.finest_triangles as f64);
    }
    if terrain.field.is_some() {
        let s = terrain.stats;
        counters.set("detail.terrain_chunks", s.chunks as f64);
        counters.set("detail.terrain_triangles", s.triangles as f64);
        counters.set("detail.terrain_full_triangles", s.full_triangles as f64);
    }
}
