//! An ECS-structured physically based rendering engine on `wgpu` and `hecs`.
//!
//! # Architecture: from a world to a pixel
//!
//! ```text
//!  hecs::World            systems::run_frame (one ordered list, every frame)
//!  ───────────            ─────────────────────────────────────────────────
//!  AnimationPlayer   ──▶ 0. apply_animations     ──▶ Transform, MorphWeights, PbrMaterial, Light
//!  Transform, Parent ──▶ 1. propagate_transforms ──▶ GlobalTransform
//!  Deform, Skin,     ──▶    pose_meshes          ──▶ each deformed entity's posed copy, its pose
//!   MorphWeights                                     uploaded a page of copies at a time
//!  Mesh, PbrMaterial ──▶ 2. upload_instances     ──▶ InstanceTable (one slot of matrices per
//!   + GlobalTransform                                 entity, written only when it moved; a
//!                                                     batch per mesh, material and pipeline)
//!                                                     + MaterialCache (one slot per distinct
//!                                                     material, written once)
//!  Light             ──▶ 3. upload_lights        ──▶ light buffer (written only when changed),
//!                                                     sun direction, environment uniforms
//!  Camera            ──▶ 4. render::graph::render_frame
//!                           deform  ─▶ the posed copies whose poses changed, one compute
//!                                      dispatch a page of copies (skins, morph targets)
//!                           cull    ─▶ the instances in the frustum, grouped by batch into
//!                                      the visible-index list (one instanced draw a batch)
//!                           gather  ─▶ their matrices copied in that order into the drawn
//!                                      buffer, the per-instance vertex buffer (compute; only
//!                                      on frames whose draws changed)
//!                           shadow  ─▶ each casting light's shadow maps (cascades fitted to
//!                                      the view, a spot's map, a point light's cube faces),
//!                                      one depth-array layer a view (frames whose views or
//!                                      casters changed)
//!                           scene   ─▶ HDR MSAA target (Rgba16Float) + depth, cleared to
//!                                      transparent: opaque geometry (Cook-Torrance per light,
//!                                      shadowed by its maps, plus image-based light, split
//!                                      sum) nearest first,
//!                                      blended geometry
//!                           tonemap ─▶ output (one fullscreen pass: MSAA resolve, the skybox
//!                                      or background under what is uncovered, exposure, tone
//!                                      curve, sRGB) + the resolved linear HDR
//!                           ui      ─▶ egui over the output (viewer only)
//! ```
//!
//! Models enter through [`ModelLoad`] (or [`load_model`], which waits for it): [`assets::gltf`]
//! reads and validates a glTF file on a worker thread ([`assets::gltf::GltfStream`]; CPU data
//! only, so it can run while the device and pipelines are made) and decodes its images on all
//! cores; [`systems::model`] uploads each texture as soon as it is decoded, then the meshes, and
//! spawns one entity per node and per primitive; [`despawn_model`] undoes it. The same upload
//! can stop at a [`Prefab`] (plain spawn data beside the GPU resources it owns), which the figure
//! list ([`Figures`], [`systems::figures`]) keeps: a [`Selection`] written by the UI is followed by
//! the swap system [`swap_figure`] (no GPU), which despawns the old figure and spawns the new one
//! scaled into the unit sphere, with an LRU cache of uploaded figures within a byte budget.
//!
//! A [`PbrMaterial`] is the glTF metallic-roughness material with the extensions this engine
//! renders (`KHR_materials_ior`, `_specular`, `_clearcoat`, `_anisotropy`, `_iridescence`,
//! `_sheen`, `_transmission`, `_volume`, `_dispersion`, `_diffuse_transmission`, emissive
//! strength, unlit, texture transforms; `_pbrSpecularGlossiness` converted on load), shaded
//! alike by the raster path and the reference renderer; `KHR_materials_variants` gives a drawn entity its
//! [`MaterialVariants`], which [`systems::select_variant`] switches between.
//!
//! What the PBR pass outputs is a [`ShadingMode`]: the image, one of the parts it sums (direct and
//! image-based diffuse, specular and clear coat, emission), a factor (D, G, F, N·L, the prefiltered
//! sample, the split sum, energy compensation, specular occlusion, the coat's Fresnel weight) or a
//! material input, picked by one
//! switch in `pbr.wgsl` (`mode_radiance`, on the pipeline constant `MODE`); a [`Wipe`] shows other settings right of a split on the same frame, and
//! [`probe_pixel`] reads one pixel in every mode. [`pick`] finds the drawn entity under a pixel
//! ([`pixel_ray`]) on the meshes' CPU copies (skinned and morphed ones posed on the CPU).
//!
//! Animation ([`animation`]): a model's clips play through the [`AnimationPlayer`] on its root;
//! [`advance_animations`] is the app's clock and [`apply_animations`] the first system of a
//! frame. Skinned and morphed meshes ([`Skin`], [`MorphWeights`], [`Deform`]) are posed on the
//! GPU into a copy per entity ([`systems::pose_meshes`]); meshes without them stay instanced.
//!
//! Environments enter through [`Renderer::load_environment`]: [`ibl`] reads a panorama, cube
//! faces, the procedural sky or a colour on the CPU ([`ibl::read_source`], cache lookup included),
//! bakes the specular cube, irradiance cube and BRDF LUT with compute shaders, and caches them on
//! disk; [`ibl::convention`] writes down which texel is which direction. Until an environment is
//! loaded the image-based light is black and the skybox draws the procedural sky.
//!
//! Ground truth: [`reference`](mod@reference) renders the scene a frame would draw on the CPU
//! ([`systems::reference_scene`] builds it from the world and the renderer's CPU copies): a path
//! tracer over a BVH, with the same BRDF as one lobe of a layered BSDF (multiple scattering and a
//! refracting interface beside it), the lights and the environment sampled at every surface by
//! multiple importance sampling behind shadow rays, paths of any length ended by Russian roulette,
//! samples accumulated progressively on all cores and deterministic for a seed; or the raster
//! path's own unoccluded one-bounce model. [`compare`] measures how far one image is from another
//! (RMSE, PSNR, FLIP, luminance by band); [`tonemap`] is the tonemap pass's display transform on
//! the CPU.
//!
//! # Layers: each module looks only down
//!
//! ```text
//!  systems     the frame's order (run_frame, render_image, probe_pixel, warm_up, warm_up_for), model
//!              streaming, prefabs, the figure list and its swap system, posing skinned and
//!              morphed meshes, picking, recovery from a lost device
//!  render      Renderer, the facade over GpuScene (GPU caches, instances, lights, environment:
//!              what the systems upload into, posed copies) and the frame's passes (targets,
//!              deform, shadow, PBR, tonemap, UI,
//!              the frame graph, the pixel probe), which read it through a PassContext
//!  reference   (beside render; neither uses the other) CPU ground truth: BRDF and BSDF, sky,
//!              the path tracer
//!  ibl, surface
//!              the environment bake (compute), its maps and disk cache; the window surface
//!  gpu, compare
//!              device bring-up, shader sources (every path into shaders/), readback;
//!              image comparison (FLIP, RMSE, PSNR)
//!  assets      CPU data from code and files: meshes and their deformations, textures,
//!              environments, glTF, the generated sample files
//!  ecs, animation, settings, modes, settings_file, color, tonemap, error, camera, image_io, parallel
//!              components; clips, samplers and the animation systems; how a frame looks (BRDF variants, shading modes, the wipe,
//!              tone curve) and its text file; sRGB; the tone curves on the CPU; errors;
//!              the orbit camera; image files; the frame's two threads
//! ```
//!
//! Components ([`ecs`]) are plain data; GPU objects live in the [`GpuScene`]'s caches keyed by
//! handle ([`MeshHandle`], [`TextureHandle`]) or entity. [`settings`] is plain data too, read by
//! the GPU renderer and the CPU [`reference`](mod@reference) alike. Bind groups are numbered
//! once by how often they change ([`render::bindings`]): frame 0, environment 1, material 2
//! (the instances' matrices are a per-instance vertex buffer). Shaders live in the workspace's `shaders/` folder; [`gpu::shaders`] holds every
//! path to them.
//!
//! # Rendering headless
//!
//! ```
//! use engine::{Camera, Gpu, Light, Mesh, OrbitCamera, PbrMaterial, Renderer, Transform, uv_sphere};
//! use glam::Vec3;
//!
//! # fn main() -> Result<(), engine::EngineError> {
//! # if std::env::var_os("CI").is_none() && Gpu::headless().is_err() { return Ok(()); }
//! let gpu = Gpu::headless()?;
//! let mut renderer = Renderer::new(&gpu, 64, 64)?;
//! let mut world = hecs::World::new();
//!
//! let sphere = renderer.add_mesh(&uv_sphere(1.0, 32, 16))?;
//! world.spawn((Mesh(sphere), PbrMaterial::with_factors([0.8, 0.1, 0.1], 0.0, 0.5), Transform::IDENTITY));
//! world.spawn((Light::directional([1.0; 3], 3.0), Transform::looking_along(Vec3::new(-1.0, -1.0, -1.0))));
//! world.spawn((Camera::default(), OrbitCamera::default().transform()));
//!
//! let image = engine::render_image(&mut world, &mut renderer)?;
//! assert_eq!((image.width, image.height), (64, 64));
//! // The sphere's centre faces the camera and the light: lit, opaque, red.
//! let [r, g, _, a] = image.hdr_pixel(32, 32);
//! assert!(r > g && a == 1.0);
//! # Ok(())
//! # }
//! ```
//!
//! For a window, create the device with [`Gpu::for_window`], wrap the surface in a
//! [`WindowSurface`] and call [`run_frame`] with the swapchain texture each frame;
//! `engine/examples/embed.rs` is the smallest such app.
//!
//! Faults: wgpu's validation and out-of-memory errors come back as [`EngineError::Gpu`] (those
//! outside any call's error scope are collected by the device's uncaptured-error handler and
//! returned by the next call), never as panics. When a call returns [`EngineError::DeviceLost`],
//! [`recover_window`] (or [`recover_headless`]) makes a new device and restores the renderer onto
//! it from the CPU copies it keeps of every mesh, texture and environment
//! ([`Renderer::recover`]); the world is unchanged and the next frame draws it as before. The
//! window surface reconfigures itself when outdated, makes itself anew when lost, and draws
//! nothing while the window is minimised.

