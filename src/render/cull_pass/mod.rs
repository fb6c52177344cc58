//! The light-culling compute pass (`shaders/cull_lights.comp`, proof in `docs/culling.md`): from the
//! depth pre-pass's image, one workgroup per block of 8x8 tiles (16x16 pixels each) bounds every
//! point/spot light over the block, then each invocation bounds the block's survivors over its own
//! tile and writes the list of lights the tile's fragments must evaluate, and the tile's statistics.
//!
//! **Synchronisation.** The pass reads the depth image in `DEPTH_STENCIL_READ_ONLY_OPTIMAL` through a
//! combined image sampler (the recorder puts a depth-write → compute-read barrier before it) and
//! writes two device-local storage buffers that the lit pass's fragment stage reads (and, for the
//! host, copies after a compute → transfer barrier, then a transfer → host barrier and the fence).
//! The light buffer is written by the host before the
//! submission. **Lifetime.** `CullResources` owns its buffers, sampler and descriptor pool and is
//! kept, like every per-scene resource, until the fence of the last submission that used it.
//!
//! Files: `layout` (the std430 mirrors, their packing and the pass's sizes), `pipeline` (one
//! specialisation's pipeline), `resources` (one scene's buffers and set, and what the host reads
//! back); with the `testing` feature, `standalone` runs the pass alone over a given depth image.

mod layout;
mod pipeline;
mod resources;
#[cfg(feature = "testing")]
mod standalone;

// The std430 mirrors and their packing, for the layout and culling tests.
#[cfg(feature = "testing")]
pub use layout::{
    clear_depth, pack_cull_lights, pack_cull_push, CullLightStd430, CullPush, TileGridStd140,
    TileStats, EMPTY_TILE, MAX_HELD_LIGHTS,
};
pub(crate) use pipeline::CullPipeline;
pub(crate) use resources::CullResources;
pub use resources::TileBins;
#[cfg(feature = "testing")]
pub use standalone::bin_depth_image;
