//! Figures: the list of things the lab can show (the built-in sphere, the sphere grid, glTF
//! files), the one on show, and the figures already uploaded.
//!
//! The UI writes a [`Selection`]; the swap system [`swap_figure`] (plain ECS, no GPU) despawns
//! the old figure's entities and spawns the selected one's from its cached [`Prefab`], scaled so
//! that its bounding sphere is the unit sphere at the origin (every figure fills the same view),
//! or as its file places it ([`Fit`]).
//! A figure not uploaded yet is reported [`SwapOutcome::Missing`] and the old one stays on show;
//! [`Figures::update`] then builds it (built-ins) or streams it in over frames (files, one image
//! per frame through [`ModelLoad`]), so the window never waits for a model. Uploaded figures
//! stay cached for the next time they are selected, least recently shown first out past a byte
//! budget.

use std::path::PathBuf;

use glam::Vec3;

use super::model::ModelLoad;
use super::prefab::{Prefab, Spawned, Sweep, sphere_prefab, sweep_prefab};
use crate::ecs::{PbrMaterial, Transform};
use crate::error::Result;
use crate::render::Renderer;

/// Where a figure comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FigureSource {
    /// The built-in unit sphere.
    Sphere,
    /// The built-in 7x7 sphere grid, metallic by row and roughness by column.
    Grid,
    /// The built-in clear-coat grid ([`Sweep::Clearcoat`]): coat factor by row, coat roughness
    /// by column.
    ClearcoatGrid,
    /// The built-in specular grid ([`Sweep::Specular`]): specular strength by row, index of
    /// refraction by column.
    SpecularGrid,
    /// The built-in anisotropy grid ([`Sweep::Anisotropy`]): strength by row, rotation by column.
    AnisotropyGrid,
    /// The built-in iridescence grid ([`Sweep::Iridescence`]): factor by row, film thickness
    /// by column.
    IridescenceGrid,
    /// The built-in sheen grid ([`Sweep::Sheen`]): sheen colour by row, sheen roughness by column.
    SheenGrid,
    /// The built-in transmission grid ([`Sweep::Transmission`]): index of refraction by row,
    /// roughness by column, of glass panes in front of a checkered wall.
    TransmissionGrid,
    /// The built-in diffuse transmission grid ([`Sweep::DiffuseTransmission`]): factor by row,
    /// the transmitted light's colour by column, of leaf-green sheets lit from behind.
    DiffuseTransmissionGrid,
    /// The built-in glass sphere ([`super::prefab::glass_material`]: clear, smooth, index 1.5,
    /// a volume). Both renderers refract through both its sides (the raster path at its far
    /// side as drawn from the camera), so it shows what is behind it upside down.
    Glass,
    /// The built-in animated figure ([`crate::assets::samples::tentacle`]): a tube skinned to a
    /// chain of joints, with a morph target and three clips.
    Tentacle,
    /// A glTF 2.0 file (`.gltf` or `.glb`).
    File(PathBuf),
}

impl FigureSource {
    /// The built-in figures, by the names [`FigureSource::parse`] reads, in the viewer's order.
    pub const BUILT_IN: [FigureSource; 11] = [
        Self::Sphere,
        Self::Grid,
        Self::ClearcoatGrid,
        Self::SpecularGrid,
        Self::AnisotropyGrid,
        Self::IridescenceGrid,
        Self::SheenGrid,
        Self::TransmissionGrid,
        Self::DiffuseTransmissionGrid,
        Self::Glass,
        Self::Tentacle,
    ];

