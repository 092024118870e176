//! Content the engine builds in code or reads from files: meshes, textures, environments.

pub mod environment;
pub mod shapes;
pub mod texture;

pub use environment::{Background, ProceduralSky};
pub use shapes::{MeshData, uv_sphere};
pub use texture::{Filter, SamplerSettings, TextureData, WrapMode};