#![warn(missing_docs)]

pub mod animation;
pub mod assets;
pub mod camera;
pub mod color;
pub mod compare;
pub mod ecs;
pub mod error;
pub mod gpu;
pub mod ibl;
pub mod image_io;
mod modes;
mod parallel;
pub mod reference;
pub mod render;
pub mod settings;
pub mod settings_file;
pub mod surface;
pub mod systems;
pub mod tonemap;

pub use animation::{AnimationClip, AnimationPlayer, advance_animations, apply_animations};
pub use assets::{EnvironmentSource, GltfError, HdrImage, MeshData, TextureData, Vertex, cube, uv_sphere};
pub use camera::OrbitCamera;
pub use ecs::{
    AlphaMode, Camera, Deform, Filter, GlobalTransform, Light, LightKind, MaterialVariants, Mesh, MeshHandle,
    MorphWeights, Name, Parent, PbrMaterial, SamplerSettings, Skin, TEXTURE_SLOTS, TextureHandle, TextureSlot,
    Transform, UvTransform, WrapMode,
};
pub use error::{EngineError, Result};
pub use gpu::Gpu;
pub use ibl::{IblMaps, IblSettings, IblTimings};
pub use image_io::{ImageFormat, RenderedImage};
pub use render::graph::FrameOutput;
pub use render::passes::UiFrame;
pub use render::probe::Probe;
pub use render::{GpuScene, OFFSCREEN_FORMAT, RenderStats, Renderer};
pub use settings::{
    Background, Diffuse, Display, EnvironmentLook, ModeGroup, ProceduralSky, RenderSettings, ShadingMode, ShadowFilter,
    ShadowSettings, Tonemap, Visibility, Wipe,
};
pub use surface::WindowSurface;
pub use systems::{
    FigureSource, FigureStatus, Figures, Fit, Floor, Hit, LoadTimings, Model, ModelLoad, Prefab, PrefabNode, Selection,
    Spawned, SwapOutcome, despawn_model, load_model, pick, pixel_ray, probe_pixel, recover_headless, recover_window,
    render_image, run_frame, swap_figure, warm_up, warm_up_for,
};

/// Re-exported so apps build [`UiFrame`]s with the same egui-wgpu the engine uses.
pub use egui_wgpu;
