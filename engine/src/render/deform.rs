//! Skinned and morphed meshes on the GPU (`shaders/deform.wgsl`). Each source mesh with a
//! deformation keeps its morph deltas and skin influences in one storage buffer. Each entity
//! that draws it gets a posed copy: a mesh of its own in the mesh cache (so the scene, shadow and
//! probe passes draw it like any other), whose vertices are one copy's range of a buffer shared
//! by every copy of that source (a page), beside a pose (its morph weights and joint matrices) in
//! the page's pose buffer. The pose system writes the poses that changed into the pages' CPU
//! copies and uploads each page's changed range once; the frame's first pass runs one dispatch a
//! page: every copy of a source in one go, however many entities. An entity whose pose did not change costs a comparison of
//! its bytes. Meshes without a deformation never reach this file: instancing stays theirs.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

use glam::Mat4;

use super::bindings::{buffer_entry, deform as binding};
use super::caches::MeshCache;
use super::instances::InstanceTable;
use super::uniforms::DeformParams;
use crate::assets::Vertex;
use crate::assets::deform::{Deformation, pack_influences, target_rows};
use crate::ecs::MeshHandle;
use crate::error::{EngineError, Result};
use crate::gpu::shaders;

/// vec4 rows of a pose's header (`DeformParams`).
const HEADER_ROWS: u64 = 3;
const ROW: u64 = 16;
/// Most copies one page holds (a dispatch's z dimension).
const MAX_PAGE_COPIES: u32 = 65_535;

/// A source mesh's deformation on the GPU, and the pages of its posed copies.
#[derive(Debug)]
struct Source {
    deformation: Arc<Deformation>,
    buffer: wgpu::Buffer,
    /// Everything but the per-copy fields, which each pose fills in.
    params: DeformParams,
    /// Bytes of one copy's vertices.
    vertex_bytes: u64,
    pages: Vec<Page>,
    /// Bytes of each pose slot (a multiple of 16; 0 before the first pose).
    stride: u64,
}

/// Up to a page's capacity of copies of one source: their vertices and poses on the GPU, and
/// the poses' CPU copy.
#[derive(Debug, Default)]
struct Page {
    /// Copies in use or freed: the dispatch covers all of them.
    copies: u32,
    free: Vec<u32>,
    /// The posed meshes, by copy (to move them to a larger buffer).
    meshes: Vec<Option<MeshHandle>>,
    /// The poses, copy after copy, `stride` bytes each.
    data: Vec<u8>,
    /// Bytes of `data` changed since the last upload.
    dirty: Option<Range<usize>>,
    /// Uploaded poses the deform pass has not yet run on.
    pending: bool,
    gpu: Option<PageGpu>,
}

#[derive(Debug)]
struct PageGpu {
    /// Copies the buffers hold.
    capacity: u32,
    posed: wgpu::Buffer,
    poses: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// What one entity's pose is: its source mesh, morph weights and joint matrices (in the mesh's
/// space).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PoseRequest<'a> {
    pub(crate) entity: hecs::Entity,
    pub(crate) source: MeshHandle,
    pub(crate) weights: &'a [f32],
    pub(crate) joints: &'a [Mat4],
}

/// One entity's posed copy.
#[derive(Debug)]
struct Posed {
    source: MeshHandle,
    /// The posed copy in the mesh cache (what the entity's `Mesh` names).
    mesh: MeshHandle,
    page: usize,
    copy: u32,
    /// Posed in this frame's pass over the entities.
    seen: bool,
}

/// The deform pass's pipeline (made on first use: nothing is compiled for scenes without a
/// deformed mesh), the sources and the posed copies.
#[derive(Debug, Default)]
pub(crate) struct Deformer {
    pipeline: Option<(wgpu::ComputePipeline, wgpu::BindGroupLayout)>,
    sources: HashMap<MeshHandle, Source>,
    posed: HashMap<hecs::Entity, Posed>,
    /// This frame's pose bytes being built (reused).
    bytes: Vec<u8>,
    /// Poses written since creation.
    pub(crate) writes: u64,
}

