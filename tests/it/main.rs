//! The one integration-test binary (every test file links Bevy again, so there is only one).

mod harness;

#[cfg(feature = "animation")]
mod animation;
mod cli;
mod core;
#[cfg(feature = "deferred")]
mod deferred;
#[cfg(feature = "detail")]
mod detail;
#[cfg(feature = "efficient")]
mod efficient;
mod fuzz;
#[cfg(feature = "animation")]
mod fuzz_bevy_gltf;
mod gpu;
mod interaction;
#[cfg(feature = "intro")]
mod intro;
mod lighting;
#[cfg(feature = "particles")]
mod particles;
#[cfg(feature = "pipeline")]
mod pipeline;
#[cfg(feature = "procedural")]
mod procedural;
mod quality;
mod random;
mod render;
mod services;
#[cfg(all(feature = "shadows", feature = "deferred"))]
mod shadows;
#[cfg(feature = "sky")]
mod sky;
mod soak;
#[cfg(feature = "voxels")]
mod voxels;
#[cfg(feature = "water")]
mod water;
#[cfg(all(
    feature = "procedural",
    feature = "voxels",
    feature = "water",
    feature = "efficient",
    feature = "animation",
    feature = "particles",
    feature = "sky"
))]
mod world;
