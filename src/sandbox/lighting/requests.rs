//! Who wants the G-buffer and which cameras the lighting pass paints: the consumer API. Nothing
//! asked, nothing runs.
//!
//! Reading is world-wide ([`LightingRequests`]: every sandbox camera then carries a G-buffer);
//! painting is per camera ([`Painted`], a component), so two cameras can be painted in two
//! styles, or one painted and the other not, each from its own point of view.

use super::style::LightingStyle;
use bevy::prelude::*;
use std::collections::BTreeSet;

/// The readers of the G-buffer, by id (a chapter's id). A chapter asks for the G-buffer when it
/// reads it ([`ask_gbuffer`](Self::ask_gbuffer)); while any reader asks, every sandbox camera
/// has one. Painting is asked per camera with [`Painted`].
#[derive(Resource, Default, Debug, Clone)]
pub struct LightingRequests {
    readers: BTreeSet<&'static str>,
}

impl LightingRequests {
    /// `consumer` reads the G-buffer from now on.
    pub fn ask_gbuffer(&mut self, consumer: &'static str) {
        self.readers.insert(consumer);
    }

    /// `consumer` no longer reads the G-buffer.
    pub fn drop_gbuffer(&mut self, consumer: &'static str) {
        self.readers.remove(consumer);
    }

    /// Does `consumer` read the G-buffer?
    pub fn reads(&self, consumer: &str) -> bool {
        self.readers.contains(consumer)
    }

    /// Does any reader ask for the G-buffer (the sandbox cameras' G-buffer; a painted camera
    /// has one whatever this says)?
    pub fn gbuffer_wanted(&self) -> bool {
        !self.readers.is_empty()
    }

    /// The readers, for the overlay and logs.
    pub fn readers(&self) -> Vec<&'static str> {
        self.readers.iter().copied().collect()
    }
}

/// On a camera: the lighting pass paints its view with `style`, from the camera's own
/// transform and projection; the camera gets a G-buffer with it, and renders without MSAA.
/// `by` names the painter (a chapter's id), so that a painter takes back only its own.
#[derive(Component, Clone, Debug, PartialEq, Reflect)]
#[reflect(Component, Debug, PartialEq)]
pub struct Painted {
    pub by: &'static str,
    pub style: LightingStyle,
}

/// Is any camera painted (a run condition)?
pub fn any_painted(painted: Query<(), With<Painted>>) -> bool {
    !painted.is_empty()
}

/// Paints every camera `cameras` yields with `style` by `painter`, or (`None`) takes back
/// `painter`'s painting from them; a camera painted by someone else is left as it is.
pub fn paint_cameras<'a>(
    commands: &mut Commands,
    painter: &'static str,
    style: Option<&LightingStyle>,
    cameras: impl IntoIterator<Item = (Entity, Option<&'a Painted>)>,
) {
    for (camera, painted) in cameras {
        match (style, painted) {
            (_, Some(p)) if p.by != painter => {}
            (Some(s), Some(p)) if p.style == *s => {}
            (Some(s), _) => {
                commands.entity(camera).insert(Painted {
                    by: painter,
                    style: s.clone(),
                });
            }
            (None, Some(_)) => {
                commands.entity(camera).remove::<Painted>();
            }
            (None, None) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::style::Shading;
    use super::*;

    #[test]
    fn the_gbuffer_is_wanted_while_any_reader_asks() {
        let mut r = LightingRequests::default();
        assert!(!r.gbuffer_wanted());
        r.ask_gbuffer("ao");
        r.ask_gbuffer("shadows");
        assert!(r.gbuffer_wanted() && r.reads("ao"));
        assert_eq!(r.readers(), vec!["ao", "shadows"]);
        r.drop_gbuffer("ao");
        r.drop_gbuffer("shadows");
        assert!(!r.gbuffer_wanted() && !r.reads("ao"));
    }

    #[test]
    fn a_painter_paints_and_takes_back_only_its_own_cameras() {
        let mut world = World::new();
        let npr = LightingStyle {
            shading: Shading::Registered("npr"),
            ..default()
        };
        let a = world.spawn_empty().id();
        let b = world
            .spawn(Painted {
                by: "other",
                style: LightingStyle::default(),
            })
            .id();
        let run = |world: &mut World, style: Option<&LightingStyle>| {
            let cams: Vec<(Entity, Option<Painted>)> = world
                .query::<(Entity, Option<&Painted>)>()
                .iter(world)
                .map(|(e, p)| (e, p.cloned()))
                .collect();
            let mut queue = bevy::ecs::world::CommandQueue::default();
            let mut commands = Commands::new(&mut queue, world);
            paint_cameras(
                &mut commands,
                "me",
                style,
                cams.iter().map(|(e, p)| (*e, p.as_ref())),
            );
            queue.apply(world);
        };
        run(&mut world, Some(&npr));
        assert_eq!(world.get::<Painted>(a).map(|p| p.by), Some("me"));
        assert_eq!(world.get::<Painted>(b).map(|p| p.by), Some("other"));
        run(&mut world, None);
        assert!(world.get::<Painted>(a).is_none());
        assert_eq!(
            world.get::<Painted>(b).map(|p| p.by),
            Some("other"),
            "someone else's painting stays"
        );
    }
}