impl Deformer {
    /// Uploads `deformation` for mesh `handle` (whose vertices it must match).
    pub(crate) fn add(
        &mut self,
        device: &wgpu::Device,
        meshes: &MeshCache,
        handle: MeshHandle,
        deformation: Arc<Deformation>,
    ) -> Result<()> {
        let mesh = meshes.get(handle).ok_or_else(|| EngineError::InvalidHandle(format!("no mesh {handle:?}")))?;
        let n = mesh.source.vertices.len();
        let d = &deformation;
        let mismatch = d.targets.iter().any(|t| t.positions.len() != n)
            || d.skin.as_ref().is_some_and(|s| s.joints.len() != n * s.sets * 4 || s.weights.len() != n * s.sets * 4);
        if mismatch {
            return Err(EngineError::InvalidHandle(format!("a deformation does not match its mesh's {n} vertices")));
        }
        let (normals, tangents) = (d.has_normals(), d.has_tangents());
        let rows = 1 + u32::from(normals) + u32::from(tangents);
        let sets = d.skin.as_ref().map_or(0, |s| s.sets);
        let target_rows_total = d.targets.len() as u64 * n as u64 * u64::from(rows);
        let total = target_rows_total + n as u64 * sets as u64 * 2;
        let limit = device.limits().max_storage_buffer_binding_size;
        if total.max(1) * ROW > limit || n as u64 * std::mem::size_of::<Vertex>() as u64 > limit {
            return Err(EngineError::InvalidHandle(format!(
                "a mesh of {n} vertices with {} morph targets needs {} MB of deformation data, past the device's {} MB",
                d.targets.len(),
                (total * ROW) >> 20,
                limit >> 20
            )));
        }
        let mut data: Vec<[u32; 4]> = Vec::with_capacity(total.max(1) as usize);
        for target in &d.targets {
            for v in 0..n {
                data.extend(target_rows(target, v, normals, tangents).map(|r| r.to_array().map(f32::to_bits)));
            }
        }
        if let Some(skin) = &d.skin {
            data.extend(pack_influences(skin));
        }
        if data.is_empty() {
            data.push([0; 4]);
        }
        let buffer = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("deform::source"),
                contents: bytemuck::cast_slice(&data),
                usage: wgpu::BufferUsages::STORAGE,
            },
        );
        let params = DeformParams {
            vertex_count: n as u32,
            target_count: d.targets.len() as u32,
            sets: sets as u32,
            rows,
            normal_row: if normals { 1 } else { 0 },
            tangent_row: if tangents { 1 + u32::from(normals) } else { 0 },
            skin_offset: target_rows_total as u32,
            joint_offset: 0,
            joint_count: 0,
            pose_rows: 0,
            _pad1: 0,
            _pad2: 0,
        };
        let vertex_bytes = n as u64 * std::mem::size_of::<Vertex>() as u64;
        self.sources.insert(handle, Source { deformation, buffer, params, vertex_bytes, pages: Vec::new(), stride: 0 });
        Ok(())
    }

    /// The deformation uploaded for `handle`.
    pub(crate) fn deformation(&self, handle: MeshHandle) -> Option<&Arc<Deformation>> {
        self.sources.get(&handle).map(|s| &s.deformation)
    }

    /// Forgets the deformation of a freed mesh and its pages (its posed copies are freed when
    /// their entities are next not posed).
    pub(crate) fn remove_source(&mut self, handle: MeshHandle) {
        self.sources.remove(&handle);
    }

    /// Poses `entity`'s copy of `source` by `weights` and `joints` (in the mesh's space) and
    /// returns the copy's handle, made on the entity's first pose; `None` when `source` has no
    /// deformation. A pose equal to the last one writes nothing.
    pub(crate) fn pose(
        &mut self,
        device: &wgpu::Device,
        meshes: &mut MeshCache,
        instances: &mut InstanceTable,
        request: PoseRequest<'_>,
    ) -> Option<MeshHandle> {
        let PoseRequest { entity, source, weights, joints } = request;
        let src = self.sources.get_mut(&source)?;
        let source_bounds = meshes.get(source)?.bounds;
        // The pose's bytes: the parameters, the weights four to a row, the joint matrices.
        let weight_rows = src.params.target_count.div_ceil(4);
        let joint_count = if src.params.sets > 0 { joints.len() as u32 } else { 0 };
        let size = (HEADER_ROWS + u64::from(weight_rows) + 4 * u64::from(joint_count)).max(HEADER_ROWS + 1) * ROW;
        if size > src.stride {
            grow_stride(src, size);
        }
        let params =
            DeformParams { joint_offset: weight_rows, joint_count, pose_rows: (src.stride / ROW) as u32, ..src.params };
        self.bytes.clear();
        self.bytes.extend_from_slice(bytemuck::bytes_of(&params));
        for t in 0..weight_rows as usize * 4 {
            let w = weights.get(t).copied().filter(|w| w.is_finite() && t < src.params.target_count as usize);
            self.bytes.extend_from_slice(&w.unwrap_or(0.0).to_ne_bytes());
        }
        for m in &joints[..joint_count as usize] {
            self.bytes.extend_from_slice(bytemuck::bytes_of(m));
        }
        self.bytes.resize(src.stride as usize, 0);

        if self.posed.get(&entity).is_none_or(|p| p.source != source) {
            if let Some(old) = self.posed.remove(&entity) {
                release(&mut self.sources, meshes, &old);
            }
            let src = self.sources.get_mut(&source)?;
            let (page, copy) = allocate(src, device.limits().max_storage_buffer_binding_size)?;
            let layout = &pipeline(&mut self.pipeline, device).1;
            ensure_capacity(device, layout, meshes, source, src, page);
            let gpu = src.pages[page].gpu.as_ref()?;
            let mesh = meshes.add_view(source, gpu.posed.clone(), u64::from(copy) * src.vertex_bytes)?;
            src.pages[page].meshes[copy as usize] = Some(mesh);
            self.posed.insert(entity, Posed { source, mesh, page, copy, seen: false });
        }
        let src = self.sources.get_mut(&source)?;
        let posed = self.posed.get_mut(&entity)?;
        posed.seen = true;
        let page = &mut src.pages[posed.page];
        let start = posed.copy as usize * src.stride as usize;
        let slot = &mut page.data[start..start + src.stride as usize];
        if *slot != *self.bytes {
            slot.copy_from_slice(&self.bytes);
            let range = start..start + self.bytes.len();
            page.dirty =
                Some(page.dirty.take().map_or(range.clone(), |d| d.start.min(range.start)..d.end.max(range.end)));
            let bounds = src.deformation.posed_bounds(source_bounds, weights, &joints[..joint_count as usize]);
            meshes.set_bounds(posed.mesh, bounds);
            instances.moved_pose(entity, meshes);
            self.writes += 1;
        }
        Some(posed.mesh)
    }

    /// Ends a frame's posing: frees the copies of entities that were not posed (gone, or no
    /// longer deformed) and uploads each page's changed poses, one write a page; the frame's
    /// deform pass ([`Self::record`]) then poses those pages.
    pub(crate) fn finish(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, meshes: &mut MeshCache) {
        let sources = &mut self.sources;
        self.posed.retain(|_, posed| {
            let keep = std::mem::take(&mut posed.seen);
            if !keep {
                release(sources, meshes, posed);
            }
            keep
        });
        for (&handle, src) in self.sources.iter_mut() {
            for page in 0..src.pages.len() {
                if src.pages[page].dirty.is_none() {
                    continue;
                }
                // Pages whose slots grew lost their buffers: made again, everything uploaded.
                let layout = &pipeline(&mut self.pipeline, device).1;
                ensure_capacity(device, layout, meshes, handle, src, page);
                let page = &mut src.pages[page];
                let (Some(gpu), Some(range)) = (&page.gpu, page.dirty.take()) else { continue };
                queue.write_buffer(&gpu.poses, range.start as u64, &page.data[range]);
                page.pending = true;
            }
        }
    }

    /// The deform pass: one dispatch per page whose poses changed, every copy in it (the
    /// frame's first pass, [`super::graph::render_frame`]).
    pub(crate) fn record(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        let pending = |p: &Page| p.pending && p.gpu.is_some();
        if !self.sources.values().flat_map(|s| &s.pages).any(pending) {
            return;
        }
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("deform"), timestamp_writes: None });
        pass.set_pipeline(&pipeline(&mut self.pipeline, device).0);
        for src in self.sources.values_mut() {
            let (x, y) = super::instances::grid(src.params.vertex_count);
            for page in &mut src.pages {
                let Some(gpu) = page.gpu.as_ref().filter(|_| std::mem::take(&mut page.pending)) else { continue };
                pass.set_bind_group(0, &gpu.bind_group, &[]);
                pass.dispatch_workgroups(x, y, page.copies);
            }
        }
    }

    /// Poses every page again at the next deform pass (the last frame's commands may not have
    /// run).
    pub(crate) fn invalidate(&mut self) {
        self.sources.values_mut().flat_map(|s| &mut s.pages).for_each(|p| p.pending = p.gpu.is_some());
    }

    /// The posed copy `entity` draws, if it has one.
    pub(crate) fn posed_mesh(&self, entity: hecs::Entity) -> Option<MeshHandle> {
        self.posed.get(&entity).map(|p| p.mesh)
    }

    /// Posed copies held.
    pub(crate) fn posed_count(&self) -> usize {
        self.posed.len()
    }

    /// The same sources on a new device (`meshes` rebuilt already, under the same handles);
    /// the posed copies are dropped from `meshes` and made again by the next frame's poses.
    pub(crate) fn rebuild(&self, device: &wgpu::Device, meshes: &mut MeshCache) -> Result<Self> {
        let mut fresh = Deformer::default();
        for (&handle, source) in &self.sources {
            fresh.add(device, meshes, handle, source.deformation.clone())?;
        }
        for posed in self.posed.values() {
            meshes.remove(posed.mesh);
        }
        Ok(fresh)
    }
}

