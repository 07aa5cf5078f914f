//! The water's systems: keys and clicks, the CFL guard, the fixed-step simulation (CPU
//! reference or the GPU job), the height field read back and published, and what floats.

use super::*;

/// The pool's surface in the core's height fields while the pool is in the world.
pub(super) fn publish_surface(
    surface: Res<WaterSurface>,
    mut fields: ResMut<crate::sandbox::HeightFields>,
) {
    if !surface.is_changed() {
        return;
    }
    if surface.present && surface.n >= 2 {
        fields.publish_as(ID, surface.field(), true);
        // The pool's floor under it, for what swims or sinks.
        fields.publish(
            FLOOR_SOURCE,
            crate::sandbox::HeightField::new(
                2,
                surface.centre.xz(),
                POOL_SIZE,
                vec![surface.centre.y - POOL_DEPTH; 4],
            ),
        );
    } else {
        fields.withdraw(ID);
        fields.withdraw(FLOOR_SOURCE);
    }
}

/// Checks the wave constants of a world's `WaterParams` (used by `--set` before running).
pub fn check_params(world: &World) -> Result<(), String> {
    world.get_resource::<WaterParams>().map_or(Ok(()), |p| {
        p.constants().check().map_err(|e| format!("water: {e}"))
    })
}

pub(super) fn keys(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Res<crate::sandbox::input::PointerState>,
    mut params: ResMut<WaterParams>,
    surface: Res<WaterSurface>,
) {
    if surface.present && !pointer.keyboard_captured && keys.just_pressed(KeyCode::KeyP) {
        params.paused = !params.paused;
    }
}

/// A constant change that breaks the CFL condition is undone, with a message.
pub(super) fn refuse_unstable(
    mut params: ResMut<WaterParams>,
    mut sim: ResMut<WaterSim>,
    mut toasts: ResMut<toast::Toasts>,
) {
    if !params.is_changed() && sim.last_good.is_some() {
        return;
    }
    match params.constants().check() {
        Ok(()) => {
            sim.last_good = Some(params.clone());
            sim.refused = None;
        }
        Err(e) => {
            let msg = format!("refused: {e}");
            warn!("water {msg}");
            toasts.push(msg.clone());
            sim.refused = Some(msg);
            let good = sim.last_good.clone().unwrap_or_default();
            let p = params.bypass_change_detection();
            (p.c, p.dt, p.ds, p.damping) = (good.c, good.dt, good.ds, good.damping);
        }
    }
}

pub(super) fn click_splash(world: &mut World) {
    if !world.resource::<WaterSurface>().present {
        return;
    }
    let buttons = world.resource::<ButtonInput<MouseButton>>().clone();
    if !buttons.pressed(MouseButton::Left)
        || world
            .resource::<crate::sandbox::spawn::Palette>()
            .armed
            .is_some()
    {
        return;
    }
    let Some((cursor, ray)) = crate::sandbox::input::cursor_ray(world) else {
        return;
    };
    if world
        .resource::<crate::sandbox::input::PointerState>()
        .blocks(Some(cursor))
    {
        return;
    }
    let centre = world.resource::<WaterSurface>().centre;
    let Some(t) = crate::sandbox::pick::ray_plane_y(ray.origin, *ray.direction, centre.y) else {
        return;
    };
    let at = ray.origin + *ray.direction * t;
    if !over_pool(centre, at.x, at.z) {
        return;
    }
    let moved = world
        .resource::<bevy::input::mouse::AccumulatedMouseMotion>()
        .delta
        .length()
        > 2.0;
    if buttons.just_pressed(MouseButton::Left) || moved {
        let p = world.resource::<WaterParams>().clone();
        let cell = POOL_SIZE / p.resolution as f32;
        let height = if buttons.just_pressed(MouseButton::Left) {
            p.splash_height
        } else {
            p.splash_height * 0.3
        };
        world.write_message(WaterSplash {
            at,
            radius: p.splash_radius * cell,
            height,
        });
        world
            .resource_mut::<crate::sandbox::input::PointerState>()
            .drag_orbits = false;
    }
}

