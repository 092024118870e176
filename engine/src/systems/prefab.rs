//! Prefabs: what a model or a built-in figure spawns, kept as plain data (nodes with their
//! transforms, materials and mesh handles) next to the GPU resources they refer to, so that the
//! same uploaded figure can be despawned and spawned again without touching the GPU.

use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};

use crate::animation::{AnimationClip, AnimationPlayer, AnimationTargets};
use crate::assets::MeshData;
use crate::assets::shapes::{checkerboard, cube, uv_sphere};
use crate::ecs::{
    Camera, Deform, Light, MaterialVariants, Mesh, MeshHandle, MorphWeights, Name, Parent, PbrMaterial, Skin,
    TextureHandle, Transform,
};
use crate::error::Result;
use crate::render::Renderer;
use crate::systems::model::LoadTimings;

/// One entity of a prefab.
#[derive(Clone, Debug, PartialEq)]
pub struct PrefabNode {
    /// Index of an earlier node; `None` hangs the node off the prefab's root.
    pub parent: Option<usize>,
    /// Local transform, relative to the parent node (or the prefab's root).
    pub transform: Transform,
    /// The node's [`Name`], if any.
    pub name: Option<String>,
    /// A camera the node carries.
    pub camera: Option<Camera>,
    /// A light the node carries.
    pub light: Option<Light>,
    /// What the node draws.
    pub draw: Option<(MeshHandle, PbrMaterial)>,
    /// How its mesh is posed, when it is skinned or morphed.
    pub deform: Option<PrefabDeform>,
    /// `KHR_materials_variants`: (variant, material) for each variant that changes what it draws
    /// with ([`Prefab::variants`] names them).
    pub variants: Vec<(usize, PbrMaterial)>,
}

/// How a prefab node's mesh is posed: its skin's joints and its morph weights.
#[derive(Clone, Debug, PartialEq)]
pub struct PrefabDeform {
    /// The skin's joints as indices of prefab nodes, and their inverse bind matrices.
    pub skin: Option<(Vec<usize>, Arc<[Mat4]>)>,
    /// The morph weights it starts with (one per target; empty without targets).
    pub weights: Vec<f32>,
}

/// A prefab's animations and what their targets are among its nodes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrefabAnimation {
    /// The clips; their node targets index `nodes`.
    pub clips: Arc<[AnimationClip]>,
    /// Animated node (the clips' node index) → prefab node.
    pub nodes: Vec<usize>,
    /// Animated node → the prefab nodes drawing its mesh (whose weights it animates).
    pub morphs: Vec<Vec<usize>>,
    /// glTF material → the prefab nodes drawing with it.
    pub materials: Vec<Vec<usize>>,
    /// glTF light → the prefab nodes carrying it.
    pub lights: Vec<Vec<usize>>,
}

impl PrefabNode {
    /// A node with only a transform, under `parent`.
    pub fn empty(parent: Option<usize>, transform: Transform) -> Self {
        Self {
            parent,
            transform,
            name: None,
            camera: None,
            light: None,
            draw: None,
            deform: None,
            variants: Vec::new(),
        }
    }
}

/// A figure ready to spawn: its nodes, parents first, and the meshes and textures it owns.
#[derive(Clone, Debug, Default)]
pub struct Prefab {
    /// The root entity's [`Name`].
    pub name: String,
    /// The nodes, parents before their children.
    pub nodes: Vec<PrefabNode>,
    /// The meshes the prefab owns.
    pub meshes: Vec<MeshHandle>,
    /// The textures the prefab owns.
    pub textures: Vec<TextureHandle>,
    /// Bounds of the geometry in the prefab's own space (the root at identity).
    pub bounds: Option<(Vec3, Vec3)>,
    /// GPU bytes of its meshes and textures (mips included), for cache budgets.
    pub gpu_bytes: u64,
    /// Labels placed in the prefab's space (the sphere grid's rows and columns).
    pub labels: Vec<(Vec3, String)>,
    /// Where the load's time went (zero for the built-in figures).
    pub timings: LoadTimings,
    /// Its animations, if it has any: the spawned root gets an [`AnimationPlayer`].
    pub animation: Option<PrefabAnimation>,
    /// `KHR_materials_variants`' names ([`select_variant`] picks one).
    pub variants: Vec<String>,
}

