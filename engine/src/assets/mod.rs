//! Content the engine builds in code or reads from files: meshes, textures, environments.

pub mod environment;
pub mod gltf;
pub mod model;
pub mod shapes;
pub mod texture;

pub use environment::{Background, EnvironmentSource, HdrImage, ProceduralSky};
pub use gltf::GltfError;
pub use model::{LoadTimings, Model, ModelLoad, despawn_model, load_model};
pub use shapes::{MeshData, uv_sphere};
pub use texture::{Filter, MipLevel, SamplerSettings, TextureData, WrapMode};
