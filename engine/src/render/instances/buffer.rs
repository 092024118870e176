//! The instance table's buffers: each grows to the next power of two of what it must hold.

/// A buffer of `element`-byte elements that grows to the next power of two.
#[derive(Debug)]
pub(super) struct GrowingBuffer {
    pub(super) buffer: wgpu::Buffer,
    /// Capacity in elements.
    capacity: u64,
    label: &'static str,
    element: u64,
    usage: wgpu::BufferUsages,
}

impl GrowingBuffer {
    pub(super) fn new(
        device: &wgpu::Device,
        label: &'static str,
        element: u64,
        capacity: u64,
        usage: wgpu::BufferUsages,
    ) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: capacity * element,
            usage,
            mapped_at_creation: false,
        });
        Self { buffer, capacity, label, element, usage }
    }

    /// Makes room for `count` elements; true when the buffer was replaced (its contents lost).
    pub(super) fn reserve(&mut self, device: &wgpu::Device, count: u64) -> bool {
        if count <= self.capacity {
            return false;
        }
        *self = Self::new(device, self.label, self.element, count.next_power_of_two(), self.usage);
        true
    }
}
