//! Who wants the G-buffer and who wants the lighting pass to paint: the consumer API. Nothing
//! asked, nothing runs.

use super::style::LightingStyle;
use bevy::prelude::*;
use std::collections::BTreeSet;

/// The consumers of the screen-space lighting service, by id (a chapter's id). A chapter asks
/// for the G-buffer when it reads it ([`ask_gbuffer`](Self::ask_gbuffer)), and for the
/// lighting pass when it wants the picture painted from it ([`paint`](Self::paint), which
/// implies the G-buffer). While nobody asks, the camera has no G-buffer and neither pass runs.
#[derive(Resource, Default, Debug, Clone)]
pub struct LightingRequests {
    readers: BTreeSet<&'static str>,
    /// Painters in the order they last asked; the last one's style is painted.
    painters: Vec<(&'static str, LightingStyle)>,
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

    /// `consumer` wants the picture painted with `style` from now on. With several painters,
    /// the one that asked last wins; changing one's style does not move it.
    pub fn paint(&mut self, consumer: &'static str, style: LightingStyle) {
        match self.painters.iter_mut().find(|(c, _)| *c == consumer) {
            Some(p) => p.1 = style,
            None => self.painters.push((consumer, style)),
        }
    }

    /// `consumer` no longer wants the picture painted.
    pub fn stop_painting(&mut self, consumer: &'static str) {
        self.painters.retain(|(c, _)| *c != consumer);
    }

    /// The style `consumer` asked for, if it paints.
    pub fn style_of(&self, consumer: &str) -> Option<&LightingStyle> {
        self.painters
            .iter()
            .find(|(c, _)| *c == consumer)
            .map(|(_, s)| s)
    }

    /// Does `consumer` read the G-buffer?
    pub fn reads(&self, consumer: &str) -> bool {
        self.readers.contains(consumer)
    }

    /// Is the G-buffer wanted (a reader or a painter)?
    pub fn gbuffer_wanted(&self) -> bool {
        !self.readers.is_empty() || !self.painters.is_empty()
    }

    /// The style the lighting pass paints with, if anyone asked.
    pub fn style(&self) -> Option<&LightingStyle> {
        self.painters.last().map(|(_, s)| s)
    }

    /// Everyone asking, for the overlay and logs.
    pub fn consumers(&self) -> Vec<&'static str> {
        let mut all: Vec<&'static str> = self
            .readers
            .iter()
            .copied()
            .chain(self.painters.iter().map(|(c, _)| *c))
            .collect();
        all.sort();
        all.dedup();
        all
    }
}

#[cfg(test)]
mod tests {
    use super::super::style::Shading;
    use super::*;

    #[test]
    fn the_gbuffer_is_wanted_while_anyone_asks_and_the_last_painter_wins() {
        let mut r = LightingRequests::default();
        assert!(!r.gbuffer_wanted() && r.style().is_none());
        r.ask_gbuffer("ao");
        assert!(
            r.gbuffer_wanted() && r.style().is_none(),
            "reading does not paint"
        );
        let toon = LightingStyle {
            shading: Shading::Toon,
            ..default()
        };
        let gooch = LightingStyle {
            shading: Shading::Gooch,
            ..default()
        };
        r.paint("a", toon.clone());
        r.paint("b", gooch.clone());
        assert_eq!(r.style(), Some(&gooch));
        // Changing a's style does not put it in front.
        r.paint(
            "a",
            LightingStyle {
                ambient: 0.5,
                ..toon.clone()
            },
        );
        assert_eq!(r.style(), Some(&gooch));
        r.stop_painting("b");
        assert_eq!(r.style().map(|s| s.ambient), Some(0.5));
        assert_eq!(r.consumers(), vec!["a", "ao"]);
        r.stop_painting("a");
        r.drop_gbuffer("ao");
        assert!(!r.gbuffer_wanted());
    }
}
