//! *Hands On Real-Time Graphics* as live Bevy plugins, one per chapter, mixable in one world.
//!
//! [`sandbox`] is the core every chapter plugs into: the registry of chapters, parameters,
//! scenes and spawnables; the camera and bookmarks; the egui shell; headless capture; the
//! shared services (height fields, splashes, model opening, screen-space lighting). It names no
//! chapter. [`chapters`] is the composition root that adds the chapters compiled into this build.

pub mod chapters;
pub mod sandbox;

pub use chapters::{ChaptersPlugin, add_chapters};

#[cfg(feature = "pipeline")]
pub mod pipeline;

#[cfg(feature = "intro")]
pub mod intro;

#[cfg(feature = "procedural")]
pub mod procedural;

#[cfg(feature = "voxels")]
pub mod voxels;

#[cfg(feature = "detail")]
pub mod detail;
#[cfg(feature = "efficient")]
pub mod efficient;

#[cfg(feature = "water")]
pub mod water;

#[cfg(feature = "particles")]
pub mod particles;

#[cfg(feature = "animation")]
pub mod animation;

#[cfg(feature = "deferred")]
pub mod deferred;

#[cfg(feature = "shadows")]
pub mod shadows;
#[cfg(feature = "sky")]
pub mod sky;
