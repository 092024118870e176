//! Environments on their way into the viewer: read and decoded on a worker thread, then baked
//! one GPU step per frame so the window keeps drawing.

use std::sync::mpsc;

use engine::ibl::{IblJob, LoadedSource};
use engine::{EnvironmentSource, IblSettings, IblTimings};

use super::Viewer;

/// An environment on its way in: read and decoded on a worker thread, then baked one GPU step
/// per frame so the window keeps drawing (and shows the progress).
pub(super) enum EnvironmentLoad {
    Reading { source: EnvironmentSource, receiver: mpsc::Receiver<engine::Result<LoadedSource>> },
    Baking { source: EnvironmentSource, key: u64, job: Box<IblJob> },
}

impl EnvironmentLoad {
    pub(super) fn source(&self) -> &EnvironmentSource {
        match self {
            Self::Reading { source, .. } | Self::Baking { source, .. } => source,
        }
    }
}

impl Viewer {
    /// Starts reading `source` on a worker thread; the current environment stays until it is ready.
    pub(super) fn loading_environment(mut self, source: EnvironmentSource) -> Self {
        self.load_environment(source);
        self
    }

    pub(super) fn load_environment(&mut self, source: EnvironmentSource) {
        let (sender, receiver) = mpsc::channel();
        let cache = self.cache_dir.clone();
        let read_source = source.clone();
        std::thread::spawn(move || {
            let read = engine::ibl::read_source(
                &read_source,
                &IblSettings::default(),
                cache.as_deref(),
                &mut IblTimings::default(),
            );
            let _ = sender.send(read);
        });
        self.environment = Some(EnvironmentLoad::Reading { source, receiver });
    }

    /// Advances an environment load by one step (at most one GPU submission).
    pub(super) fn poll_environment(&mut self) {
        let Some(load) = self.environment.take() else { return };
        let settings = IblSettings::default();
        let result = match load {
            EnvironmentLoad::Reading { source, receiver } => match receiver.try_recv() {
                Err(mpsc::TryRecvError::Empty) => {
                    self.environment = Some(EnvironmentLoad::Reading { source, receiver });
                    return;
                }
                Err(mpsc::TryRecvError::Disconnected) => Err(anyhow::anyhow!("the environment reader stopped")),
                Ok(Err(e)) => Err(e.into()),
                Ok(Ok(LoadedSource::Cached(baked))) => self
                    .renderer
                    .environment_from(LoadedSource::Cached(baked), &settings, None, &mut IblTimings::default())
                    .map(|maps| {
                        self.renderer.set_environment(maps);
                        self.environment_name = source.describe();
                        self.environment_source = source.clone();
                        self.status = Some(format!("environment {} (from the cache)", self.environment_name));
                    })
                    .map_err(Into::into),
                Ok(Ok(LoadedSource::Bake(prepared))) => {
                    let key = prepared.key;
                    self.renderer.begin_environment(prepared, settings).map_err(Into::into).map(|job| {
                        self.environment = Some(EnvironmentLoad::Baking { source, key, job: Box::new(job) });
                    })
                }
            },
            EnvironmentLoad::Baking { source, key, mut job } => match self.renderer.step_environment(&mut job) {
                Ok(false) => {
                    self.environment = Some(EnvironmentLoad::Baking { source, key, job });
                    return;
                }
                Ok(true) => {
                    let seconds = job.elapsed();
                    self.renderer.finish_environment(*job).map_err(Into::into).map(|maps| {
                        // Set first: that gives the maps the CPU copy the cache then stores.
                        self.renderer.set_environment(maps);
                        if let Some(dir) = &self.cache_dir {
                            let maps = self.renderer.environment().clone();
                            self.renderer.cache_environment(&maps, key, dir);
                        }
                        self.environment_name = source.describe();
                        self.environment_source = source.clone();
                        self.status = Some(format!("environment {} (baked in {seconds:.2} s)", self.environment_name));
                    })
                }
                Err(e) => Err(e.into()),
            },
        };
        if let Err(e) = result {
            self.report(&e);
        }
    }
}
