//! Meshes and materials following the parameters, and the splashes on the water.

use super::*;

/// A new particle count rebuilds each fountain's mesh.
pub(super) fn rebuild_meshes(
    params: Res<ParticlesParams>,
    mut fountains: Query<(&mut StatelessFountain, &Children)>,
    mut particles: Query<&mut Mesh3d, With<FountainParticles>>,
    mut meshes: ResMut<Assets<Mesh>>,
) {
    if !params.is_changed() {
        return;
    }
    for (mut f, children) in &mut fountains {
        if f.count == params.count {
            continue;
        }
        f.count = params.count;
        let handle = meshes.add(fountain::particle_mesh(params.count));
        for c in children.iter() {
            if let Ok(mut m) = particles.get_mut(c) {
                m.0 = handle.clone();
            }
        }
    }
}

/// The time and the constants, and the nozzle where the fountain now stands.
pub(super) fn update_materials(
    time: Res<Time>,
    params: Res<ParticlesParams>,
    fountains: Query<(&GlobalTransform, &Children), With<StatelessFountain>>,
    particles: Query<&MeshMaterial3d<FountainMaterial>, With<FountainParticles>>,
    mut materials: ResMut<Assets<FountainMaterial>>,
) {
    // Wrapped so f32 time keeps its precision; the pattern jumps once every 1000 lifetimes.
    let t = time.elapsed_secs_wrapped() % (params.lifetime * 1000.0);
    let color = LinearRgba::from(params.color).with_alpha(params.alpha);
    for (gt, children) in &fountains {
        let origin = gt.translation() + Vec3::Y * 0.15;
        for c in children.iter() {
            if let Ok(m) = particles.get(c)
                && let Some(mut mat) = materials.get_mut(&m.0)
            {
                mat.fountain = FountainUniform::new(
                    &params.fountain(origin),
                    color,
                    t,
                    params.blur,
                    params.width,
                );
            }
        }
    }
}

/// Where the drops of each fountain land on a liquid surface (the core's height fields: the
/// pool's water): a few sampled particles a frame, each a small dip in it (the same landing
/// points the shader's parabolas reach).
pub(super) fn splash_water(
    params: Res<ParticlesParams>,
    fields: Res<crate::sandbox::HeightFields>,
    fountains: Query<&GlobalTransform, With<StatelessFountain>>,
    mut splashes: MessageWriter<crate::sandbox::Splash>,
    mut next: Local<u32>,
) {
    if !params.splash_water || !fields.fields.iter().any(|f| f.liquid && f.active) {
        return;
    }
    for gt in &fountains {
        let nozzle = gt.translation();
        // Drops land on the level of the liquid the fountain stands in.
        let Some(level) = fields
            .under(nozzle.x, nozzle.z)
            .filter(|(source, _)| fields.is_liquid(source))
            .map(|(_, f)| f.level)
        else {
            continue;
        };
        let f = params.fountain(nozzle + Vec3::Y * 0.15);
        for _ in 0..4 {
            *next = next.wrapping_add(7919);
            let id = *next % params.count.max(1);
            if let Some((at, _)) = stateless::landing(&f, id, level)
                && fields
                    .under(at.x, at.z)
                    .is_some_and(|(source, _)| fields.is_liquid(source))
            {
                splashes.write(crate::sandbox::Splash {
                    at,
                    radius: 0.07,
                    height: -0.006,
                });
            }
        }
    }
}
