//! One pass per file, one struct per pass with `new` / `resize` (where it owns size-dependent
//! state) / `record`. The order they run in is written once, in [`super::graph`].

pub mod pbr;
pub mod tonemap;
pub mod ui;

pub use pbr::{Draw, PbrPass};
pub use tonemap::TonemapPass;
pub use ui::{UiFrame, UiPass};
