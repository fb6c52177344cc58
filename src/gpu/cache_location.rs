//! Where the lit layout's `VkPipelineCache` lives ([`CacheLocation`]): a file, a folder, none, or
//! an engine's own cache. Chosen when a device is made (from the environment for illum's own
//! device, by the engine for a lent one) and read by [`super::pipeline_cache::PipelineCache`].

use std::path::PathBuf;

use ash::vk;

/// Where the cache lives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheLocation {
    /// Not persisted: the cache lives only as long as its renderer.
    Off,
    /// This file.
    File(PathBuf),
    /// `pipelines-<pipelineCacheUUID>.bin` in this folder.
    Folder(PathBuf),
    /// An engine's cache ([`ExternalPipelineCache::Host`](super::ExternalPipelineCache::Host)):
    /// used as it is, never saved or destroyed by illum.
    Borrowed(vk::PipelineCache),
}

impl CacheLocation {
    /// `ILLUM_PIPELINE_CACHE` (a file path, or `off`), else the user's cache folder
    /// (`$XDG_CACHE_HOME/illum`, else `$HOME/.cache/illum`), else off.
    pub fn from_env() -> CacheLocation {
        match std::env::var_os("ILLUM_PIPELINE_CACHE") {
            Some(value) if value == "off" => CacheLocation::Off,
            Some(value) if !value.is_empty() => CacheLocation::File(PathBuf::from(value)),
            _ => {
                let xdg = std::env::var_os("XDG_CACHE_HOME")
                    .filter(|v| !v.is_empty())
                    .map(PathBuf::from);
                let home = || {
                    std::env::var_os("HOME")
                        .filter(|v| !v.is_empty())
                        .map(|h| PathBuf::from(h).join(".cache"))
                };
                match xdg.or_else(home) {
                    Some(dir) => CacheLocation::Folder(dir.join("illum")),
                    None => CacheLocation::Off,
                }
            }
        }
    }
}