/// The entities one [`Prefab::spawn`] made.
#[derive(Clone, Debug, PartialEq)]
pub struct Spawned {
    /// The new root entity, carrying the spawn's transform and the prefab's name.
    pub root: hecs::Entity,
    /// Every entity but the root, in node order.
    pub entities: Vec<hecs::Entity>,
    /// The entities that carry a glTF camera.
    pub cameras: Vec<hecs::Entity>,
}

impl Spawned {
    /// Despawns the root and every entity.
    pub fn despawn(&self, world: &mut hecs::World) {
        for &entity in self.entities.iter().chain(std::iter::once(&self.root)) {
            let _ = world.despawn(entity);
        }
    }
}

impl Prefab {
    /// Spawns the prefab under a new root entity with transform `root`.
    pub fn spawn(&self, world: &mut hecs::World, root: Transform) -> Spawned {
        let root = world.spawn((root, Name(self.name.clone())));
        let mut spawned = Spawned { root, entities: Vec::with_capacity(self.nodes.len()), cameras: Vec::new() };
        for node in &self.nodes {
            let parent = node.parent.and_then(|p| spawned.entities.get(p).copied()).unwrap_or(root);
            let entity = world.spawn((node.transform, Parent(parent)));
            if let Some(name) = &node.name {
                let _ = world.insert_one(entity, Name(name.clone()));
            }
            if let Some(camera) = node.camera {
                let _ = world.insert_one(entity, camera);
                spawned.cameras.push(entity);
            }
            if let Some(light) = node.light {
                let _ = world.insert_one(entity, light);
            }
            if let Some((mesh, material)) = node.draw {
                let _ = world.insert(entity, (Mesh(mesh), material));
                if let Some(deform) = &node.deform {
                    let _ = world.insert(entity, (Deform { source: mesh }, MorphWeights(deform.weights.clone())));
                }
                if !node.variants.is_empty() {
                    let variants = MaterialVariants { default: material, by_variant: node.variants.clone() };
                    let _ = world.insert_one(entity, variants);
                }
            }
            spawned.entities.push(entity);
        }
        // Skins name their joints by node, which may come after the mesh's.
        for (node, &entity) in self.nodes.iter().zip(&spawned.entities) {
            if let Some((joints, inverse_bind)) = node.deform.as_ref().and_then(|d| d.skin.as_ref()) {
                let joints = joints.iter().map(|&j| spawned.entities.get(j).copied().unwrap_or(root)).collect();
                let _ = world.insert_one(entity, Skin { joints, inverse_bind: inverse_bind.clone() });
            }
        }
        if let Some(animation) = &self.animation {
            let entity = |i: &usize| spawned.entities.get(*i).copied().unwrap_or(root);
            let entities = |lists: &[Vec<usize>]| lists.iter().map(|l| l.iter().map(entity).collect()).collect();
            let targets = AnimationTargets {
                nodes: animation.nodes.iter().map(entity).collect(),
                rest: animation
                    .nodes
                    .iter()
                    .map(|&i| self.nodes.get(i).map_or(Transform::IDENTITY, |n| n.transform))
                    .collect(),
                morphs: entities(&animation.morphs),
                rest_weights: animation
                    .morphs
                    .iter()
                    .map(|l| {
                        l.first()
                            .and_then(|&i| self.nodes.get(i)?.deform.as_ref())
                            .map_or(Vec::new(), |d| d.weights.clone())
                    })
                    .collect(),
                materials: entities(&animation.materials),
                lights: entities(&animation.lights),
            };
            let player = AnimationPlayer::new(animation.clips.clone(), Arc::new(targets));
            let _ = world.insert_one(root, player);
        }
        spawned
    }

    /// The transform that puts the prefab's bounding sphere at the origin with radius 1, so
    /// every figure fills the same view.
    pub fn normalising_transform(&self) -> Transform {
        let Some((lo, hi)) = self.bounds else { return Transform::IDENTITY };
        let centre = (lo + hi) * 0.5;
        let radius = (hi - lo).length() * 0.5;
        if !(radius.is_finite() && centre.is_finite()) || radius <= 1e-12 {
            return Transform::IDENTITY;
        }
        let scale = 1.0 / radius;
        Transform { translation: -centre * scale, scale: Vec3::splat(scale), ..Transform::IDENTITY }
    }