    /// `sphere`, `grid`, `clearcoat-grid`, `specular-grid`, `anisotropy-grid`,
    /// `iridescence-grid`, `sheen-grid`, `transmission-grid`, `diffuse-transmission-grid`,
    /// `glass`, `tentacle`, or anything
    /// else as a file path.
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        match text {
            "sphere" => Ok(Self::Sphere),
            "grid" => Ok(Self::Grid),
            "clearcoat-grid" => Ok(Self::ClearcoatGrid),
            "specular-grid" => Ok(Self::SpecularGrid),
            "anisotropy-grid" => Ok(Self::AnisotropyGrid),
            "iridescence-grid" => Ok(Self::IridescenceGrid),
            "sheen-grid" => Ok(Self::SheenGrid),
            "transmission-grid" => Ok(Self::TransmissionGrid),
            "diffuse-transmission-grid" => Ok(Self::DiffuseTransmissionGrid),
            "glass" => Ok(Self::Glass),
            "tentacle" => Ok(Self::Tentacle),
            "" => Err("empty model path".into()),
            path => Ok(Self::File(PathBuf::from(path))),
        }
    }

    /// The name the UI lists: a built-in figure's name ([`FigureSource::parse`]), or the file's name.
    pub fn name(&self) -> String {
        match self {
            Self::Sphere => "sphere".into(),
            Self::Grid => "grid".into(),
            Self::ClearcoatGrid => Sweep::Clearcoat.name().into(),
            Self::SpecularGrid => Sweep::Specular.name().into(),
            Self::AnisotropyGrid => Sweep::Anisotropy.name().into(),
            Self::IridescenceGrid => Sweep::Iridescence.name().into(),
            Self::SheenGrid => Sweep::Sheen.name().into(),
            Self::TransmissionGrid => Sweep::Transmission.name().into(),
            Self::DiffuseTransmissionGrid => Sweep::DiffuseTransmission.name().into(),
            Self::Glass => "glass".into(),
            Self::Tentacle => "tentacle".into(),
            Self::File(path) => path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        }
    }
}

/// The figure the UI wants shown: an index into [`Figures::list`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Selection(pub usize);

/// What one run of [`swap_figure`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwapOutcome {
    /// The selected figure was already on show.
    Unchanged,
    /// The selected figure replaced `from` (none at the first swap).
    Swapped {
        /// The figure that was on show before.
        from: Option<usize>,
        /// The figure now on show.
        to: usize,
    },
    /// The selected figure is not uploaded yet; the old one stays on show.
    Missing(usize),
    /// The selection names no figure of the list; nothing changed.
    Invalid(usize),
}

/// Where a figure in [`Figures::update`] stands.
#[derive(Clone, Debug, PartialEq)]
pub enum FigureStatus {
    /// The selected figure is on show (`swapped` in this update).
    Shown {
        /// The figure on show.
        index: usize,
        /// Whether this update put it on show.
        swapped: bool,
    },
    /// The selected figure streams in: images uploaded so far, of how many (once known).
    Loading {
        /// The figure being loaded.
        index: usize,
        /// Images uploaded so far.
        uploaded: usize,
        /// The figure's image count, once its file is parsed.
        total: Option<usize>,
    },
    /// The selected figure's load failed (the error was returned once); it is not tried again
    /// until another figure is selected. The figure on show, if any, stays.
    Failed {
        /// The figure whose load failed.
        index: usize,
    },
}

#[derive(Debug)]
struct Cached {
    prefab: Prefab,
    last_shown: u64,
}

/// The figure list, the figure on show, the uploaded figures and the load in flight.
#[derive(Debug)]
pub struct Figures {
    list: Vec<FigureSource>,
    /// One slot per figure of `list`.
    cached: Vec<Option<Cached>>,
    budget_bytes: u64,
    clock: u64,
    shown: Option<(usize, Spawned)>,
    /// Prefabs out of the cache whose GPU resources are not freed yet (freed by
    /// [`Figures::update`], or by the caller through [`Figures::take_evicted`]).
    evicted: Vec<Prefab>,
    load: Option<(usize, ModelLoad)>,
    /// The figure whose last load failed, while it stays selected.
    failed: Option<usize>,
    /// The built-in sphere's material, read when the sphere is built.
    pub sphere_material: PbrMaterial,
    /// The sphere grid's base colour (linear RGB), read when the grid is built.
    pub grid_color: [f32; 3],
    /// Where a figure is placed when it is shown (read by [`swap_figure`]).
    pub fit: Fit,
}

/// How the swap system places a figure in the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fit {
    /// Scaled and moved so that its bounding sphere is the unit sphere at the origin: every
    /// figure fills the same view.
    #[default]
    Unit,
    /// As the file places it, in the file's own units: the camera, targets and lights of a
    /// scenario written for the model (the Khronos render-fidelity suite's) apply unchanged.
    None,
}

impl Fit {
    /// Every fit, in the order the CLI lists them.
    pub const ALL: [Fit; 2] = [Fit::Unit, Fit::None];

    /// The name used on the command line (`--fit`).
    pub fn name(self) -> &'static str {
        match self {
            Fit::Unit => "unit",
            Fit::None => "none",
        }
    }

    /// One line for `--help`.
    pub fn description(self) -> &'static str {
        match self {
            Fit::Unit => "scaled into the unit sphere at the origin (every figure fills the same view)",
            Fit::None => "the file's own transforms and units (camera, target and lights in those units)",
        }
    }
}

