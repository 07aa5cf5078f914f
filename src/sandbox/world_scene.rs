//! The `world` scene: every chapter's part in one place, the book's terrain scene grown up.
//!
//! The core names the sites (where the pool, the caves, the table stand) and asks for each
//! registered part by its site's name ([`super::placement`]); it knows no chapter. A part whose
//! chapter is not in the build is left out; one whose chapter is off is built hidden and shows
//! when the chapter is switched on.

use super::SceneCtx;
use super::camera::View;
use super::placement::{Site, Sites};
use super::registry::Registry;
use bevy::prelude::*;

/// The parts of the world, in the order they are built (the ground before what stands on it).
pub const PARTS: [&str; 12] = [
    "terrain",
    "caves",
    "pool",
    "fountain",
    "school",
    "forest",
    "trees",
    "walker",
    "table",
    "turntable",
    "rocks",
    "sky",
];

/// Where the pool's water stands at rest: in a valley a little above the terrain's sea (the
/// terrain's colouring puts water below its sea level, with noise of a few metres).
pub const POOL: Vec3 = Vec3::new(-40.0, 2.5, 35.0);
/// The middle of the caves' hill.
pub const CAVES: Vec3 = Vec3::new(52.0, 0.0, -52.0);
/// The middle of the walkers' path; y is its ground, pressed flat.
pub const WALK: Vec3 = Vec3::new(-22.0, 1.0, 10.0);
/// The middle of the table's clearing; y is the clearing's ground.
pub const TABLE: Vec3 = Vec3::new(-19.0, 0.6, 24.0);
/// The turntable's plinth, on the table's clearing (the same ground level).
pub const TURNTABLE: Vec3 = Vec3::new(-15.8, 0.6, 27.8);
/// The middle of the field of rocks, east of the middle towards the caves' hill.
pub const ROCKS: Vec3 = Vec3::new(20.0, 0.0, 2.0);

/// The world's sites. The terrain is 200 m a side at the origin; the pool lies in a valley
/// pressed to its water level, the caves' hill at the north-east edge, a clearing with the
/// table and the turntable beside the pool, the walker's path and a grove of chapter 4's trees
/// before them, a field of rocks east of the middle.
pub fn sites() -> Sites {
    Sites(vec![
        Site::area("terrain", Vec3::ZERO, Vec2::splat(100.0)),
        // The caves' grid reaches 5 m below its ground level (its bedrock); the terrain is
        // pressed under that inside its walls, so it never shows through a cave's floor.
        Site::flat("caves", CAVES, Vec2::splat(36.0), 14.0)
            .with_pit(Vec2::splat(35.5), 6.0)
            .with_ground(CAVES.y + 1.5),
        // The deck reaches 13 m from the middle; the terrain under the 16 m basin and a metre
        // and a half of the deck round it is pressed below the basin's floor, so not even a
        // coarse terrain's bilinear slope rises through the water by the walls.
        // The deck's top is 0.3 m above the water; the ground round it just under that, above
        // the terrain's sea.
        Site::flat("pool", POOL, Vec2::splat(13.0), 16.0)
            .with_pit(Vec2::splat(9.5), 2.2)
            .with_ground(POOL.y + 0.25),
        Site::spot("fountain", POOL + Vec3::Y * -0.3, Vec2::splat(0.5)),
        Site::spot("school", POOL + Vec3::Y * -0.8, Vec2::splat(7.5)),
        Site::area("forest", Vec3::ZERO, Vec2::splat(96.0)),
        Site::spot("trees", Vec3::new(-8.0, 0.0, 44.0), Vec2::new(9.0, 4.0)),
        Site::flat("walker", WALK, Vec2::new(6.5, 2.5), 10.0),
        Site::flat("table", TABLE, Vec2::splat(3.0), 7.0),
        Site::flat("turntable", TURNTABLE, Vec2::splat(1.5), 5.0),
        Site::spot("rocks", ROCKS, Vec2::new(9.0, 7.0)),
        Site::area("sky", Vec3::ZERO, Vec2::splat(100.0)),
    ])
}

