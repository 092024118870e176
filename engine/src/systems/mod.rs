//! Systems: plain functions over the world, run in one fixed order each frame by [`run_frame`];
//! the headless frame ([`render_image`]) and the renderer's warm-up built on it; models
//! streamed into the world ([`model`]); and skinned and morphed meshes posed ([`pose_meshes`]). This layer knows both the world and the renderer; the
//! renderer knows nothing of it.

mod deform;
mod device;
pub mod figures;
pub mod floor;
mod instances;
mod light;
pub mod model;
mod pick;
pub mod prefab;
mod reference;
mod transform;

pub use deform::{joint_matrices, pose_meshes, posed_mesh_data};
pub use device::{recover_headless, recover_window};
pub use figures::{
    DEFAULT_FIGURE_BUDGET, FigureSource, FigureStatus, Figures, Fit, Selection, SwapOutcome, swap_figure,
};
pub use floor::{Floor, despawn_floor, fit_floor, floor_material, has_floor, spawn_floor};
pub use instances::upload_instances;
pub use light::upload_lights;
pub use model::{LoadTimings, Model, ModelLoad, despawn_model, load_model, spawn_model};
pub use pick::{Hit, pick, pixel_ray};
pub use prefab::{Prefab, PrefabNode, Spawned, Sweep, grid_prefab, select_variant, sphere_prefab, sweep_prefab};
pub use reference::reference_scene;
pub use transform::propagate_transforms;

use glam::Vec3;

use crate::assets::{MeshData, TextureData, Vertex};
use crate::ecs::{Light, Mesh, PbrMaterial, TextureSlot, Transform};
use crate::error::Result;
use crate::image_io::RenderedImage;
use crate::render::graph::{self, FrameOutput};
use crate::render::probe::Probe;
use crate::render::{OFFSCREEN_FORMAT, Renderer};

/// One frame, in order: THE list of what a frame runs (every other description of the frame's
/// order links here). The systems bring the GPU scene up to date with the world
/// ([`update_scene`]: animations, transforms, poses, instances and materials, lights), then the
/// render graph draws it ([`graph::render_frame`]: deform, instance gather, shadows, PBR, tonemap
/// with the background, UI).
pub fn run_frame(world: &mut hecs::World, renderer: &mut Renderer, output: FrameOutput<'_>) -> Result<()> {
    update_scene(world, renderer)?;
    graph::render_frame(world, renderer, output)
}

/// The systems of [`run_frame`], before its render graph: what any use of the renderer's view
/// of the world (a frame, a probe) runs first.
pub fn update_scene(world: &mut hecs::World, renderer: &mut Renderer) -> Result<()> {
    // 1. Animation: each player's clip at its time into transforms, morph weights, materials
    //    and lights (the clocks are the app's: `crate::animation::advance_animations`).
    crate::animation::apply_animations(world);
    // 2. World matrices from local transforms and parents.
    propagate_transforms(world);
    // 3. Skinned and morphed meshes posed on the GPU, each into its own copy.
    pose_meshes(world, renderer);
    // 4. The floor (if any) under the rest, and its own world matrix again where that moved it.
    if fit_floor(world, renderer) {
        propagate_transforms(world);
    }
    // 5. Instances: new materials and changed transforms reach the GPU; removed entities free
    //    their slots.
    upload_instances(world, renderer)?;
    // 6. Lights (and the sky's sun, which follows the first directional light).
    upload_lights(world, renderer);
    Ok(())
}

/// Probes pixel (`x`, `y`) of the view: the frame's systems ([`update_scene`]), then
/// [`Renderer::probe`] (the pixel rendered again in every shading mode).
pub fn probe_pixel(world: &mut hecs::World, renderer: &mut Renderer, x: u32, y: u32) -> Result<Probe> {
    update_scene(world, renderer)?;
    let gpu = renderer.gpu().clone();
    gpu.scoped("probing a pixel", || renderer.probe(world, x, y))?
}

