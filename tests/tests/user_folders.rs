//! Where the settings file and the environment cache live by default: the platform's config and
//! cache folders (the `dirs` crate), `pbr-lab/` in each; `$PBR_IBL_CACHE` wins for the cache. On
//! Linux that is `$XDG_CONFIG_HOME` / `$XDG_CACHE_HOME` when absolute (the XDG specification says
//! a relative one is to be ignored), else `~/.config` / `~/.cache`.
//!
//! One test in its own binary: it sets process environment variables, which no other thread reads.

use std::path::PathBuf;

use engine::ibl::cache::default_dir;
use engine::settings_file::default_path;

#[allow(unsafe_code, reason = "set_var in a test binary with one test and no other threads")]
fn set(name: &str, value: Option<&std::path::Path>) {
    // SAFETY: this binary runs one test, on one thread, and nothing else reads the environment.
    unsafe {
        match value {
            Some(v) => std::env::set_var(name, v),
            None => std::env::remove_var(name),
        }
    }
}

#[test]
fn config_and_cache_folders_are_the_platforms_and_the_override_wins() {
    let root = tests::scratch_dir("user-folders");
    let override_dir = root.join("own-cache");
    set("PBR_IBL_CACHE", Some(&override_dir));
    assert_eq!(default_dir(), Some(override_dir), "$PBR_IBL_CACHE wins");
    set("PBR_IBL_CACHE", None);

    if cfg!(target_os = "linux") {
        let home = root.join("home");
        set("HOME", Some(&home));
        // Absolute XDG folders are used as they are.
        let (config, cache) = (root.join("xdg-config"), root.join("xdg-cache"));
        set("XDG_CONFIG_HOME", Some(&config));
        set("XDG_CACHE_HOME", Some(&cache));
        assert_eq!(default_path("viewer.conf"), Some(config.join("pbr-lab/viewer.conf")));
        assert_eq!(default_dir(), Some(cache.join("pbr-lab/ibl")));
        // Relative ones are ignored: the home folder's.
        set("XDG_CONFIG_HOME", Some(std::path::Path::new("relative-config")));
        set("XDG_CACHE_HOME", Some(std::path::Path::new("relative-cache")));
        assert_eq!(default_path("viewer.conf"), Some(home.join(".config/pbr-lab/viewer.conf")));
        assert_eq!(default_dir(), Some(home.join(".cache/pbr-lab/ibl")));
        // And unset.
        set("XDG_CONFIG_HOME", None);
        set("XDG_CACHE_HOME", None);
        assert_eq!(default_path("viewer.conf"), Some(home.join(".config/pbr-lab/viewer.conf")));
        assert_eq!(default_dir(), Some(home.join(".cache/pbr-lab/ibl")));
    } else {
        // Elsewhere the folders come from the system (Known Folders, ~/Library): absolute, and
        // this program's own.
        let path: PathBuf = default_path("viewer.conf").expect("a config folder");
        assert!(path.is_absolute() && path.ends_with("pbr-lab/viewer.conf"), "{}", path.display());
        let cache = default_dir().expect("a cache folder");
        assert!(cache.is_absolute() && cache.ends_with("pbr-lab/ibl"), "{}", cache.display());
    }
}
