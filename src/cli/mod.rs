//! Subcommands of the `hybridmap` binary: argument parsing, progress and printing only.

pub mod demo;
pub mod eval;
pub mod input;
pub mod map;
pub mod planes;
pub mod progress;
pub mod rooms;
pub mod route;
pub mod simulate;
pub mod slam;

/// The command line with negative numbers accepted as the value of every option that takes
/// one: coordinates, offsets and angles are often negative, and clap takes `-1` for a flag
/// by default. A comma-separated list (`--sensor -1,2,1`) takes any value starting with a
/// hyphen, which its parser then checks.
pub fn accepting_negative_numbers(command: clap::Command) -> clap::Command {
    command
        .mut_args(|arg| {
            if !arg.get_action().takes_values() {
                arg
            } else if arg.get_value_delimiter().is_some() {
                arg.allow_hyphen_values(true)
            } else {
                arg.allow_negative_numbers(true)
            }
        })
        .mut_subcommands(accepting_negative_numbers)
}

/// A settings file (TOML whose fields are those of `T`; missing ones keep their defaults),
/// or the defaults when no file is given.
pub fn read_config<T: serde::Serialize + serde::de::DeserializeOwned + Default>(
    path: Option<&std::path::Path>,
) -> anyhow::Result<T> {
    use anyhow::Context;
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    // Parsed alone first, for errors that point into the file.
    toml::from_str::<T>(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    // Then laid over the defaults of the whole configuration, so that a section given in
    // part keeps the other defaults of its parent (a `[slam.graph]` section leaves the rest
    // of `map`'s `[slam]` as it was).
    let given: toml::Table =
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let mut merged = toml::Table::try_from(T::default())
        .context("the default configuration does not serialize")?;
    overlay(&mut merged, given);
    toml::Value::Table(merged)
        .try_into()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// Lays `top` over `base`: tables merge key by key, any other value replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::overlay;

    #[test]
    fn a_partial_section_keeps_the_other_defaults() {
        let mut base: toml::Table =
            toml::from_str("a = 1\n[s]\nx = 1\ny = 2\n[s.t]\nz = 3\n").expect("toml");
        let top: toml::Table = toml::from_str("[s]\ny = 5\n[s.t]\nw = 4\n").expect("toml");
        overlay(&mut base, top);
        let want: toml::Table =
            toml::from_str("a = 1\n[s]\nx = 1\ny = 5\n[s.t]\nz = 3\nw = 4\n").expect("toml");
        assert_eq!(base, want);
    }
}
