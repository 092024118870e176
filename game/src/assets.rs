//! The CC0 assets the repository ships for the first run (`assets/ATTRIBUTION.md`): the viewer
//! opens on FlightHelmet under a Poly Haven panorama when the command line names no figure and no
//! environment (a saved environment still wins over the shipped one; `--model`, `--env` win over
//! both). `game render` and the other commands keep their own defaults (the sphere, the sky).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use engine::{EnvironmentSource, FigureSource};

use crate::cli::SceneArgs;

/// The shipped model the viewer opens on, relative to `assets/`.
pub const FIRST_MODEL: &str = "models/FlightHelmet/FlightHelmet.gltf";
/// The shipped panorama it is lit by, relative to `assets/`.
pub const FIRST_ENVIRONMENT: &str = "env/spiaggia_di_mondello_1k.hdr";

/// The repository's `assets/` folder (where this binary was built from), without `..` where it
/// exists (the panel shows the path).
pub fn folder() -> PathBuf {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("assets");
    std::fs::canonicalize(&folder).unwrap_or(folder)
}

/// `relative` in the shipped assets, if it is there (a binary moved away from its checkout
/// finds none, and keeps the built-in defaults).
pub fn shipped(relative: &str) -> Option<PathBuf> {
    let path = folder().join(relative);
    path.is_file().then_some(path)
}

/// The viewer's first-run scene: the shipped helmet (after the sphere and the grid in the figure
/// list, and shown first) unless `--model` was `given`, under the shipped panorama unless `--env`
/// was. Where an asset is missing, the option keeps its built-in default, with a warning.
pub fn first_run(scene: &mut SceneArgs, given: &HashSet<String>) {
    if !given.contains("models") {
        match shipped(FIRST_MODEL) {
            Some(path) => scene.models = vec![FigureSource::File(path)],
            None => log::warn!("{} is missing: the viewer opens on the sphere", folder().join(FIRST_MODEL).display()),
        }
    }
    if !given.contains("env") {
        match shipped(FIRST_ENVIRONMENT) {
            Some(path) => scene.env = EnvironmentSource::Panorama(path),
            None => log::warn!(
                "{} is missing: the viewer opens under the procedural sky",
                folder().join(FIRST_ENVIRONMENT).display()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use clap::Parser as _;
    use engine::{EnvironmentSource, FigureSource};

    use super::*;
    use crate::cli::Cli;

    #[test]
    fn the_viewers_default_list_opens_on_the_shipped_helmet_under_the_shipped_panorama() {
        let helmet = shipped(FIRST_MODEL).expect("assets/ ships FlightHelmet");
        let panorama = shipped(FIRST_ENVIRONMENT).expect("assets/ ships the panorama");
        let mut scene = Cli::try_parse_from(["game"]).unwrap().scene;
        first_run(&mut scene, &HashSet::new());
        let (list, first) = crate::scene::figure_list(&scene, true);
        assert_eq!(
            list,
            vec![
                FigureSource::Sphere,
                FigureSource::Grid,
                FigureSource::ClearcoatGrid,
                FigureSource::SpecularGrid,
                FigureSource::AnisotropyGrid,
                FigureSource::IridescenceGrid,
                FigureSource::SheenGrid,
                FigureSource::TransmissionGrid,
                FigureSource::DiffuseTransmissionGrid,
                FigureSource::Glass,
                FigureSource::Tentacle,
                FigureSource::File(helmet.clone())
            ]
        );
        assert_eq!(first, 11, "the helmet is shown first");
        assert_eq!(scene.env, EnvironmentSource::Panorama(panorama.clone()));
        // What ships is a whole model and a readable panorama, not a stub.
        let model = engine::assets::gltf::parse_gltf(&helmet, None).expect("the shipped helmet parses");
        assert_eq!(model.primitives.len(), 6, "FlightHelmet's six meshes");
        let bytes = engine::assets::environment::read_file(&panorama).unwrap();
        let sky = engine::assets::environment::decode_hdr_image(&panorama, &bytes).expect("the shipped panorama reads");
        assert_eq!((sky.width, sky.height), (1024, 512));
        // `game render` keeps the sphere and the sky.
        let render = Cli::try_parse_from(["game", "render", "--out", "x.png"]).unwrap().scene;
        assert_eq!(render.models, vec![FigureSource::Sphere]);
        assert!(matches!(render.env, EnvironmentSource::Sky(_)));
    }

    #[test]
    fn a_model_or_environment_given_wins_over_the_shipped_ones() {
        let mut scene = Cli::try_parse_from(["game", "--model", "grid", "--env", "white"]).unwrap().scene;
        first_run(&mut scene, &HashSet::from(["models".to_string(), "env".to_string()]));
        assert_eq!(scene.models, vec![FigureSource::Grid]);
        assert_eq!(scene.env, EnvironmentSource::Uniform([1.0; 3]));
    }
}