/// The named views of the world (registered with the scene).
pub fn views() -> [(&'static str, &'static str, View); 8] {
    [
        (
            "world_overview",
            "the whole terrain from above the south-east: pool, forest and the caves' hill",
            View {
                focus: Vec3::new(0.0, 4.0, 0.0),
                yaw: 0.75,
                pitch: 0.55,
                distance: 230.0,
            },
        ),
        (
            "world_pool",
            "close to the pool: its water, the fountain's jet and the fish",
            View {
                focus: POOL,
                yaw: 0.9,
                pitch: 0.45,
                distance: 26.0,
            },
        ),
        (
            "world_caves",
            "the caves' hill and its mouths from the forest's side",
            View {
                focus: CAVES + Vec3::new(0.0, 8.0, 0.0),
                yaw: -0.6,
                pitch: 0.3,
                distance: 90.0,
            },
        ),
        (
            "world_sunset",
            "west over the pool into the evening sun (with --set sky.time=19.5)",
            View {
                focus: POOL + Vec3::new(-10.0, 4.0, 0.0),
                yaw: std::f32::consts::FRAC_PI_2,
                pitch: 0.1,
                distance: 45.0,
            },
        ),
        (
            "world_walk",
            "the skinned walker and the pose-blended one on their path by the pool",
            View {
                focus: WALK + Vec3::new(0.0, 1.0, 0.0),
                yaw: 0.35,
                pitch: 0.45,
                distance: 12.0,
            },
        ),
        (
            "world_forest",
            "inside the forest: chapter 4's whole trees near, chapter 6's instances, chapter 13's impostors far",
            View {
                focus: Vec3::new(10.0, 6.0, 30.0),
                yaw: 2.6,
                pitch: 0.12,
                distance: 14.0,
            },
        ),
        (
            "world_rocks",
            "chapter 10's field of LoD rocks before the caves' hill (detail.lod_view=levels colours their levels)",
            View {
                focus: ROCKS + Vec3::new(3.0, 7.0, -2.0),
                yaw: -0.8,
                pitch: 0.5,
                distance: 30.0,
            },
        ),
        (
            "world_table",
            "the die on its table in its clearing, seen from the pool's deck",
            View {
                focus: TABLE + Vec3::new(0.0, 1.0, 0.0),
                yaw: -0.9,
                pitch: 0.35,
                distance: 12.0,
            },
        ),
    ]
}

/// Builds the registered part named `name` at the site of that name, as a part of its chapter.
/// False (and nothing built) when there is no such site or no part of that name in this build.
pub fn build_part(ctx: &mut SceneCtx, name: &str) -> bool {
    let Some(site) = ctx
        .world
        .get_resource::<Sites>()
        .and_then(|s| s.get(name))
        .cloned()
    else {
        return false;
    };
    let Some((build, group)) = ctx
        .world
        .resource::<Registry>()
        .part(name)
        .map(|p| (p.build, p.group))
    else {
        return false;
    };
    let mut inner = SceneCtx::new(ctx.world, group);
    build(&mut inner, &site);
    true
}

pub(crate) fn build_world(ctx: &mut SceneCtx) {
    ctx.world.insert_resource(sites());
    // A plain of grass below the terrain's sea, out to the horizon (no grid: it is land).
    let plain = ctx.mesh(Plane3d::default().mesh().size(1600.0, 1600.0).build());
    let grass = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.33, 0.40, 0.26),
        perceptual_roughness: 0.95,
        ..default()
    });
    ctx.spawn((
        Mesh3d(plain),
        MeshMaterial3d(grass),
        Transform::from_xyz(0.0, -2.5, 0.0),
        super::scene::Ground,
        Name::new("plain"),
    ));
    ctx.sun(9000.0);
    for name in PARTS {
        build_part(ctx, name);
    }
    ctx.set_view(views()[1].2);
}