/// Runs one frame of `world` into the renderer's offscreen target and reads it back: the linear
/// HDR radiance (before exposure and tone mapping) and the tonemapped sRGB image.
pub fn render_image(world: &mut hecs::World, renderer: &mut Renderer) -> Result<RenderedImage> {
    let view = renderer.offscreen_view();
    run_frame(world, renderer, FrameOutput { view: &view, format: OFFSCREEN_FORMAT, ui: None })?;
    renderer.read_offscreen()
}

/// Renders one throw-away frame of a small triangle so that drivers which compile shaders on
/// first use (Mesa's llvmpipe and lavapipe JIT each variant at the first draw) do it now: call it
/// while a model loads on another thread to keep compilation off the first frame. The variants
/// are those of the renderer's settings and environment now, under one sun (the lights are
/// constants of a variant too), for a material with all five textures whose occlusion is in its
/// metallic-roughness texture (one "ORM" texture, or two the renderer packs into one), and for
/// offscreen output ([`warm_up_for`] names another output format).
pub fn warm_up(renderer: &mut Renderer) -> Result<()> {
    warm_up_for(renderer, OFFSCREEN_FORMAT)
}

/// [`warm_up`] for frames into `format` (a window surface's). The throw-away frame is 16x16:
/// the renderer's targets are resized for it and back (so call it before the first frame: the
/// last frame's linear HDR does not survive it).
pub fn warm_up_for(renderer: &mut Renderer, format: wgpu::TextureFormat) -> Result<()> {
    let mesh = MeshData {
        vertices: vec![
            Vertex::new(Vec3::new(-0.5, -0.5, 0.0), Vec3::Z, [0.0, 0.0]),
            Vertex::new(Vec3::new(0.5, -0.5, 0.0), Vec3::Z, [1.0, 0.0]),
            Vertex::new(Vec3::new(0.0, 0.5, 0.0), Vec3::Z, [0.5, 1.0]),
        ],
        indices: vec![0, 1, 2],
    };
    let handle = renderer.add_mesh(&mesh)?;
    // Textured like a typical glTF material (mipmapped sRGB colour, linear data, default
    // sampler), since the driver's shader variants depend on texture formats and samplers.
    let srgb = renderer.add_texture(&TextureData::new(4, 4, vec![200; 64], true))?;
    // One linear texture in the metallic-roughness and occlusion slots: occlusion is read from
    // its R, as from the texture the renderer packs from two.
    let linear = renderer.add_texture(&TextureData::new(4, 4, vec![128; 64], false))?;
    let slot = |texture| TextureSlot { texture: Some(texture), ..Default::default() };
    let material = PbrMaterial {
        base_color_texture: slot(srgb),
        metallic_roughness_texture: slot(linear),
        normal_texture: slot(linear),
        occlusion_texture: slot(linear),
        emissive_texture: slot(srgb),
        ..PbrMaterial::default()
    };
    let mut world = hecs::World::new();
    world.spawn((Mesh(handle), material, Transform::IDENTITY));
    world.spawn((Light::directional([1.0; 3], 1.0), Transform::looking_along(Vec3::NEG_Z)));
    const SIZE: u32 = 16;
    let (width, height) = renderer.size();
    let output = renderer.gpu().device.create_texture(&wgpu::TextureDescriptor {
        label: Some("warm_up::output"),
        size: wgpu::Extent3d { width: SIZE, height: SIZE, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = output.create_view(&Default::default());
    let result = renderer
        .resize(SIZE, SIZE)
        .and_then(|()| run_frame(&mut world, renderer, FrameOutput { view: &view, format, ui: None }));
    // Put back what the frame borrowed even when it failed, then report the first error.
    let restored = renderer.resize(width, height);
    let removed = [renderer.remove_mesh(handle), renderer.remove_texture(srgb), renderer.remove_texture(linear)];
    result.and(restored).and(removed.into_iter().collect())
}