/// Default GPU byte budget of the cached figures that are not on show: 1 GiB.
pub const DEFAULT_FIGURE_BUDGET: u64 = 1 << 30;

impl Figures {
    /// A figure list with nothing uploaded; cached figures that are not on show may take
    /// `budget_bytes` of GPU memory together.
    pub fn new(list: Vec<FigureSource>, budget_bytes: u64) -> Self {
        let cached = list.iter().map(|_| None).collect();
        Self {
            list,
            cached,
            budget_bytes,
            clock: 0,
            shown: None,
            evicted: Vec::new(),
            load: None,
            failed: None,
            sphere_material: PbrMaterial::with_factors([0.8; 3], 0.0, 0.5),
            grid_color: [0.8; 3],
            fit: Fit::Unit,
        }
    }

    /// The bounds (min, max corners) of figure `index`, in its own frame, where it is uploaded
    /// and has any: with [`Fit::None`], its world-space bounds when shown.
    pub fn bounds(&self, index: usize) -> Option<(Vec3, Vec3)> {
        self.prefab(index)?.bounds
    }

    /// Every figure that can be selected, in list order.
    pub fn list(&self) -> &[FigureSource] {
        &self.list
    }

    /// Adds `source` to the list (once: a source already listed keeps its place) and returns
    /// its index.
    pub fn add(&mut self, source: FigureSource) -> usize {
        if let Some(i) = self.list.iter().position(|s| *s == source) {
            return i;
        }
        self.list.push(source);
        self.cached.push(None);
        self.list.len() - 1
    }

    /// The figure on show and its entities.
    pub fn shown(&self) -> Option<(usize, &Spawned)> {
        self.shown.as_ref().map(|(i, s)| (*i, s))
    }

    /// The uploaded prefab of figure `index`, if it is cached.
    pub fn prefab(&self, index: usize) -> Option<&Prefab> {
        self.cached.get(index)?.as_ref().map(|c| &c.prefab)
    }

    /// The shown figure's `KHR_materials_variants` names (empty without any).
    pub fn variants(&self) -> &[String] {
        self.shown.as_ref().and_then(|(index, _)| self.prefab(*index)).map_or(&[], |p| p.variants.as_slice())
    }

    /// Draws the shown figure with material variant `variant` (an index into
    /// [`Figures::variants`], `None` for the file's own materials); how many entities changed.
    pub fn select_variant(&self, world: &mut hecs::World, variant: Option<usize>) -> usize {
        self.shown.as_ref().map_or(0, |(_, spawned)| super::prefab::select_variant(world, &spawned.entities, variant))
    }

    /// The material `entity` of the figure on show has in its prefab (the file's values, before
    /// any edit).
    pub fn original_material(&self, entity: hecs::Entity) -> Option<PbrMaterial> {
        let (index, spawned) = self.shown.as_ref()?;
        let node = spawned.entities.iter().position(|&e| e == entity)?;
        self.prefab(*index)?.nodes.get(node)?.draw.map(|(_, material)| material)
    }

    /// How many figures are uploaded, and their GPU bytes.
    pub fn cached(&self) -> (usize, u64) {
        self.cached.iter().flatten().fold((0, 0), |(n, b), c| (n + 1, b + c.prefab.gpu_bytes))
    }

    /// Puts an uploaded figure into the cache as its most recently used (a prefab it replaces
    /// is evicted), then evicts past the budget.
    pub fn insert(&mut self, index: usize, prefab: Prefab) {
        let Some(slot) = self.cached.get_mut(index) else {
            self.evicted.push(prefab);
            return;
        };
        // A figure just loaded counts as the most recently used (it is about to be shown).
        self.clock += 1;
        if let Some(old) = slot.replace(Cached { prefab, last_shown: self.clock }) {
            self.evicted.push(old.prefab);
        }
        // Not the new one itself: a figure larger than the budget must still reach the screen.
        self.evict_over_budget(Some(index));
    }

    /// Prefabs taken out of the cache whose meshes and textures the caller must free
    /// ([`Prefab::free`]); [`Figures::update`] frees them itself.
    pub fn take_evicted(&mut self) -> Vec<Prefab> {
        std::mem::take(&mut self.evicted)
    }

