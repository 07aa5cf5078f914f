//! Trees handed over by distance, a service of the core: a chapter that draws many trees at
//! once (chapter 6's instanced forest) publishes where they stand; a chapter that draws a tree
//! in full (chapter 4's L-system meshes) may take the ones near the camera, and one that draws
//! stand-ins (chapter 13's impostors) the ones far away. The drawer leaves out what was taken,
//! so every tree is drawn once, by one of the three, and none of them knows the others' types.
//!
//! A taker claims its tier every frame its chapter runs; the ring every chapter uses in a frame
//! (`near`, `far` and the eye they are measured from) is fixed at the start of the frame from
//! the claims of the frame before, so a chapter switched off gives its trees back to the
//! drawer a frame later, and all three agree on every tree within a frame.

use super::SandboxParams;
use super::camera::SandboxCamera;
use bevy::prelude::*;
use std::sync::Arc;

/// Which drawer a tree belongs to this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tier {
    /// Nearer than `near`: drawn in full by the near taker.
    Near,
    /// Drawn by the drawer of the many.
    Middle,
    /// At `far` or beyond: drawn as a stand-in by the far taker.
    Far,
}

/// One published tree: where it stands and how it looks (the drawer's own tree is `height`
/// tall at scale 1, standing on the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandedTree {
    pub position: Vec3,
    /// Rotation about +Y, radians.
    pub yaw: f32,
    pub scale: Vec3,
    /// Linear RGB: what the drawer multiplies its shades by.
    pub color: Vec3,
}

/// The distances that split the trees this frame, and the eye they are measured from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring {
    pub eye: Vec3,
    /// 0 when nobody takes the near trees.
    pub near: f32,
    /// Infinite when nobody takes the far trees.
    pub far: f32,
}

impl Default for Ring {
    fn default() -> Self {
        Self {
            eye: Vec3::ZERO,
            near: 0.0,
            far: f32::INFINITY,
        }
    }
}

impl Ring {
    /// The tier of a tree standing at `position`.
    pub fn tier(&self, position: Vec3) -> Tier {
        let d = self.eye.distance(position);
        if d < self.near {
            Tier::Near
        } else if d >= self.far {
            Tier::Far
        } else {
            Tier::Middle
        }
    }

    /// Does this ring hand any tree over?
    pub fn hands_over(&self) -> bool {
        self.near > 0.0 || self.far.is_finite()
    }
}

/// The service's state.
#[derive(Resource, Default, Clone)]
pub struct TreeHandOff {
    /// The published trees (empty when no drawer publishes), and their generation.
    pub trees: Arc<Vec<HandedTree>>,
    pub generation: u64,
    /// The chapter that published them.
    pub publisher: Option<&'static str>,
    /// The drawer's tree height at scale 1, metres.
    pub height: f32,
    /// This frame's ring.
    pub ring: Ring,
    /// The near taker's tree (its mesh and height at scale 1), for a far taker to portray.
    pub near_look: Option<(Handle<Mesh>, f32)>,
    /// Claims made this frame (near, far), and those of the frame before, in force now.
    claims: [Option<&'static str>; 2],
    claims_in_force: [Option<&'static str>; 2],
}

impl TreeHandOff {
    /// Publishes `trees` (a new generation) for `chapter`, its tree `height` tall.
    pub fn publish(&mut self, chapter: &'static str, trees: Vec<HandedTree>, height: f32) {
        self.trees = Arc::new(trees);
        self.publisher = Some(chapter);
        self.height = height;
        self.generation += 1;
    }

    /// Takes the trees back (when `chapter` published them).
    pub fn withdraw(&mut self, chapter: &str) {
        if self.publisher == Some(chapter) {
            self.trees = Arc::default();
            self.publisher = None;
            self.generation += 1;
        }
    }

    /// `chapter` draws the `tier` trees (near or far) this frame; claimed again every frame.
    pub fn claim(&mut self, tier: Tier, chapter: &'static str) {
        match tier {
            Tier::Near => self.claims[0] = Some(chapter),
            Tier::Far => self.claims[1] = Some(chapter),
            Tier::Middle => {}
        }
    }

    /// Who takes `tier` this frame.
    pub fn taker(&self, tier: Tier) -> Option<&'static str> {
        match tier {
            Tier::Near if self.ring.near > 0.0 => self.claims_in_force[0],
            Tier::Far if self.ring.far.is_finite() => self.claims_in_force[1],
            _ => None,
        }
    }

    /// The indices of the published trees in `tier` this frame.
    pub fn in_tier(&self, tier: Tier) -> impl Iterator<Item = usize> + '_ {
        let ring = self.ring;
        let live = tier == Tier::Middle || self.taker(tier).is_some();
        self.trees
            .iter()
            .enumerate()
            .filter(move |(_, t)| live && ring.tier(t.position) == tier)
            .map(|(i, _)| i)
    }
}

