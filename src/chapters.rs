//! The composition root: the chapter plugins compiled into this build, one line each behind its
//! cargo feature, in book order. The core (`sandbox`) never names a chapter; whoever builds an
//! app (the binary, the tests, the benchmarks) passes [`add_chapters`] to it.

use bevy::app::{PluginGroup, PluginGroupBuilder};
use bevy::prelude::App;

/// Every chapter of this build.
pub struct ChaptersPlugin;

impl PluginGroup for ChaptersPlugin {
    #[allow(unused_mut)]
    fn build(self) -> PluginGroupBuilder {
        let mut group = PluginGroupBuilder::start::<Self>();
        #[cfg(feature = "pipeline")]
        {
            group = group.add(crate::pipeline::PipelinePlugin);
        }
        #[cfg(feature = "intro")]
        {
            group = group.add(crate::intro::IntroPlugin);
        }
        #[cfg(feature = "procedural")]
        {
            group = group.add(crate::procedural::ProceduralPlugin);
        }
        #[cfg(feature = "voxels")]
        {
            group = group.add(crate::voxels::VoxelsPlugin);
        }
        #[cfg(feature = "efficient")]
        {
            group = group.add(crate::efficient::EfficientPlugin);
        }
        #[cfg(feature = "deferred")]
        {
            group = group.add(crate::deferred::DeferredPlugin);
        }
        #[cfg(feature = "shadows")]
        {
            group = group.add(crate::shadows::ShadowsPlugin);
        }
        #[cfg(feature = "detail")]
        {
            group = group.add(crate::detail::DetailPlugin);
        }
        #[cfg(feature = "water")]
        {
            group = group.add(crate::water::WaterPlugin);
        }
        #[cfg(feature = "animation")]
        {
            group = group.add(crate::animation::AnimationPlugin);
        }
        #[cfg(feature = "particles")]
        {
            group = group.add(crate::particles::ParticlesPlugin);
        }
        #[cfg(feature = "sky")]
        {
            group = group.add(crate::sky::SkyPlugin);
        }
        group
    }
}

/// Adds [`ChaptersPlugin`]: the `Chapters` function the core's app builders take.
pub fn add_chapters(app: &mut App) {
    app.add_plugins(ChaptersPlugin);
}
