//! Skinned and morphed meshes on the GPU (`shaders/deform.wgsl`). Each source mesh with a
//! deformation keeps its morph deltas and skin influences in one storage buffer; each entity
//! that draws it gets a posed copy (a mesh of its own in the mesh cache, so the scene, shadow
//! and probe passes draw it like any other) and a pose buffer (its morph weights and joint
//! matrices). A frame writes the poses that changed and runs one compute pass over them, before
//! the frame's passes; an entity whose pose did not change costs a comparison of its bytes.
//! Meshes without a deformation never reach this file: instancing stays theirs.

use std::collections::HashMap;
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

/// A source mesh's deformation on the GPU.
#[derive(Debug)]
struct Source {
    deformation: Arc<Deformation>,
    buffer: wgpu::Buffer,
    /// Everything but the joint fields, which each pose fills in.
    params: DeformParams,
}

/// One entity's posed copy.
#[derive(Debug)]
struct Posed {
    source: MeshHandle,
    /// The posed copy in the mesh cache (what the entity's `Mesh` names).
    mesh: MeshHandle,
    pose: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertex_count: u32,
    /// The bytes last written to `pose` (empty: none yet).
    last: Vec<u8>,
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
    /// Entities whose pose changed this frame, to dispatch (reused).
    pending: Vec<hecs::Entity>,
    /// Poses written since creation.
    pub(crate) writes: u64,
}

const ROW: u64 = 16;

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
        let limit = device.limits().max_storage_buffer_binding_size as u64;
        if total.max(1) * ROW > limit || n as u64 * std::mem::size_of::<Vertex>() as u64 > limit {
            return Err(EngineError::InvalidHandle(format!(
                "a mesh of {n} vertices with {} morph targets needs {} MB of deformation data, past the device's {} MB",
                d.targets.len(),
                total * ROW >> 20,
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
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        };
        self.sources.insert(handle, Source { deformation, buffer, params });
        Ok(())
    }

    /// The deformation uploaded for `handle`.
    pub(crate) fn deformation(&self, handle: MeshHandle) -> Option<&Arc<Deformation>> {
        self.sources.get(&handle).map(|s| &s.deformation)
    }

    /// Forgets the deformation of a freed mesh (its posed copies are freed when their entities
    /// are next not posed).
    pub(crate) fn remove_source(&mut self, handle: MeshHandle) {
        self.sources.remove(&handle);
    }

    /// Poses `entity`'s copy of `source` by `weights` and `joints` (in the mesh's space) and
    /// returns the copy's handle, made on the entity's first pose; `None` when `source` has no
    /// deformation. A pose equal to the last one writes nothing.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn pose(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        meshes: &mut MeshCache,
        instances: &mut InstanceTable,
        entity: hecs::Entity,
        source: MeshHandle,
        weights: &[f32],
        joints: &[Mat4],
    ) -> Option<MeshHandle> {
        let src = self.sources.get(&source)?;
        let source_mesh = meshes.get(source)?;
        let source_bounds = source_mesh.bounds;
        // The pose's bytes: the parameters, the weights four to a row, the joint matrices.
        let weight_rows = src.params.target_count.div_ceil(4);
        let joint_count = if src.params.sets > 0 { joints.len() as u32 } else { 0 };
        let params = DeformParams { joint_offset: weight_rows, joint_count, ..src.params };
        self.bytes.clear();
        self.bytes.extend_from_slice(bytemuck::bytes_of(&params));
        for t in 0..weight_rows as usize * 4 {
            let w = weights.get(t).copied().filter(|w| w.is_finite() && t < src.params.target_count as usize);
            self.bytes.extend_from_slice(&w.unwrap_or(0.0).to_ne_bytes());
        }
        for m in &joints[..joint_count as usize] {
            self.bytes.extend_from_slice(bytemuck::bytes_of(m));
        }
        // At least the one row of data the layout asks for.
        let min = std::mem::size_of::<(DeformParams, [f32; 4])>();
        if self.bytes.len() < min {
            self.bytes.resize(min, 0);
        }
        let size = self.bytes.len() as u64;
        let stale = self.posed.get(&entity).is_none_or(|p| p.source != source || p.pose.size() < size);
        if stale {
            if let Some(old) = self.posed.remove(&entity) {
                meshes.remove(old.mesh);
            }
            let layout = &pipeline(&mut self.pipeline, device).1;
            let data = meshes.shared_source(source)?;
            let mesh = meshes.add_shared(device, data);
            let pose = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("deform::pose"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let src_mesh = meshes.get(source)?;
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("deform::bind_group"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: binding::SOURCE, resource: src_mesh.vertex_buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: binding::DEFORM, resource: src.buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: binding::POSE, resource: pose.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: binding::POSED,
                        resource: meshes.get(mesh)?.vertex_buffer.as_entire_binding(),
                    },
                ],
            });
            let vertex_count = src.params.vertex_count;
            self.posed.insert(entity, Posed { source, mesh, pose, bind_group, vertex_count, last: Vec::new(), seen: false });
        }
        let posed = self.posed.get_mut(&entity)?;
        posed.seen = true;
        if posed.last != self.bytes {
            queue.write_buffer(&posed.pose, 0, &self.bytes);
            posed.last.clear();
            posed.last.extend_from_slice(&self.bytes);
            let bounds = src.deformation.posed_bounds(source_bounds, weights, &joints[..joint_count as usize]);
            meshes.set_bounds(posed.mesh, bounds);
            instances.moved_pose(entity, meshes);
            self.pending.push(entity);
            self.writes += 1;
        }
        Some(posed.mesh)
    }

    /// Ends a frame's posing: frees the copies of entities that were not posed (gone, or no
    /// longer deformed), and runs the deform pass over the poses that changed.
    pub(crate) fn finish(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, meshes: &mut MeshCache) {
        self.posed.retain(|_, posed| {
            let keep = std::mem::take(&mut posed.seen);
            if !keep {
                meshes.remove(posed.mesh);
            }
            keep
        });
        if self.pending.is_empty() {
            return;
        }
        let pipeline = &pipeline(&mut self.pipeline, device).0;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("deform") });
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("deform"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            for entity in &self.pending {
                let Some(posed) = self.posed.get(entity) else { continue };
                let (x, y) = super::instances::grid(posed.vertex_count);
                pass.set_bind_group(0, &posed.bind_group, &[]);
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        queue.submit([encoder.finish()]);
        self.pending.clear();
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
                    buffer_entry::<(DeformParams, [f32; 4])>(binding::POSE, compute, read, false),
                    buffer_entry::<Vertex>(binding::POSED, compute, wgpu::BufferBindingType::Storage { read_only: false }, false),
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
