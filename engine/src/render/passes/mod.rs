//! One pass per file, one struct per pass with `new` / `resize` (where it owns size-dependent
//! state) / `record`. The order they run in is written once, in [`super::graph`].

pub mod pbr;
pub mod shadow;
pub mod tonemap;
pub mod ui;

pub use pbr::{Draw, PbrPass};
pub use shadow::ShadowPass;
pub use tonemap::TonemapPass;
pub use ui::{UiFrame, UiPass};

/// The value of a pipeline variant's constant that means "read it from the uniforms, per pixel"
/// (`DYNAMIC` in `common/bindings.wgsl`): the variant of a wipe, whose sides differ, and of the
/// probe, which renders its pixel in every mode.
pub const DYNAMIC: u8 = 255;
