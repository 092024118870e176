//! Copies a texture back to the CPU (tests, headless output).

use crate::error::Result;
use crate::gpu::Gpu;

/// Reads mip 0 of a 2D texture with `bytes_per_pixel` bytes per texel, tightly packed row by row.
pub fn read_texture(gpu: &Gpu, texture: &wgpu::Texture, bytes_per_pixel: u32) -> Result<Vec<u8>> {
    read_texture_mip(gpu, texture, 0, bytes_per_pixel)
}

/// Reads every array layer of mip `mip` (layer after layer, rows tightly packed).
pub fn read_texture_mip(gpu: &Gpu, texture: &wgpu::Texture, mip: u32, bytes_per_pixel: u32) -> Result<Vec<u8>> {
    let width = (texture.width() >> mip).max(1);
    let height = (texture.height() >> mip).max(1);
    let layers = texture.depth_or_array_layers();
    let unpadded = width * bytes_per_pixel;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback::buffer"),
        size: padded as u64 * height as u64 * layers as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    gpu.scoped("copying a texture to the CPU", || {
        let mut encoder =
            gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback::encoder") });
        // One copy per layer: GL backends copy only the first layer of a multi-layer copy.
        for layer in 0..layers {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    mip_level: mip,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                    ..texture.as_image_copy()
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: layer as u64 * padded as u64 * height as u64,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(height),
                    },
                },
                wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            );
        }
        gpu.queue.submit([encoder.finish()]);
    })?;
    let data = map_buffer(gpu, &buffer)?;
    let mut out = Vec::with_capacity((unpadded * height * layers) as usize);
    for row in data.chunks_exact(padded as usize) {
        out.extend_from_slice(&row[..unpadded as usize]);
    }
    Ok(out)
}

/// Waits for the GPU and returns the contents of a `MAP_READ` buffer.
pub fn map_buffer(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
    let (sender, receiver) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = sender.send(r);
    });
    gpu.wait_idle()?;
    let mapped = receiver.recv().map_err(|e| gpu.error("reading back a texture", e.to_string()))?;
    mapped.map_err(|e| gpu.error("mapping a readback buffer", e.to_string()))?;
    let data =
        buffer.slice(..).get_mapped_range().map_err(|e| gpu.error("mapping a readback buffer", e.to_string()))?;
    let out = data.to_vec();
    drop(data);
    buffer.unmap();
    Ok(out)
}
