//! Systems: plain functions over the world, run in one fixed order each frame by [`run_frame`].

mod light;
mod material;
mod transform;

pub use light::upload_lights;
pub use material::upload_materials;
pub use transform::propagate_transforms;

use crate::error::Result;
use crate::render::Renderer;
use crate::render::graph::{self, FrameOutput};

/// One frame, in order: transforms, materials, lights, then the render graph.
pub fn run_frame(world: &mut hecs::World, renderer: &mut Renderer, output: FrameOutput<'_>) -> Result<()> {
    // 1. World matrices from local transforms and parents.
    propagate_transforms(world);
    // 2. Materials that were added or changed reach the GPU; removed ones free their slot.
    upload_materials(world, renderer)?;
    // 3. Lights (and the sky's sun, which follows the first directional light).
    upload_lights(world, renderer);
    // 4. The passes: skybox -> PBR -> tonemap -> UI.
    graph::render_frame(world, renderer, output)
}