/// Every pose slot of `src` made `size` bytes (16-aligned): each page's copies moved to the new
/// stride, all of them to be uploaded again.
fn grow_stride(src: &mut Source, size: u64) {
    let old = src.stride as usize;
    let new = size.div_ceil(ROW) * ROW;
    for page in &mut src.pages {
        let mut data = vec![0u8; page.copies as usize * new as usize];
        for c in 0..page.copies as usize {
            data[c * new as usize..c * new as usize + old].copy_from_slice(&page.data[c * old..(c + 1) * old]);
        }
        page.data = data;
        page.gpu = None;
        page.dirty = (!page.data.is_empty()).then_some(0..page.data.len());
    }
    src.stride = new;
}

/// A copy of `src`: a freed one, else a new one in the first page with room (a new page when
/// none has); `None` when one copy does not fit a storage buffer of `limit` bytes.
fn allocate(src: &mut Source, limit: u64) -> Option<(usize, u32)> {
    let per_page =
        (limit / src.vertex_bytes.max(1)).min(limit / src.stride.max(1)).min(u64::from(MAX_PAGE_COPIES)) as u32;
    if per_page == 0 {
        log::warn!("a posed mesh of {} bytes does not fit a storage buffer; drawn in its bind pose", src.vertex_bytes);
        return None;
    }
    for (i, page) in src.pages.iter_mut().enumerate() {
        if let Some(copy) = page.free.pop() {
            return Some((i, copy));
        }
        if page.copies < per_page {
            page.copies += 1;
            page.meshes.push(None);
            page.data.resize(page.copies as usize * src.stride as usize, 0);
            return Some((i, page.copies - 1));
        }
    }
    let page = Page { copies: 1, meshes: vec![None], data: vec![0; src.stride as usize], ..Page::default() };
    src.pages.push(page);
    Some((src.pages.len() - 1, 0))
}