    /// The labels of the figure on show (the grid's), in world space.
    pub fn labels(&self, world: &hecs::World) -> Vec<(Vec3, String)> {
        let Some((index, spawned)) = &self.shown else { return Vec::new() };
        let Some(prefab) = self.prefab(*index) else { return Vec::new() };
        let root = world.get::<&Transform>(spawned.root).map(|t| t.matrix()).unwrap_or_default();
        prefab.labels.iter().map(|(at, text)| (root.transform_point3(*at), text.clone())).collect()
    }

    /// Least recently shown first, drops cached figures (never the one on show, nor `keep`)
    /// until the others fit the budget.
    fn evict_over_budget(&mut self, keep: Option<usize>) {
        let shown = self.shown.as_ref().map(|(i, _)| *i);
        loop {
            let others: u64 = self
                .cached
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != shown)
                .flat_map(|(_, c)| c)
                .map(|c| c.prefab.gpu_bytes)
                .sum();
            if others <= self.budget_bytes {
                return;
            }
            let oldest = self
                .cached
                .iter()
                .enumerate()
                .filter(|(i, c)| Some(*i) != shown && Some(*i) != keep && c.is_some())
                .min_by_key(|(_, c)| c.as_ref().map(|c| c.last_shown))
                .map(|(i, _)| i);
            let Some(oldest) = oldest else { return };
            if let Some(c) = self.cached[oldest].take() {
                self.evicted.push(c.prefab);
            }
        }
    }

    /// Runs the swap system for `selection`, then builds or streams in a figure it reports
    /// missing: built-ins at once, files one image per call (call once a frame). Frees evicted
    /// figures. A load in flight for a figure no longer selected goes on when the selected one
    /// is cached (it lands in the cache), and is cancelled when the selected one needs loading.
    /// A failed load is the error, and the figure on show stays.
    pub fn update(
        &mut self,
        world: &mut hecs::World,
        renderer: &mut Renderer,
        selection: Selection,
    ) -> Result<FigureStatus> {
        let result = self.step(world, renderer, selection);
        for prefab in self.take_evicted() {
            prefab.free(renderer);
        }
        result
    }

    fn step(&mut self, world: &mut hecs::World, renderer: &mut Renderer, selection: Selection) -> Result<FigureStatus> {
        if self.failed.is_some_and(|f| f != selection.0) {
            self.failed = None;
        }
        if self.failed == Some(selection.0) {
            return Ok(FigureStatus::Failed { index: selection.0 });
        }
        let selected_missing = self.prefab(selection.0).is_none();
        if let Some((index, load)) = self.load.take() {
            if index != selection.0 && selected_missing {
                load.cancel(renderer);
            } else {
                self.load = Some((index, load));
            }
        }
        if let Some((index, load)) = self.load.as_mut() {
            let index = *index;
            match load.poll_prefab(renderer) {
                None => {}
                Some(Ok(prefab)) => {
                    self.load = None;
                    self.insert(index, prefab);
                }
                Some(Err(e)) => {
                    self.load = None;
                    self.failed = Some(index);
                    return Err(e);
                }
            }
        }
        match swap_figure(world, self, selection) {
            SwapOutcome::Unchanged => Ok(FigureStatus::Shown { index: selection.0, swapped: false }),
            SwapOutcome::Swapped { to, .. } => Ok(FigureStatus::Shown { index: to, swapped: true }),
            SwapOutcome::Invalid(index) => {
                Err(crate::EngineError::InvalidHandle(format!("figure {index} of {}", self.list.len())))
            }
            SwapOutcome::Missing(index) => match self.list[index].clone() {
                FigureSource::File(path) => {
                    let load = self.load.get_or_insert_with(|| (index, ModelLoad::start(&path, None)));
                    let (uploaded, total) = load.1.progress();
                    Ok(FigureStatus::Loading { index, uploaded, total })
                }
                builtin => {
                    let prefab = self.build_builtin(renderer, &builtin)?;
                    self.insert(index, prefab);
                    swap_figure(world, self, selection);
                    Ok(FigureStatus::Shown { index, swapped: true })
                }
            },
        }
    }

    /// Makes figure `index` the one on show now, waiting for its load (`game render`); `load`
    /// is a load of its file already started (so it overlapped device creation).
    pub fn show_now(
        &mut self,
        world: &mut hecs::World,
        renderer: &mut Renderer,
        index: usize,
        load: Option<ModelLoad>,
    ) -> Result<()> {
        if self.prefab(index).is_none() {
            let prefab = match (self.list.get(index).cloned(), load) {
                (None, _) => {
                    return Err(crate::EngineError::InvalidHandle(format!("figure {index} of {}", self.list.len())));
                }
                (Some(FigureSource::File(_)), Some(load)) => load.wait_prefab(renderer)?,
                (Some(FigureSource::File(path)), None) => ModelLoad::start(&path, None).wait_prefab(renderer)?,
                (Some(builtin), _) => self.build_builtin(renderer, &builtin)?,
            };
            self.insert(index, prefab);
        }
        swap_figure(world, self, Selection(index));
        for prefab in self.take_evicted() {
            prefab.free(renderer);
        }
        Ok(())
    }

    /// A sphere grid sweeping `sweep`, of its own base colour or else the list's `grid_color`.
    fn sweep(&self, renderer: &mut Renderer, sweep: Sweep) -> Result<Prefab> {
        sweep_prefab(renderer, sweep, sweep.base_color().unwrap_or(self.grid_color))
    }

    fn build_builtin(&self, renderer: &mut Renderer, source: &FigureSource) -> Result<Prefab> {
        match source {
            FigureSource::Grid => self.sweep(renderer, Sweep::MetallicRoughness),
            FigureSource::ClearcoatGrid => self.sweep(renderer, Sweep::Clearcoat),
            FigureSource::SpecularGrid => self.sweep(renderer, Sweep::Specular),
            FigureSource::AnisotropyGrid => self.sweep(renderer, Sweep::Anisotropy),
            FigureSource::IridescenceGrid => self.sweep(renderer, Sweep::Iridescence),
            FigureSource::SheenGrid => self.sweep(renderer, Sweep::Sheen),
            FigureSource::TransmissionGrid => self.sweep(renderer, Sweep::Transmission),
            FigureSource::DiffuseTransmissionGrid => self.sweep(renderer, Sweep::DiffuseTransmission),
            FigureSource::Glass => sphere_prefab(renderer, super::prefab::glass_material()),
            FigureSource::Tentacle => tentacle_prefab(renderer),
            _ => sphere_prefab(renderer, self.sphere_material),
        }
    }

    /// Despawns the figure on show and frees every cached figure and the load in flight (the
    /// list stays).
    pub fn clear(&mut self, world: &mut hecs::World, renderer: &mut Renderer) {
        if let Some((_, spawned)) = self.shown.take() {
            spawned.despawn(world);
        }
        if let Some((_, load)) = self.load.take() {
            load.cancel(renderer);
        }
        for slot in &mut self.cached {
            if let Some(c) = slot.take() {
                self.evicted.push(c.prefab);
            }
        }
        for prefab in self.take_evicted() {
            prefab.free(renderer);
        }
    }
}