/// Splashes in, steps forward (CPU or GPU), and the heights out.
pub(super) fn simulate(
    mut commands: Commands,
    time: Res<Time>,
    params: Res<WaterParams>,
    mut sim: ResMut<WaterSim>,
    mut surface: ResMut<WaterSurface>,
    mut splashes: MessageReader<WaterSplash>,
    mut images: Option<ResMut<Assets<Image>>>,
    gpu_state: Option<ResMut<gpu::WaterGpu>>,
    bodies: Query<(), With<WaterBody>>,
    placement: Res<PoolPlacement>,
) {
    surface.present = !bodies.is_empty();
    if surface.centre != placement.centre {
        surface.centre = placement.centre;
    }
    let mut gpu_state = gpu_state;
    if !surface.present {
        if sim.images.is_some() || sim.cpu.is_some() {
            if let Some(e) = sim.readback.take() {
                commands.entity(e).try_despawn();
            }
            let mut clock = sim.clock.clone();
            clock.reset();
            *sim = WaterSim {
                clock,
                last_good: sim.last_good.clone(),
                ..default()
            };
            *surface = WaterSurface::default();
        }
        if let Some(g) = gpu_state.as_mut() {
            g.n = 0;
            g.steps = 0;
        }
        splashes.clear();
        return;
    }
    let n = params.resolution.clamp(2, 2048);
    if sim.n != n {
        sim.n = n;
        sim.current = 0;
        sim.clock.reset();
        match (images.as_mut(), gpu_state.is_some()) {
            (Some(images), true) => {
                let a = images.add(gpu::state_image(n));
                let b = images.add(gpu::state_image(n));
                sim.images = Some([a, b]);
                sim.cpu = None;
                let readback = (
                    Readback::texture(sim.images.as_ref().unwrap()[0].clone()),
                    ChapterReadback(ID),
                    Name::new("water readback"),
                );
                let observer_target = commands.spawn(readback).id();
                commands.entity(observer_target).observe(read_heights);
                if let Some(e) = sim.readback.replace(observer_target) {
                    commands.entity(e).try_despawn();
                }
            }
            _ => sim.cpu = Some(WaveField::new(n)),
        }
        *surface = WaterSurface {
            n,
            h: vec![0.0; (n * n) as usize],
            steps: 0,
            present: true,
            centre: placement.centre,
        };
    }
    let cell = POOL_SIZE / n as f32;
    for s in splashes.read() {
        if !surface.inside(s.at.x, s.at.z) {
            continue;
        }
        let c = surface.cell(s.at.x, s.at.z);
        sim.pending.push(Splash {
            x: c.x,
            y: c.y,
            radius: (s.radius / cell).max(1.0),
            amplitude: s.height,
        });
    }
    let k = params.constants();
    sim.clock.step = k.dt;
    sim.clock.max_steps = params.max_steps;
    sim.clock.paused = params.paused || k.check().is_err();
    let steps = sim.clock.advance(time.delta_secs());
    let take = if steps > 0 {
        sim.pending.len().min(gpu::MAX_SPLASHES)
    } else {
        0
    };
    let now: Vec<Splash> = sim.pending.drain(..take).collect();
    if let Some(cpu) = sim.cpu.as_mut() {
        for s in &now {
            cpu.splash(s);
        }
        for _ in 0..steps {
            cpu.step(&k);
        }
        surface.h.clone_from(&cpu.h);
    }
    if let (Some(imgs), Some(g)) = (sim.images.clone(), gpu_state.as_mut()) {
        **g = gpu::WaterGpu {
            images: imgs.clone(),
            n,
            constants: k,
            steps,
            first: sim.current,
            splashes: now,
        };
        sim.current = (sim.current + steps as usize) % 2;
        if let Some(e) = sim.readback {
            commands
                .entity(e)
                .insert(Readback::texture(imgs[sim.current].clone()));
        }
    }
    surface.steps += steps as u64;
}

pub(super) fn read_heights(ev: On<ReadbackComplete>, mut surface: ResMut<WaterSurface>) {
    let n = surface.n as usize;
    if let Some(h) = gpu::heights(&ev.data)
        && h.len() == n * n
    {
        surface.h = h;
    }
}

pub(super) fn bob(surface: Res<WaterSurface>, mut q: Query<(&mut Transform, &Floating)>) {
    if !surface.present {
        return;
    }
    for (mut t, f) in &mut q {
        t.translation.y =
            surface.centre.y + surface.height_at(t.translation.x, t.translation.z) + f.offset;
    }
}
