//! Subcommands of the `hybridmap` binary: argument parsing, progress and printing only.

pub mod demo;
pub mod eval;
pub mod map;
pub mod planes;
pub mod progress;
pub mod rooms;
pub mod simulate;
pub mod slam;

/// A settings file (TOML whose fields are those of `T`; missing ones keep their defaults),
/// or the defaults when no file is given.
pub fn read_config<T: serde::de::DeserializeOwned + Default>(
    path: Option<&std::path::Path>,
) -> anyhow::Result<T> {
    use anyhow::Context;
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
        }
        None => Ok(T::default()),
    }
}
