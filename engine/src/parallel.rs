//! The frame's own threads. The systems split their per-entity passes in two (memory bandwidth
//! is what bounds them, and two cores read about twice as fast as one) on a pool of two threads
//! that only they use: rayon's global pool may be busy for seconds with other work (the viewer's
//! reference renderer keeps every core of it busy), and a frame must never wait behind that.

use std::sync::LazyLock;

static FRAME_POOL: LazyLock<Option<rayon::ThreadPool>> = LazyLock::new(|| {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .thread_name(|i| format!("engine-frame-{i}"))
        .build()
        .map_err(|e| log::warn!("no frame threads ({e}); the systems run on one"))
        .ok()
});

/// Runs `a` and `b` on the frame's two threads and returns both results; one after the other on
/// the calling thread where the threads could not be made. Allocates nothing once the pool exists.
pub(crate) fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    match &*FRAME_POOL {
        Some(pool) => pool.join(a, b),
        None => (a(), b()),
    }
}
