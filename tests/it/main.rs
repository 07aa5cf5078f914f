//! The one integration-test binary (every test file links Bevy again, so there is only one).

mod harness;

mod cli;
mod core;
mod gpu;
#[cfg(feature = "intro")]
mod intro;
#[cfg(feature = "procedural")]
mod procedural;
mod render;
mod services;
#[cfg(feature = "voxels")]
mod voxels;
#[cfg(feature = "water")]
mod water;
#[cfg(feature = "particles")]
mod particles;
#[cfg(feature = "animation")]
mod animation;
#[cfg(feature = "deferred")]
mod deferred;