/// Gives `posed`'s copy back to its page and frees its mesh.
fn release(sources: &mut HashMap<MeshHandle, Source>, meshes: &mut MeshCache, posed: &Posed) {
    meshes.remove(posed.mesh);
    if let Some(page) = sources.get_mut(&posed.source).and_then(|s| s.pages.get_mut(posed.page)) {
        page.free.push(posed.copy);
        if let Some(slot) = page.meshes.get_mut(posed.copy as usize) {
            *slot = None;
        }
    }
}

/// Gives page `page` of `src` buffers for all its copies (doubling): the copies already made are
/// moved to the new vertex buffer (their meshes re-pointed) and every pose is uploaded again.
fn ensure_capacity(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    meshes: &mut MeshCache,
    handle: MeshHandle,
    src: &mut Source,
    page: usize,
) {
    let copies = src.pages[page].copies;
    if src.pages[page].gpu.as_ref().is_some_and(|g| g.capacity >= copies) {
        return;
    }
    let capacity = copies.next_power_of_two().max(4);
    let buffer = |label, size: u64, usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(ROW),
            usage,
            mapped_at_creation: false,
        })
    };
    let storage = wgpu::BufferUsages::STORAGE;
    let posed = buffer(
        "deform::posed",
        u64::from(capacity) * src.vertex_bytes,
        storage | wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC,
    );
    let poses = buffer("deform::poses", u64::from(capacity) * src.stride, storage | wgpu::BufferUsages::COPY_DST);
    let Some(source_mesh) = meshes.get(handle) else { return };
    fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
    }
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("deform::bind_group"),
        layout,
        entries: &[
            entry(binding::SOURCE, &source_mesh.vertex_buffer),
            entry(binding::DEFORM, &src.buffer),
            entry(binding::POSES, &poses),
            entry(binding::POSED, &posed),
        ],
    });
    let page = &mut src.pages[page];
    for (copy, mesh) in page.meshes.iter().enumerate() {
        if let Some(mesh) = mesh {
            meshes.repoint(*mesh, posed.clone(), copy as u64 * src.vertex_bytes);
        }
    }
    page.dirty = (!page.data.is_empty()).then_some(0..page.data.len());
    page.gpu = Some(PageGpu { capacity, posed, poses, bind_group });
}

/// The deform pass's pipeline and layout, made the first time they are asked for.
fn pipeline<'a>(
    slot: &'a mut Option<(wgpu::ComputePipeline, wgpu::BindGroupLayout)>,
    device: &wgpu::Device,
) -> &'a (wgpu::ComputePipeline, wgpu::BindGroupLayout) {
    slot.get_or_insert_with(|| {
        let compute = wgpu::ShaderStages::COMPUTE;
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deform::layout"),
            entries: &[
                buffer_entry::<Vertex>(binding::SOURCE, compute, read, false),
                buffer_entry::<[u32; 4]>(binding::DEFORM, compute, read, false),
                // The parameters and at least one row of data.
                buffer_entry::<(DeformParams, [f32; 4])>(binding::POSES, compute, read, false),
                buffer_entry::<Vertex>(
                    binding::POSED,
                    compute,
                    wgpu::BufferBindingType::Storage { read_only: false },
                    false,
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("deform::pipeline_layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("deform::pose"),
            layout: Some(&pipeline_layout),
            module: &shaders::DEFORM.create(device),
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        (pipeline, layout)
    })
}
