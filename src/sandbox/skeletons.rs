//! Tree skeletons, a service of the core: a chapter that grows trees (chapter 4's L-systems)
//! provides a named skeleton, a list of branches as truncated cones, and a chapter that draws
//! many trees its own way (chapter 6's forest) asks for one by name, without either knowing
//! the other's types. A provider is a plain function, called when asked.

use bevy::math::{Quat, Vec3};
use bevy::prelude::Resource;

/// One branch: a truncated cone from `start` along `rotation * Y` for `length`, `bottom_width`
/// and `top_width` its diameters at either end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branch {
    pub start: Vec3,
    pub rotation: Quat,
    pub length: f32,
    pub bottom_width: f32,
    pub top_width: f32,
}

/// How a drawer shades a branch, so that every chapter drawing one skeleton colours it alike:
/// a tip (its top under a tenth of the widest branch's bottom) takes the tree's colour as it is,
/// other branches bark, the tree's colour times this shade (rgba8).
pub const BARK_SHADE: [u8; 4] = [120, 80, 55, 255];
pub const TIP_SHADE: [u8; 4] = [255, 255, 255, 255];

/// The shade of a branch whose top is `top_width` wide, in a tree whose widest branch is
/// `widest` (see [`BARK_SHADE`]).
pub fn shade(top_width: f32, widest: f32) -> [u8; 4] {
    if top_width < widest * 0.1 {
        TIP_SHADE
    } else {
        BARK_SHADE
    }
}

/// A provider: the branches of one tree, or why it could not be grown.
pub type SkeletonFn = fn() -> Result<Vec<Branch>, String>;

/// The skeletons provided in this build, by name.
#[derive(Resource, Default, Clone)]
pub struct TreeSkeletons {
    providers: Vec<(&'static str, &'static str, SkeletonFn)>,
}

impl TreeSkeletons {
    /// Provides `name` (shown as `about`); a second provider of one name replaces the first.
    pub fn provide(&mut self, name: &'static str, about: &'static str, grow: SkeletonFn) {
        self.providers.retain(|p| p.0 != name);
        self.providers.push((name, about, grow));
    }

    /// The skeleton `name`, grown now; `None` when nobody provides it.
    pub fn grow(&self, name: &str) -> Option<Result<Vec<Branch>, String>> {
        self.providers.iter().find(|p| p.0 == name).map(|p| (p.2)())
    }

    /// The names and descriptions provided.
    pub fn names(&self) -> impl Iterator<Item = (&'static str, &'static str)> + '_ {
        self.providers.iter().map(|p| (p.0, p.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skeleton_is_grown_by_name_and_a_second_provider_replaces_the_first() {
        let mut s = TreeSkeletons::default();
        assert!(s.grow("x").is_none());
        s.provide("x", "one", || Ok(vec![]));
        s.provide("x", "two", || Err("no".into()));
        assert_eq!(s.names().count(), 1);
        assert_eq!(s.grow("x"), Some(Err("no".into())));
    }
}
