//! Chapter 13 so far: the palette's fountain carries a mesh of four corners per particle, a new
//! count rebuilds it, and in the pool its jet splashes the water where the CPU reference says
//! the drops land.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::particles::{FountainParticles, ParticlesParams, StatelessFountain, stateless};
use graphics_sandbox::sandbox::spawn;

fn particle_vertices(app: &mut App) -> Vec<usize> {
    let mut q = app.world_mut().query_filtered::<&Mesh3d, With<FountainParticles>>();
    let handles: Vec<Handle<Mesh>> = q.iter(app.world()).map(|m| m.0.clone()).collect();
    let meshes = app.world().resource::<Assets<Mesh>>();
    handles.iter().map(|h| meshes.get(h).map_or(0, |m| m.count_vertices())).collect()
}

#[test]
fn a_placed_fountain_has_four_corners_per_particle_and_follows_the_count() {
    let mut app = harness::minimal("fountain");
    app.world_mut().resource_mut::<ParticlesParams>().count = 5000;
    let e = spawn::spawn_at(app.world_mut(), "fountain", Vec3::new(3.0, 0.0, 1.0)).unwrap();
    step(&mut app, 1);
    assert_eq!(app.world().get::<StatelessFountain>(e).unwrap().count, 5000);
    assert_eq!(particle_vertices(&mut app), vec![20_000]);
    app.world_mut().resource_mut::<ParticlesParams>().count = 1000;
    step(&mut app, 1);
    assert_eq!(particle_vertices(&mut app), vec![4000]);
}

#[cfg(feature = "water")]
#[test]
fn the_jet_in_the_pool_dips_the_water_on_the_ring_where_drops_land() {
    use graphics_sandbox::water::{WaterParams, WaterSim, WaterSurface};
    let mut app = harness::minimal("fountain-pool");
    app.world_mut().resource_mut::<WaterParams>().resolution = 128;
    app.world_mut().write_message(graphics_sandbox::sandbox::LoadScene("pool".into()));
    step(&mut app, 2);
    let mut q = app.world_mut().query_filtered::<&GlobalTransform, With<StatelessFountain>>();
    let nozzle = q.iter(app.world()).next().expect("the pool has a fountain").translation() + Vec3::Y * 0.15;
    // No drops from the scene's opening splashes: only the jet.
    app.world_mut().resource_mut::<WaterSim>().pending.clear();
    app.world_mut().resource_mut::<WaterSim>().fixed_steps = Some(1);
    {
        let mut s = app.world_mut().resource_mut::<WaterSurface>();
        s.h.iter_mut().for_each(|h| *h = 0.0);
    }
    step(&mut app, 20);
    let p = app.world().resource::<ParticlesParams>().clone();
    let f = p.fountain(nozzle);
    let ring: Vec<f32> = (0..500).filter_map(|id| stateless::landing(&f, id, 0.0)).map(|(at, _)| at.xz().distance(nozzle.xz())).collect();
    let (lo, hi) = ring.iter().fold((f32::MAX, 0.0f32), |(a, b), &r| (a.min(r), b.max(r)));
    let s = app.world().resource::<WaterSurface>();
    let dip_on_ring = (0..64).map(|k| {
        let a = k as f32 / 64.0 * std::f32::consts::TAU;
        let r = 0.5 * (lo + hi);
        s.height_at(nozzle.x + r * a.cos(), nozzle.z + r * a.sin())
    });
    let lowest = dip_on_ring.fold(0.0f32, f32::min);
    assert!(lowest < -1e-4, "no dip where the drops land (ring {lo:.2} to {hi:.2}): {lowest}");
    let far = s.height_at(nozzle.x + 7.0, nozzle.z + 7.0).abs();
    assert!(far < lowest.abs(), "the far corner moved more than the ring: {far}");
}
