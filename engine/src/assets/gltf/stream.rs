//! The whole read on a worker thread: [`GltfStream`] hands over the scene, then each decoded
//! image, then the end, so that the caller (the renderer's thread) can upload each image while
//! the rest still decode.

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use super::{GltfError, GltfEvent, ParseTimings, read_gltf};

/// What a [`GltfStream`] hands over, in order: [`GltfEvent`]s (the scene first, then its images
/// in any order), then one `Done` or `Failed`.
#[derive(Debug)]
pub enum StreamEvent {
    /// An event of the read, as [`read_gltf`] hands it over.
    Read(GltfEvent),
    /// The read finished; its timings.
    Done(ParseTimings),
    /// The read stopped with this error (also when the worker panicked or could not start).
    Failed(GltfError),
}

/// [`read_gltf`] running on a worker thread. Dropping the stream stops the read at its next
/// image.
#[derive(Debug)]
pub struct GltfStream {
    path: PathBuf,
    events: mpsc::Receiver<StreamEvent>,
}

impl GltfStream {
    /// Starts reading `path` (its default scene, or `scene`) on a worker thread.
    pub fn start(path: &Path, scene: Option<usize>) -> Self {
        let (sender, events) = mpsc::channel();
        let file = path.to_path_buf();
        let spawned = std::thread::Builder::new().name("model-load".into()).spawn({
            let sender = sender.clone();
            move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    // A closed channel means the load was given up: stop reading.
                    read_gltf(&file, scene, &|event| sender.send(StreamEvent::Read(event)).is_ok())
                }));
                let _ = sender.send(match result {
                    Ok(Ok(timings)) => StreamEvent::Done(timings),
                    Ok(Err(e)) => StreamEvent::Failed(e),
                    Err(_) => StreamEvent::Failed(GltfError::whole_file(&file, "the loader panicked")),
                });
            }
        });
        if let Err(e) = spawned {
            let message = format!("cannot start a loader thread: {e}");
            let _ = sender.send(StreamEvent::Failed(GltfError::whole_file(path, message)));
        }
        Self { path: path.to_path_buf(), events }
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The next event if one has arrived (`None` while the worker is busy).
    pub fn try_next(&self) -> Option<StreamEvent> {
        match self.events.try_recv() {
            Ok(event) => Some(event),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(self.stopped()),
        }
    }

    /// The next event, waiting for it.
    pub fn next(&self) -> StreamEvent {
        self.events.recv().unwrap_or_else(|_| self.stopped())
    }

    /// The worker ended without saying how (it cannot, but a read must still end).
    fn stopped(&self) -> StreamEvent {
        StreamEvent::Failed(GltfError::whole_file(&self.path, "the loader stopped early"))
    }
}
