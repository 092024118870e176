//! Content the engine builds in code or reads from files, as CPU data only (nothing here knows
//! the GPU): meshes, textures, environments and glTF models.

pub mod deform;
pub mod environment;
pub mod gltf;
pub mod mesh;
pub mod samples;
pub mod shapes;
pub mod texture;

pub use deform::{Deformation, MorphTarget, SkinWeights};
pub use environment::{EnvironmentSource, HdrImage};
pub use gltf::GltfError;
pub use mesh::{MeshData, Vertex};
pub use shapes::{checkerboard, cube, disc, uv_sphere};
pub use texture::{MipLevel, TextureData};