    /// Frees the meshes and textures the prefab owns (spawned copies stop drawing).
    pub fn free(&self, renderer: &mut Renderer) {
        free_resources(renderer, &self.meshes, &self.textures);
    }
}

/// Frees meshes and textures (handles already freed are skipped).
pub(crate) fn free_resources(renderer: &mut Renderer, meshes: &[MeshHandle], textures: &[TextureHandle]) {
    for &mesh in meshes {
        let _ = renderer.remove_mesh(mesh);
    }
    for &texture in textures {
        let _ = renderer.remove_texture(texture);
    }
}

/// The built-in sphere: radius 1 at the origin, one material.
pub fn sphere_prefab(renderer: &mut Renderer, material: PbrMaterial) -> Result<Prefab> {
    let data = uv_sphere(1.0, 128, 64);
    let mesh = renderer.add_mesh(&data)?;
    let node = PrefabNode {
        name: Some("sphere".into()),
        draw: Some((mesh, material)),
        ..PrefabNode::empty(None, Transform::IDENTITY)
    };
    Ok(Prefab {
        name: "sphere".into(),
        nodes: vec![node],
        meshes: vec![mesh],
        bounds: Some((Vec3::splat(-1.0), Vec3::ONE)),
        gpu_bytes: renderer.mesh_bytes(mesh).unwrap_or(0),
        ..Prefab::default()
    })
}

/// The glass sphere's material: a clear, smooth dielectric of index 1.5 that transmits all the
/// light its surface does not reflect (`KHR_materials_transmission` 1, `KHR_materials_ior` 1.5).
/// It bounds a volume (`KHR_materials_volume`, thickness 2: the unit sphere's diameter) with no
/// absorption.
pub fn glass_material() -> PbrMaterial {
    PbrMaterial { transmission: 1.0, ior: 1.5, thickness: 2.0, ..PbrMaterial::with_factors([1.0; 3], 0.0, 0.0) }
}

/// The transmission grid's pane: a box 1.8 wide and high, [`PANE_THICKNESS`] thick, centred.
pub fn glass_pane() -> MeshData {
    let mut pane = cube(1.0);
    let size = Vec3::new(1.8, 1.8, PANE_THICKNESS);
    pane.vertices.iter_mut().for_each(|v| v.position = (Vec3::from(v.position) * size).into());
    pane
}

/// Thickness of the transmission grid's panes ([`glass_pane`]), their volume's.
pub const PANE_THICKNESS: f32 = 0.4;

/// Width of the transmission grid's checkered wall, and how far behind the grid's centre it
/// stands.
const BACKDROP_SIZE: f32 = 64.0;
const BACKDROP_DEPTH: f32 = 4.0;

/// Rows and columns of the sphere grids.
pub const GRID_SIZE: usize = 7;
/// Centre-to-centre distance of the grid's unit spheres.
const GRID_SPACING: f32 = 2.5;

/// The metallic of row `row` and the roughness of column `column` of the sphere grid: 0 at the
/// top row and the left column, 1 at the bottom and the right.
pub fn grid_factors(row: usize, column: usize) -> (f32, f32) {
    Sweep::MetallicRoughness.values(row, column)
}

