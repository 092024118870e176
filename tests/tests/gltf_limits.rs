//! Memory limits of the loader, measured with a counting global allocator (this test binary's
//! only test, so nothing else allocates alongside it): a large `.glb` is held once, not twice.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use engine::assets::gltf::parse_gltf;
use serde_json::json;
use tests::scratch_dir;

/// Counts the bytes allocated now and the most at any time.
struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = CURRENT.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to the system allocator unchanged; only counters are updated.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A `.glb` whose BIN chunk is `bin_bytes` long: one triangle at its start, the rest padding.
fn large_glb(bin_bytes: usize) -> Vec<u8> {
    let mut bin = Vec::with_capacity(bin_bytes);
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        p.iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    bin.resize(bin_bytes, 0);
    let model = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": bin_bytes}],
        "bufferViews": [{"buffer": 0, "byteLength": bin_bytes}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]
    });
    let mut json_bytes = serde_json::to_vec(&model).unwrap();
    json_bytes.resize(json_bytes.len().div_ceil(4) * 4, b' ');
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json_bytes.len() as u32).to_le_bytes());
    out.extend(0x4E4F534Au32.to_le_bytes());
    out.extend(&json_bytes);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E4942u32.to_le_bytes());
    out.extend(&bin);
    out
}

#[test]
fn a_large_glb_is_held_once_while_it_loads() {
    const BIN: usize = 128 << 20;
    let path = scratch_dir("gltf-limits").join("large.glb");
    std::fs::write(&path, large_glb(BIN)).unwrap();
    let size = std::fs::metadata(&path).unwrap().len() as usize;

    let before = CURRENT.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let data = parse_gltf(&path, None).unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    assert_eq!(data.primitives.len(), 1);
    assert_eq!(data.primitives[0].mesh.vertices.len(), 3);
    drop(data);
    let _ = std::fs::remove_file(&path);
    eprintln!("loading a {size}-byte .glb peaked at {peak} bytes ({:.2}x the file)", peak as f64 / size as f64);
    // The file is read once and its BIN chunk kept in place: a copy would make this 2x.
    assert!(peak >= BIN, "the BIN chunk is held while loading ({peak} bytes)");
    assert!(peak < size + size / 8, "a {size}-byte .glb peaked at {peak} bytes: more than one copy");
}