/// The swap system: makes the selected figure the one on show, when it is uploaded. Despawns
/// the old figure's entities, spawns the new one's from its prefab placed as [`Figures::fit`]
/// says (fitted to the unit sphere, or as its file has it), marks it most recently shown and
/// evicts cached figures past the budget (to [`Figures::take_evicted`]). No GPU work.
pub fn swap_figure(world: &mut hecs::World, figures: &mut Figures, selection: Selection) -> SwapOutcome {
    let index = selection.0;
    if index >= figures.list.len() {
        return SwapOutcome::Invalid(index);
    }
    let from = figures.shown.as_ref().map(|(i, _)| *i);
    if from == Some(index) {
        return SwapOutcome::Unchanged;
    }
    figures.clock += 1;
    let clock = figures.clock;
    let Some(cached) = figures.cached[index].as_mut() else { return SwapOutcome::Missing(index) };
    cached.last_shown = clock;
    let root = match figures.fit {
        Fit::Unit => cached.prefab.normalising_transform(),
        Fit::None => Transform::IDENTITY,
    };
    let spawned = cached.prefab.spawn(world, root);
    if let Some((_, old)) = figures.shown.replace((index, spawned)) {
        old.despawn(world);
    }
    figures.evict_over_budget(None);
    SwapOutcome::Swapped { from, to: index }
}

/// The built-in animated figure, generated and read like a file.
pub fn tentacle_prefab(renderer: &mut Renderer) -> Result<Prefab> {
    let path = std::path::Path::new("tentacle.gltf");
    let data = crate::assets::gltf::parse_gltf_bytes(path, crate::assets::samples::tentacle(), None)?;
    let mut prefab = super::model::build_prefab(renderer, data, Vec::new(), 0.0)?;
    prefab.name = "tentacle".into();
    Ok(prefab)
}
