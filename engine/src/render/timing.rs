//! GPU time per pass, from timestamp queries written at the start and end of each frame pass
//! (where the adapter has `TIMESTAMP_QUERY`; Mesa's lavapipe and llvmpipe do). Off until
//! [`crate::Renderer::enable_gpu_timing`]; reading a frame's times waits for that frame.

use crate::error::Result;
use crate::gpu::Gpu;

/// The passes timed, in frame order.
pub const TIMED_PASSES: [&str; 3] = ["instances", "scene", "tonemap"];

/// What each pass of one frame took on the GPU, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimings {
    /// The gather of the visible instances' matrices (an empty pass on frames whose draws did
    /// not change). On lavapipe (Mesa 22.3) the pass's closing timestamp does not wait for its
    /// dispatch, whose time shows in the scene pass's instead.
    pub instances_ms: f64,
    /// The scene pass: clears, opaque geometry, blended geometry (and the MSAA resolve where the
    /// tonemap pass cannot do it, [`crate::render::targets::resolve_in_tonemap`]).
    pub scene_ms: f64,
    /// The tonemap pass: the MSAA resolve, the background (sky, colour or none), exposure and
    /// the tone curve into the output.
    pub tonemap_ms: f64,
    /// From the instance pass's start to the tonemap pass's end.
    pub total_ms: f64,
}

#[derive(Debug)]
pub(crate) struct GpuTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Nanoseconds per timestamp tick.
    period: f64,
    /// A frame's timestamps were resolved into `readback` and not read yet.
    pending: bool,
}

const QUERIES: u32 = 2 * TIMED_PASSES.len() as u32;
const BYTES: u64 = QUERIES as u64 * 8;

impl GpuTimer {
    /// A timer, or `None` when the device lacks timestamp queries.
    pub fn new(gpu: &Gpu) -> Option<Self> {
        if !gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let device = &gpu.device;
        let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("timing::queries"),
            ty: wgpu::QueryType::Timestamp,
            count: QUERIES,
        });
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        let resolve = buffer("timing::resolve", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC);
        let readback = buffer("timing::readback", wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
        Some(Self { queries, resolve, readback, period: gpu.queue.get_timestamp_period() as f64, pending: false })
    }

    /// The timestamp writes of pass `index` of [`TIMED_PASSES`].
    pub fn writes(&self, index: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * index),
            end_of_pass_write_index: Some(2 * index + 1),
        }
    }

    /// The timestamp writes of compute pass `index` of [`TIMED_PASSES`].
    pub fn compute_writes(&self, index: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * index),
            end_of_pass_write_index: Some(2 * index + 1),
        }
    }

    /// Resolves this frame's timestamps for reading (after the timed passes were recorded).
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.queries, 0..QUERIES, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, BYTES);
        self.pending = true;
    }

    /// The last resolved frame's times (waiting for it), or `None` when none is pending.
    pub fn read(&mut self, gpu: &Gpu) -> Result<Option<PassTimings>> {
        if !std::mem::take(&mut self.pending) {
            return Ok(None);
        }
        let slice = self.readback.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = sender.send(r);
        });
        gpu.wait_idle()?;
        receiver
            .recv()
            .map_err(|_| gpu.error("reading timestamps", "the map callback never ran".into()))?
            .map_err(|e| gpu.error("reading timestamps", e.to_string()))?;
        let ticks: Result<Vec<u64>> = slice
            .get_mapped_range()
            .map(|view| view.chunks_exact(8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default())).collect())
            .map_err(|e| gpu.error("reading timestamps", e.to_string()));
        self.readback.unmap();
        let ticks = ticks?;
        let ms = |from: usize, to: usize| ticks[to].saturating_sub(ticks[from]) as f64 * self.period / 1e6;
        Ok(Some(PassTimings { instances_ms: ms(0, 1), scene_ms: ms(2, 3), tonemap_ms: ms(4, 5), total_ms: ms(0, 5) }))
    }
}
