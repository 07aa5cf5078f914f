//! The fountain spawnable and the particle scenes.

use super::*;

pub(super) fn spawn_fountain(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<ParticlesParams>()
        .cloned()
        .unwrap_or_default();
    let nozzle = ctx.mesh(Cylinder::new(0.12, 0.3).mesh().resolution(16));
    let stone = ctx.color(Color::srgb(0.75, 0.72, 0.68));
    let mesh = ctx.mesh(fountain::particle_mesh(p.count));
    let color = LinearRgba::from(p.color).with_alpha(p.alpha);
    let origin = at + Vec3::Y * 0.3;
    let material = ctx
        .world
        .resource_mut::<Assets<FountainMaterial>>()
        .add(FountainMaterial {
            fountain: FountainUniform::new(&p.fountain(origin), color, 0.0, p.blur, p.width),
        });
    let particles = ctx
        .world
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            Transform::IDENTITY,
            NoFrustumCulling,
            FountainParticles,
            bevy::camera::visibility::RenderLayers::layer(crate::sandbox::camera::EFFECTS_LAYER),
            Name::new("fountain particles"),
        ))
        .id();
    ctx.spawn((
        Mesh3d(nozzle),
        MeshMaterial3d(stone),
        Transform::from_translation(at + Vec3::Y * 0.15),
        StatelessFountain { count: p.count },
        // Its particles live in the render world: picked by the nozzle and the jet's foot.
        crate::sandbox::spawn::PickShape::cuboid(Vec3::Y * 0.35, Vec3::new(0.35, 0.5, 0.35)),
        Name::new("fountain"),
    ))
    .add_child(particles)
    .id()
}

pub(super) fn build_die_scene(ctx: &mut SceneCtx) {
    ctx.ground(200.0);
    ctx.sun(7000.0);
    die_world::spawn_die_box(ctx, Vec3::new(0.0, 0.6, 0.0));
    ctx.set_view(View {
        focus: Vec3::new(0.0, 0.8, 0.0),
        yaw: 0.4,
        pitch: 0.75,
        distance: 6.0,
    });
}

pub(super) fn build_scene(ctx: &mut SceneCtx) {
    ctx.ground(400.0);
    ctx.sun(6000.0);
    spawn_fountain(ctx, Vec3::new(-2.5, 0.0, 0.0));
    // The stateful jet beside it, aimed over a ball it bounces off.
    emitter::spawn_emitter(ctx, Vec3::new(1.0, 0.0, 0.0));
    let ball = ctx.mesh(Sphere::new(0.6).mesh().uv(32, 18));
    let red = ctx.color(Color::srgb(0.8, 0.2, 0.15));
    ctx.spawn((
        Mesh3d(ball),
        MeshMaterial3d(red),
        Transform::from_xyz(3.4, 0.6, 0.0),
        emitter::ParticleCollider { radius: 0.6 },
        Name::new("ball"),
    ));
    // Behind them a point-sampled object (its n follows the distance) and a billboard grove.
    cloud::spawn_cloud(ctx, Vec3::new(-1.0, 0.0, -5.0));
    billboards::spawn_grove(ctx, Vec3::new(0.0, 0.0, -22.0));
    ctx.set_view(View {
        focus: Vec3::new(0.5, 1.2, 0.0),
        yaw: 0.3,
        pitch: 0.18,
        distance: 11.0,
    });
}

/// The composed scenes' fountain: standing at the site's centre (in the pool, its jet splashes
/// the water).
pub(super) fn build_fountain_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    spawn_fountain(ctx, site.centre);
}

/// The composed scenes' table with the die in its box on top, at the site's centre.
pub(super) fn build_table_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    const TOP: f32 = 0.8;
    let wood = ctx.color(Color::srgb(0.45, 0.3, 0.18));
    let top = ctx.mesh(Cuboid::new(
        2.0 * die_world::BOX_HALF.x + 0.8,
        0.08,
        2.0 * die_world::BOX_HALF.z + 0.8,
    ));
    let leg = ctx.mesh(Cuboid::new(0.1, TOP - 0.04, 0.1));
    let c = site.centre;
    ctx.spawn((
        Mesh3d(top),
        MeshMaterial3d(wood.clone()),
        Transform::from_translation(c + Vec3::Y * (TOP - 0.04)),
        Name::new("table"),
    ));
    let (lx, lz) = (die_world::BOX_HALF.x + 0.25, die_world::BOX_HALF.z + 0.25);
    for (x, z) in [(-lx, -lz), (lx, -lz), (lx, lz), (-lx, lz)] {
        ctx.spawn((
            Mesh3d(leg.clone()),
            MeshMaterial3d(wood.clone()),
            Transform::from_translation(c + Vec3::new(x, (TOP - 0.04) / 2.0, z)),
            Name::new("table leg"),
        ));
    }
    die_world::spawn_die_box(ctx, c + Vec3::Y * (TOP + 0.05));
}
