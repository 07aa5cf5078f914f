//! *Hands On Real-Time Graphics* as live Bevy plugins, one per chapter, mixable in one world.
//!
//! [`sandbox`] is the core every chapter plugs into: the registry of chapters, parameters,
//! scenes and spawnables; the camera and bookmarks; the egui shell; headless capture.

pub mod sandbox;

#[cfg(feature = "intro")]
pub mod intro;

#[cfg(feature = "procedural")]
pub mod procedural;

#[cfg(feature = "voxels")]
pub mod voxels;

#[cfg(feature = "water")]
pub mod water;

#[cfg(feature = "particles")]
pub mod particles;

#[cfg(feature = "animation")]
pub mod animation;

#[cfg(feature = "deferred")]
pub mod deferred;
