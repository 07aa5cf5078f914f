//! The chapter switches where systems gated by `chapter_enabled` cannot look: the registry's
//! on/off state mirrored into [`ChapterSwitches`] (and into the render world), and what the
//! core turns off with a chapter besides its jobs: the cameras ([`ChapterCamera`]) and the
//! GPU readbacks ([`ChapterReadback`]) it owns.

use crate::sandbox::registry::Registry;
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::gpu_readback::Readback;

/// Which chapters are switched on: the registry's [`Registry::is_enabled`] for every group,
/// copied at the end of each frame (in `Last`, so it holds what the frame ends with) and
/// extracted to the render world, where the registry is not. Render-world code of any chapter
/// (a draw, a pass that is not a [`super::GpuJob`]) returns early when
/// `!switches.is_on(ID)`; main-world code should keep using `chapter_enabled(ID)`.
#[derive(Resource, Clone, Default, Debug, PartialEq, ExtractResource)]
pub struct ChapterSwitches {
    on: Vec<&'static str>,
}

impl ChapterSwitches {
    /// The switches as the registry has them.
    pub fn from_registry(registry: &Registry) -> Self {
        Self {
            on: registry
                .groups
                .iter()
                .filter(|g| g.enabled)
                .map(|g| g.id)
                .collect(),
        }
    }

    /// Is the chapter (or the core group) `id` on? False for an unknown id.
    pub fn is_on(&self, id: &str) -> bool {
        self.on.contains(&id)
    }
}

/// On a camera a chapter spawns for its own rendering (the water's reflection and refraction
/// cameras, the impostors' portrait cameras): it does not render while the chapter is off,
/// and is active again when the chapter is switched back on (if it was when switched off).
#[derive(Component, Clone, Copy, Debug)]
pub struct ChapterCamera(pub &'static str);

/// Remembers that the core deactivated a [`ChapterCamera`].
#[derive(Component)]
struct SwitchedOff;

/// On an entity whose [`Readback`] a chapter keeps (and re-inserts every frame it runs): the
/// readback, which would copy every frame, is taken off while the chapter is off.
#[derive(Component, Clone, Copy, Debug)]
pub struct ChapterReadback(pub &'static str);

/// [`ChapterSwitches`], kept and extracted, and the cameras and readbacks switched with their
/// chapters. Added by the core; works without a render app.
pub struct ChapterSwitchesPlugin;

impl Plugin for ChapterSwitchesPlugin {
    fn build(&self, app: &mut App) {
        // Early in PostUpdate, before transforms propagate: a camera switched back on must be
        // active when Bevy builds the sun's shadow cascades for the active views (after
        // propagation). Switched on later (this ran in `Last`), it was extracted as a view
        // with no cascades, and with the sun's shadows on Bevy's `prepare_lights` panicked
        // (the water's mirrors at `low`, which render every other frame, switched back on).
        app.init_resource::<ChapterSwitches>().add_systems(
            PostUpdate,
            (sync_switches, (switch_cameras, drop_readbacks))
                .chain()
                .before(bevy::transform::TransformSystems::Propagate),
        );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(ExtractResourcePlugin::<ChapterSwitches>::default());
            if let Some(render) = app.get_sub_app_mut(RenderApp) {
                render.init_resource::<ChapterSwitches>();
            }
        }
    }
}

fn sync_switches(registry: Option<Res<Registry>>, mut switches: ResMut<ChapterSwitches>) {
    let Some(registry) = registry else { return };
    // Changed (and so extracted) only when a switch moved.
    switches.set_if_neq(ChapterSwitches::from_registry(&registry));
}

fn switch_cameras(
    mut commands: Commands,
    switches: Res<ChapterSwitches>,
    mut cameras: Query<(Entity, &ChapterCamera, &mut Camera, Has<SwitchedOff>)>,
) {
    for (e, owner, mut camera, switched_off) in &mut cameras {
        let on = switches.is_on(owner.0);
        if !on && camera.is_active {
            camera.is_active = false;
            commands.entity(e).insert(SwitchedOff);
        } else if on && switched_off {
            camera.is_active = true;
            commands.entity(e).remove::<SwitchedOff>();
        }
    }
}

fn drop_readbacks(
    mut commands: Commands,
    switches: Res<ChapterSwitches>,
    readbacks: Query<(Entity, &ChapterReadback), With<Readback>>,
) {
    for (e, owner) in &readbacks {
        if !switches.is_on(owner.0) {
            commands.entity(e).remove::<Readback>();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sandbox::registry::SandboxAppExt;

    fn app() -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_plugins(ChapterSwitchesPlugin);
        app.add_core_group("sandbox", "Sandbox", "core");
        app.add_chapter("water", "Water", "w");
        app.add_chapter("fish", "Fish", "f");
        app.update();
        app
    }

    #[test]
    fn the_switches_follow_the_registry() {
        let mut app = app();
        let s = app.world().resource::<ChapterSwitches>().clone();
        assert!(s.is_on("sandbox") && s.is_on("water") && s.is_on("fish") && !s.is_on("nothing"));
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled("water", false);
        app.update();
        let s = app.world().resource::<ChapterSwitches>();
        assert!(!s.is_on("water") && s.is_on("fish"));
    }

    #[test]
    fn a_chapter_camera_is_off_with_its_chapter_and_back_as_it_was() {
        let mut app = app();
        let active = app
            .world_mut()
            .spawn((Camera::default(), ChapterCamera("water")))
            .id();
        let idle = app
            .world_mut()
            .spawn((
                Camera {
                    is_active: false,
                    ..default()
                },
                ChapterCamera("water"),
            ))
            .id();
        let other = app
            .world_mut()
            .spawn((Camera::default(), ChapterCamera("fish")))
            .id();
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled("water", false);
        app.update();
        let is_active = |app: &App, e: Entity| app.world().get::<Camera>(e).unwrap().is_active;
        assert!(!is_active(&app, active) && !is_active(&app, idle) && is_active(&app, other));
        app.update();
        assert!(!is_active(&app, active));
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled("water", true);
        app.update();
        assert!(
            is_active(&app, active),
            "the camera that was active is active again"
        );
        assert!(!is_active(&app, idle), "the one that was not stays off");
    }

    #[test]
    fn a_chapter_readback_is_taken_off_while_its_chapter_is_off() {
        let mut app = app();
        let e = app
            .world_mut()
            .spawn((
                Readback::buffer(Handle::default()),
                ChapterReadback("water"),
            ))
            .id();
        let kept = app
            .world_mut()
            .spawn(Readback::buffer(Handle::default()))
            .id();
        app.update();
        assert!(app.world().get::<Readback>(e).is_some());
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled("water", false);
        app.update();
        assert!(app.world().get::<Readback>(e).is_none());
        assert!(
            app.world().get::<Readback>(kept).is_some(),
            "a readback of no chapter stays"
        );
    }
}