/// Which two material parameters a sphere grid sweeps, by row (top to bottom) and by column
/// (left to right), over a base of the grid's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// Metallic by row, roughness by column (the core material).
    MetallicRoughness,
    /// `KHR_materials_clearcoat`: the coat's factor by row, its roughness by column, over a
    /// rough dielectric (roughness 0.6).
    Clearcoat,
    /// `KHR_materials_ior` and `KHR_materials_specular`: the specular strength by row, the index
    /// of refraction by column (1 to 2.5), over a fairly smooth dielectric (roughness 0.3).
    Specular,
    /// `KHR_materials_anisotropy`: the strength by row, the rotation from the tangent (the
    /// spheres' tangents run along their parallels) by column (0 to 180 degrees), over a
    /// brushed metal (roughness 0.25).
    Anisotropy,
    /// `KHR_materials_iridescence`: the factor by row, the film's thickness by column (100 to
    /// 1000 nm, index 1.3), over a polished grey metal (roughness 0.2), as an oxide film tints
    /// steel or titanium.
    Iridescence,
    /// `KHR_materials_sheen`: the sheen colour's intensity (white, 0 to 1) by row, the sheen's
    /// roughness by column, over a rough dark red dielectric (roughness 0.8), as velvet.
    Sheen,
    /// `KHR_materials_transmission` and `KHR_materials_volume`: the index of refraction by row
    /// (1.1 to 2), the roughness by column, of panes of amber glass, each a volume ([`glass_pane`]:
    /// its thickness [`PANE_THICKNESS`] the material's; attenuation colour (0.95, 0.75, 0.5) at
    /// distance 0.05, a world distance: fitted into the unit sphere, a pane is about 0.033
    /// thick), turned 35 degrees about the vertical so that they shift what is behind them by
    /// their index, in front of an unlit checkered wall that shows their refraction and blur.
    Transmission,
    /// `KHR_materials_diffuse_transmission`: the factor by row, the transmitted light's colour
    /// by column (white to amber), of thin double-sided sheets of a leaf-green rough dielectric
    /// (roughness 0.5) facing the camera, lit from behind by a light the figure carries
    /// ([`BACKLIGHT_DIRECTION`]) and by the environment behind, as leaves and paper are.
    DiffuseTransmission,
}

impl Sweep {
    /// The prefab's name: the figure's name in the list.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::MetallicRoughness => "grid",
            Sweep::Clearcoat => "clearcoat-grid",
            Sweep::Specular => "specular-grid",
            Sweep::Anisotropy => "anisotropy-grid",
            Sweep::Iridescence => "iridescence-grid",
            Sweep::Sheen => "sheen-grid",
            Sweep::Transmission => "transmission-grid",
            Sweep::DiffuseTransmission => "diffuse-transmission-grid",
        }
    }

    /// The base colour of the extension grids (the metallic-roughness grid takes the figure
    /// list's `grid_color`): a red paint under the coat, a dark blue dielectric for the
    /// specular grid (whose reflection is then what shows), a pale metal for the anisotropy, a
    /// grey metal under the film, a dark red cloth under the sheen.
    pub fn base_color(self) -> Option<[f32; 3]> {
        match self {
            Sweep::MetallicRoughness => None,
            Sweep::Clearcoat => Some([0.5, 0.04, 0.03]),
            Sweep::Specular => Some([0.03, 0.06, 0.2]),
            Sweep::Anisotropy => Some([0.95, 0.93, 0.88]),
            Sweep::Iridescence => Some([0.45, 0.45, 0.45]),
            Sweep::Sheen => Some([0.25, 0.02, 0.04]),
            Sweep::Transmission => Some([1.0; 3]),
            Sweep::DiffuseTransmission => Some([0.12, 0.35, 0.06]),
        }
    }

    /// The parameters' names: (by row, by column).
    pub fn axes(self) -> (&'static str, &'static str) {
        match self {
            Sweep::MetallicRoughness => ("metallic", "roughness"),
            Sweep::Clearcoat => ("clearcoat", "clearcoat roughness"),
            Sweep::Specular => ("specular", "ior"),
            Sweep::Anisotropy => ("anisotropy", "rotation (deg)"),
            Sweep::Iridescence => ("iridescence", "thickness (nm)"),
            Sweep::Sheen => ("sheen", "sheen roughness"),
            Sweep::Transmission => ("ior", "roughness"),
            Sweep::DiffuseTransmission => ("factor", "colour (white to amber)"),
        }
    }

    /// The row's and the column's values at (`row`, `column`).
    pub fn values(self, row: usize, column: usize) -> (f32, f32) {
        let step = |i: usize| i as f32 / (GRID_SIZE - 1) as f32;
        match self {
            Sweep::MetallicRoughness | Sweep::Clearcoat | Sweep::Sheen | Sweep::DiffuseTransmission => {
                (step(row), step(column))
            }
            Sweep::Transmission => (1.1 + 0.9 * step(row), step(column)),
            Sweep::Specular => (step(row), 1.0 + 1.5 * step(column)),
            Sweep::Anisotropy => (step(row), 180.0 * step(column)),
            Sweep::Iridescence => (step(row), 100.0 + 900.0 * step(column)),
        }
    }

    /// The material at (`row`, `column`) over `base_color`.
    pub fn material(self, row: usize, column: usize, base_color: [f32; 3]) -> PbrMaterial {
        let (a, b) = self.values(row, column);
        match self {
            Sweep::MetallicRoughness => PbrMaterial::with_factors(base_color, a, b),
            Sweep::Clearcoat => {
                PbrMaterial { clearcoat: a, clearcoat_roughness: b, ..PbrMaterial::with_factors(base_color, 0.0, 0.6) }
            }
            Sweep::Specular => PbrMaterial { specular: a, ior: b, ..PbrMaterial::with_factors(base_color, 0.0, 0.3) },
            Sweep::Anisotropy => PbrMaterial {
                anisotropy_strength: a,
                anisotropy_rotation: b.to_radians(),
                ..PbrMaterial::with_factors(base_color, 1.0, 0.25)
            },
            Sweep::Iridescence => PbrMaterial {
                iridescence: a,
                iridescence_thickness_max: b,
                ..PbrMaterial::with_factors(base_color, 1.0, 0.2)
            },
            Sweep::Sheen => PbrMaterial {
                sheen_color: [a; 3],
                sheen_roughness: b,
                ..PbrMaterial::with_factors(base_color, 0.0, 0.8)
            },
            Sweep::Transmission => PbrMaterial {
                transmission: 1.0,
                ior: a,
                thickness: PANE_THICKNESS,
                attenuation_color: [0.95, 0.75, 0.5],
                attenuation_distance: 0.05,
                ..PbrMaterial::with_factors(base_color, 0.0, b)
            },
            Sweep::DiffuseTransmission => {
                let color = Vec3::ONE.lerp(Vec3::from(AMBER), b).to_array();
                PbrMaterial {
                    diffuse_transmission: a,
                    diffuse_transmission_color: color,
                    double_sided: true,
                    ..PbrMaterial::with_factors(base_color, 0.0, 0.5)
                }
            }
        }
    }
}

