//! The drawn-instance gather (`shaders/instances.wgsl`): a compute pass that copies the visible
//! instances' matrices from the instance buffer (one slot per entity) into the drawn buffer, in
//! the order of the frame's draws, which the PBR pass reads as per-instance vertex attributes.
//!
//! Why a copy: the vertex shader used to read `instances[visible[instance_index]]` from storage,
//! and llvmpipe loads a storage value lane by lane, per vertex: 29 loads a vertex, a quarter of
//! the many-cubes scene pass. An instance-rate vertex buffer is fetched once an instance. The
//! copy runs only on frames whose draws were rebuilt (a static scene under a still camera runs
//! none), on the GPU, so the CPU side of a frame stays a dirty-range write of the transforms and
//! the visible-index list.

use super::super::bindings::{buffer_entry, gather};
use super::super::uniforms::{GatherParams, InstanceData};
use crate::gpu::shaders;

/// `GROUP_SIZE` in `shaders/instances.wgsl` (its workgroup size).
pub const GROUP_SIZE: u32 = 64;
/// Most workgroups in one dimension of a dispatch (WebGPU's default limit).
const MAX_GROUPS: u32 = 65_535;

/// The gather's pipeline, its bind group over the table's three buffers, and what to copy.
#[derive(Debug)]
pub(super) struct Gather {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Instances to copy in the next recorded pass (0: the drawn buffer is up to date).
    pending: u32,
}

impl Gather {
    /// The gather over `instances` (the instance buffer), `visible` (the visible-index list) and
    /// `drawn` (the drawn buffer).
    pub fn new(device: &wgpu::Device, instances: &wgpu::Buffer, visible: &wgpu::Buffer, drawn: &wgpu::Buffer) -> Self {
        let compute = wgpu::ShaderStages::COMPUTE;
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("instances::gather_layout"),
            entries: &[
                buffer_entry::<InstanceData>(gather::INSTANCES, compute, read, false),
                buffer_entry::<u32>(gather::VISIBLE, compute, read, false),
                buffer_entry::<InstanceData>(
                    gather::DRAWN,
                    compute,
                    wgpu::BufferBindingType::Storage { read_only: false },
                    false,
                ),
                buffer_entry::<GatherParams>(gather::PARAMS, compute, read, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("instances::gather_pipeline_layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("instances::gather"),
            layout: Some(&pipeline_layout),
            module: &shaders::INSTANCES.create(device),
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances::gather_params"),
            size: std::mem::size_of::<GatherParams>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = bind_group(device, &layout, &params, instances, visible, drawn);
        Self { pipeline, layout, params, bind_group, pending: 0 }
    }

    /// Binds the buffers again after one of them was replaced by a larger one.
    pub fn rebind(
        &mut self,
        device: &wgpu::Device,
        instances: &wgpu::Buffer,
        visible: &wgpu::Buffer,
        drawn: &wgpu::Buffer,
    ) {
        self.bind_group = bind_group(device, &self.layout, &self.params, instances, visible, drawn);
    }

    /// Asks for the first `count` visible instances to be copied by the next recorded pass.
    pub fn request(&mut self, queue: &wgpu::Queue, count: u32) {
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&GatherParams { count, _pad0: 0, _pad1: 0, _pad2: 0 }));
        self.pending = count;
    }

    /// Records the copy if one was requested. With `timestamps` the pass is recorded every frame
    /// (empty when there is nothing to copy), so that its queries always hold this frame's times.
    pub fn record(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let count = std::mem::take(&mut self.pending);
        if count == 0 && timestamps.is_none() {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("instances::gather"),
            timestamp_writes: timestamps,
        });
        if count == 0 {
            return;
        }
        let (x, y) = grid(count);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    params: &wgpu::Buffer,
    instances: &wgpu::Buffer,
    visible: &wgpu::Buffer,
    drawn: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("instances::gather_bind_group"),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: gather::INSTANCES, resource: instances.as_entire_binding() },
            wgpu::BindGroupEntry { binding: gather::VISIBLE, resource: visible.as_entire_binding() },
            wgpu::BindGroupEntry { binding: gather::DRAWN, resource: drawn.as_entire_binding() },
            wgpu::BindGroupEntry { binding: gather::PARAMS, resource: params.as_entire_binding() },
        ],
    })
}

/// The dispatch grid for `count` instances: (x, y) workgroups with x ≤ [`MAX_GROUPS`] and
/// x·y·[`GROUP_SIZE`] ≥ `count` (the shader numbers instance `id.x + id.y · x · GROUP_SIZE`).
pub(crate) fn grid(count: u32) -> (u32, u32) {
    let groups = count.div_ceil(GROUP_SIZE);
    let x = groups.clamp(1, MAX_GROUPS);
    (x, groups.div_ceil(x).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_covers_every_instance_within_the_dispatch_limit() {
        for count in [1, 63, 64, 65, 1000, 100_000, MAX_GROUPS * GROUP_SIZE, MAX_GROUPS * GROUP_SIZE + 1, u32::MAX] {
            let (x, y) = grid(count);
            assert!(x <= MAX_GROUPS && y <= MAX_GROUPS, "{count}: {x}×{y}");
            assert!(u64::from(x) * u64::from(y) * u64::from(GROUP_SIZE) >= u64::from(count), "{count}: {x}×{y}");
            // No more than one row of groups beyond what is needed.
            assert!(u64::from(x) * u64::from(y - 1) * u64::from(GROUP_SIZE) < u64::from(count), "{count}: {x}×{y}");
        }
    }
}