/// Fixes this frame's ring: the radii (`sandbox.tree_near`, `sandbox.tree_far`) where last
/// frame's claims took the tier, the eye at the sandbox camera.
pub fn begin_frame(
    mut handoff: ResMut<TreeHandOff>,
    params: Res<SandboxParams>,
    camera: Query<&GlobalTransform, With<SandboxCamera>>,
    registry: Option<Res<super::Registry>>,
) {
    let h = &mut *handoff;
    h.claims_in_force = std::mem::take(&mut h.claims);
    let eye = camera.single().map_or(h.ring.eye, |t| t.translation());
    // Nothing is handed over while the drawer's chapter is off (its part is hidden).
    let on = h
        .publisher
        .is_some_and(|p| registry.as_ref().is_none_or(|r| r.is_enabled(p)));
    h.ring = Ring {
        eye,
        near: if on && h.claims_in_force[0].is_some() {
            params.tree_near.max(0.0)
        } else {
            0.0
        },
        far: if on && h.claims_in_force[1].is_some() && params.tree_far > 0.0 {
            params.tree_far.max(params.tree_near)
        } else {
            f32::INFINITY
        },
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(x: f32) -> HandedTree {
        HandedTree {
            position: Vec3::new(x, 0.0, 0.0),
            yaw: 0.0,
            scale: Vec3::ONE,
            color: Vec3::ONE,
        }
    }

    fn frame(h: &mut TreeHandOff, near: f32, far: f32) {
        let mut app = App::new();
        app.insert_resource(h.clone());
        app.insert_resource(SandboxParams {
            tree_near: near,
            tree_far: far,
            ..default()
        });
        app.add_systems(Update, begin_frame);
        app.update();
        *h = app.world().resource::<TreeHandOff>().clone();
    }

    #[test]
    fn every_tree_is_in_one_tier_and_a_tier_nobody_claims_stays_with_the_drawer() {
        let mut h = TreeHandOff::default();
        h.publish("many", (0..100).map(|i| tree(i as f32)).collect(), 4.0);
        // Nobody claims: every tree is the drawer's.
        frame(&mut h, 10.0, 50.0);
        assert_eq!(h.in_tier(Tier::Middle).count(), 100);
        assert_eq!(
            h.in_tier(Tier::Near).count() + h.in_tier(Tier::Far).count(),
            0
        );
        // Claimed this frame: in force from the next.
        h.claim(Tier::Near, "full");
        h.claim(Tier::Far, "stand-in");
        assert_eq!(h.taker(Tier::Near), None);
        frame(&mut h, 10.0, 50.0);
        assert_eq!(h.taker(Tier::Near), Some("full"));
        let near: Vec<usize> = h.in_tier(Tier::Near).collect();
        let far: Vec<usize> = h.in_tier(Tier::Far).collect();
        assert_eq!(near, (0..10).collect::<Vec<_>>());
        assert_eq!(far, (50..100).collect::<Vec<_>>());
        assert_eq!(h.in_tier(Tier::Middle).count(), 40);
        // Not claimed again (the taker's chapter was switched off): back to the drawer.
        h.claim(Tier::Near, "full");
        frame(&mut h, 10.0, 50.0);
        assert_eq!(h.in_tier(Tier::Near).count(), 10);
        assert_eq!(h.in_tier(Tier::Middle).count(), 90);
        // A radius of 0 switches a tier off; withdrawn trees hand nothing over.
        h.claim(Tier::Near, "full");
        frame(&mut h, 0.0, 0.0);
        assert!(!h.ring.hands_over());
        h.claim(Tier::Near, "full");
        h.withdraw("many");
        frame(&mut h, 10.0, 50.0);
        assert!(!h.ring.hands_over() && h.trees.is_empty());
    }
}