/// The diffuse transmission grid's colour at its right-hand column ([`Sweep::DiffuseTransmission`]).
const AMBER: [f32; 3] = [1.0, 0.45, 0.08];

/// The direction the diffuse transmission grid's backlight travels: towards the camera (which
/// looks down -Z), from above and to the left, so that it lights the sheets' far sides.
pub const BACKLIGHT_DIRECTION: Vec3 = Vec3::new(0.35, -0.45, 0.82);

/// The diffuse transmission grid's backlight: a white sun of 4 lux.
const BACKLIGHT_ILLUMINANCE: f32 = 4.0;

/// The built-in 7x7 grid of unit spheres in the XY plane, facing +Z: metallic by row, roughness
/// by column ([`grid_factors`]), all of `base_color`; one shared mesh.
pub fn grid_prefab(renderer: &mut Renderer, base_color: [f32; 3]) -> Result<Prefab> {
    sweep_prefab(renderer, Sweep::MetallicRoughness, base_color)
}

/// A 7x7 grid of unit spheres in the XY plane, facing +Z, sweeping `sweep`'s two parameters over
/// `base_color`; one shared mesh. Labelled: each row's value on its left, each column's above
/// it, and the two axes' names.
pub fn sweep_prefab(renderer: &mut Renderer, sweep: Sweep, base_color: [f32; 3]) -> Result<Prefab> {
    let data = match sweep {
        Sweep::Transmission => glass_pane(),
        // A thin sheet: one square (white vertex colours), its material double-sided.
        Sweep::DiffuseTransmission => checkerboard(1.8, 1, [1.0; 3], [1.0; 3]),
        _ => uv_sphere(1.0, 64, 32),
    };
    let mesh = renderer.add_mesh(&data)?;
    let turn = if sweep == Sweep::Transmission { Quat::from_rotation_y(35f32.to_radians()) } else { Quat::IDENTITY };
    let half = (GRID_SIZE - 1) as f32 * GRID_SPACING * 0.5;
    let at = |row: usize, column: usize| {
        Vec3::new(column as f32 * GRID_SPACING - half, half - row as f32 * GRID_SPACING, 0.0)
    };
    let (row_axis, column_axis) = sweep.axes();
    let mut nodes = Vec::with_capacity(GRID_SIZE * GRID_SIZE);
    let mut labels = Vec::new();
    for row in 0..GRID_SIZE {
        for column in 0..GRID_SIZE {
            let (a, b) = sweep.values(row, column);
            nodes.push(PrefabNode {
                name: Some(format!("{row_axis} {a:.2}, {column_axis} {b:.2}")),
                draw: Some((mesh, sweep.material(row, column, base_color))),
                ..PrefabNode::empty(None, Transform { rotation: turn, ..Transform::from_translation(at(row, column)) })
            });
        }
        labels.push((at(row, 0) - Vec3::new(GRID_SPACING * 0.7, 0.0, 0.0), format!("{:.2}", sweep.values(row, 0).0)));
    }
    for column in 0..GRID_SIZE {
        labels.push((
            at(0, column) + Vec3::new(0.0, GRID_SPACING * 0.55, 0.0),
            format!("{:.2}", sweep.values(0, column).1),
        ));
    }
    // The axes' names: the column parameter along the top, the row parameter down the left.
    labels.push((at(0, GRID_SIZE / 2) + Vec3::new(0.0, GRID_SPACING * 0.95, 0.0), column_axis.into()));
    labels.push((at(0, 0) + Vec3::new(-GRID_SPACING * 0.7, GRID_SPACING * 0.55, 0.0), row_axis.into()));
    let mut meshes = vec![mesh];
    if sweep == Sweep::Transmission {
        // The wall behind (the figure's bounds stay the grid's, which the camera frames).
        // Unlit (its colour is its radiance), so that both renderers show it exactly and what
        // differs through the glass is the glass's doing.
        let wall = renderer.add_mesh(&checkerboard(BACKDROP_SIZE, 48, [0.8; 3], [0.05; 3]))?;
        meshes.push(wall);
        let unlit = PbrMaterial { unlit: true, ..PbrMaterial::with_factors([1.0; 3], 0.0, 1.0) };
        nodes.push(PrefabNode {
            name: Some("checkered wall".into()),
            draw: Some((wall, unlit)),
            ..PrefabNode::empty(None, Transform::from_translation(Vec3::new(0.0, 0.0, -BACKDROP_DEPTH)))
        });
    }
    if sweep == Sweep::DiffuseTransmission {
        nodes.push(PrefabNode {
            name: Some("backlight".into()),
            light: Some(Light::directional([1.0; 3], BACKLIGHT_ILLUMINANCE)),
            ..PrefabNode::empty(None, Transform::looking_along(BACKLIGHT_DIRECTION.normalize()))
        });
    }
    let extent = Vec3::new(half + 1.0, half + 1.0, 1.0);
    let gpu_bytes = meshes.iter().map(|&m| renderer.mesh_bytes(m).unwrap_or(0)).sum();
    Ok(Prefab {
        name: sweep.name().into(),
        nodes,
        meshes,
        bounds: Some((-extent, extent)),
        gpu_bytes,
        labels,
        ..Prefab::default()
    })
}

/// Draws `entities` (a spawned figure's) with material variant `variant` (an index into its
/// prefab's [`Prefab::variants`]; `None`: the file's default materials): each entity with
/// [`MaterialVariants`] gets the material the variant gives it. Returns how many changed.
pub fn select_variant(world: &mut hecs::World, entities: &[hecs::Entity], variant: Option<usize>) -> usize {
    let mut changed = 0;
    for &entity in entities {
        let Ok((variants, material)) = world.query_one_mut::<(&MaterialVariants, &mut PbrMaterial)>(entity) else {
            continue;
        };
        let chosen = variants.material(variant);
        if *material != chosen {
            *material = chosen;
            changed += 1;
        }
    }
    changed
}
