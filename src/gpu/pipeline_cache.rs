//! A `VkPipelineCache` persisted on disk, so a later run's pipelines are created from the driver's
//! cached compilations.
//!
//! **Where.** [`CacheLocation::from_env`]: `ILLUM_PIPELINE_CACHE` names the file, or `off` disables
//! persistence; otherwise `$XDG_CACHE_HOME/illum/pipelines-<pipelineCacheUUID>.bin`, or
//! `~/.cache/illum/...` without `XDG_CACHE_HOME`. The UUID in the name keeps drivers from overwriting
//! each other's files.
//!
//! **Loading never fails a render.** A missing, unreadable, truncated or foreign file (header version,
//! vendorID, deviceID or pipelineCacheUUID other than this device's) is dropped and the cache starts
//! empty; why is kept in [`CacheOrigin`] as a note. The driver validates the rest of the data itself.
//!
//! **Saving** writes the cache's data to a temporary file beside the target and renames it over the
//! target, so concurrent runs never see a half-written file (the last one to finish wins). It happens on
//! [`PipelineCache::save`] and on drop (where a failure is only a note: the render already succeeded),
//! and is skipped when the data is what was loaded.
//!
//! **What it did.** Every pipeline illum creates goes through `PipelineCache::create_graphics` or
//! `PipelineCache::create_compute`, which ask the driver for creation feedback (core in Vulkan
//! 1.3) and count, in [`CreationStats`], the pipelines created, those the driver reported on, and
//! those it found in the cache (`APPLICATION_PIPELINE_CACHE_HIT`). A driver whose
//! [`PipelineCache::data`] is the 32-byte header alone keeps nothing in the cache (Mesa 22.3's
//! lavapipe), so a reloaded file cannot make a hit there.
//!
//! **Lifetime and synchronisation.** Owned by the lit pass's layout and dropped (saved, then destroyed)
//! with it. The GPU never uses the cache, only pipeline creation does, and the driver synchronises
//! access to it internally (it is not created `EXTERNALLY_SYNCHRONIZED`); the counters are atomics.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;

pub use super::cache_location::CacheLocation;
use super::device::Device;
use super::handle::Owned;
use super::properties::physical_properties;
use crate::error::vk_err;
use crate::{Error, Result};

/// Size of `VkPipelineCacheHeaderVersionOne`: length, version, vendorID, deviceID, 16-byte UUID.
pub const HEADER_SIZE: usize = 32;

/// What the cache started from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheOrigin {
    /// Persistence is off.
    Off,
    /// The engine's cache, whatever it holds.
    Borrowed,
    /// No file yet at `path`.
    Missing {
        /// The cache file.
        path: PathBuf,
    },
    /// The file was read and its header matches this device.
    Loaded {
        /// The cache file.
        path: PathBuf,
        /// Its size.
        bytes: usize,
    },
    /// The file was dropped; the cache started empty.
    Rejected {
        /// The cache file.
        path: PathBuf,
        /// Why (the debug note).
        reason: String,
    },
}

/// The fields of a pipeline cache header that tie it to a device and driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CacheHeader {
    /// `vendorID`.
    pub vendor_id: u32,
    /// `deviceID`.
    pub device_id: u32,
    /// `pipelineCacheUUID`.
    pub uuid: [u8; vk::UUID_SIZE],
}

impl CacheHeader {
    /// Parses a `VkPipelineCacheHeaderVersionOne` at the start of `data` (little-endian, as the
    /// host writes it), or says why it is not one.
    pub fn parse(data: &[u8]) -> std::result::Result<CacheHeader, String> {
        if data.len() < HEADER_SIZE {
            return Err(format!(
                "{} bytes: shorter than the {HEADER_SIZE}-byte header",
                data.len()
            ));
        }
        let word = |i: usize| u32::from_le_bytes([data[i], data[i + 1], data[i + 2], data[i + 3]]);
        let (length, version) = (word(0), word(4));
        if (length as usize) < HEADER_SIZE || length as usize > data.len() {
            return Err(format!("header length {length} is not valid"));
        }
        if version != vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32 {
            return Err(format!(
                "header version {version} is not VK_PIPELINE_CACHE_HEADER_VERSION_ONE"
            ));
        }
        let mut uuid = [0; vk::UUID_SIZE];
        uuid.copy_from_slice(&data[16..32]);
        Ok(CacheHeader {
            vendor_id: word(8),
            device_id: word(12),
            uuid,
        })
    }
}

/// What pipeline creation through a [`PipelineCache`] reported, counted since the cache was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CreationStats {
    /// Pipelines created through the cache.
    pub pipelines: u64,
    /// Of those, the ones whose creation feedback the driver marked valid.
    pub with_feedback: u64,
    /// Of those, the ones the driver found in the cache
    /// (`VK_PIPELINE_CREATION_FEEDBACK_APPLICATION_PIPELINE_CACHE_HIT_BIT`).
    pub cache_hits: u64,
    /// The creation times the driver reported, summed, in nanoseconds.
    pub feedback_nanos: u64,
}

#[derive(Debug, Default)]
struct Counters {
    pipelines: AtomicU64,
    with_feedback: AtomicU64,
    cache_hits: AtomicU64,
    feedback_nanos: AtomicU64,
}

impl Counters {
    fn record(&self, feedback: &vk::PipelineCreationFeedback) {
        self.pipelines.fetch_add(1, Ordering::Relaxed);
        if feedback
            .flags
            .contains(vk::PipelineCreationFeedbackFlags::VALID)
        {
            self.with_feedback.fetch_add(1, Ordering::Relaxed);
            self.feedback_nanos
                .fetch_add(feedback.duration, Ordering::Relaxed);
            if feedback
                .flags
                .contains(vk::PipelineCreationFeedbackFlags::APPLICATION_PIPELINE_CACHE_HIT)
            {
                self.cache_hits.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    fn snapshot(&self) -> CreationStats {
        CreationStats {
            pipelines: self.pipelines.load(Ordering::Relaxed),
            with_feedback: self.with_feedback.load(Ordering::Relaxed),
            cache_hits: self.cache_hits.load(Ordering::Relaxed),
            feedback_nanos: self.feedback_nanos.load(Ordering::Relaxed),
        }
    }
}

/// illum's own cache, or an engine's.
enum CacheHandle {
    Owned(Owned<vk::PipelineCache>),
    Borrowed(vk::PipelineCache),
}

/// The pipeline cache, with the file it persists to.
pub struct PipelineCache {
    raw: CacheHandle,
    path: Option<PathBuf>,
    origin: CacheOrigin,
    // The data last read or written, to skip a save that would write the same bytes.
    persisted: Mutex<Vec<u8>>,
    counters: Counters,
    device: Arc<Device>,
}

impl std::fmt::Debug for PipelineCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PipelineCache")
            .field("origin", &self.origin)
            .finish_non_exhaustive()
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads `path` and checks its header against `expected`: the data to seed the cache with, or the
/// origin that says why there is none.
fn load(path: &Path, expected: &CacheHeader) -> (Vec<u8>, CacheOrigin) {
    let reject = |reason: String| {
        (
            Vec::new(),
            CacheOrigin::Rejected {
                path: path.to_path_buf(),
                reason,
            },
        )
    };
    let data = match std::fs::read(path) {
        Ok(data) => data,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let origin = CacheOrigin::Missing {
                path: path.to_path_buf(),
            };
            return (Vec::new(), origin);
        }
        Err(e) => return reject(format!("cannot read it: {e}")),
    };
    match CacheHeader::parse(&data) {
        Ok(header) if header == *expected => {
            let origin = CacheOrigin::Loaded {
                path: path.to_path_buf(),
                bytes: data.len(),
            };
            (data, origin)
        }
        Ok(header) => reject(format!(
            "written for another device or driver (vendor {:#x}, device {:#x}, UUID {}; this is \
             vendor {:#x}, device {:#x}, UUID {})",
            header.vendor_id,
            header.device_id,
            hex(&header.uuid),
            expected.vendor_id,
            expected.device_id,
            hex(&expected.uuid)
        )),
        Err(reason) => reject(reason),
    }
}

/// Writes `data` to `path` through a temporary file in the same folder and a rename, making the
/// folder first.
fn write_atomically(path: &Path, data: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    crate::output::write_bytes_atomically(path, data)
}

impl PipelineCache {
    /// The cache at `location`, seeded from its file when that holds this device's data.
    pub(crate) fn new(device: &Arc<Device>, location: &CacheLocation) -> Result<PipelineCache> {
        let props = physical_properties(device);
        let expected = CacheHeader {
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            uuid: props.pipeline_cache_uuid,
        };
        let path = match location {
            CacheLocation::Borrowed(cache) => {
                return Ok(PipelineCache {
                    raw: CacheHandle::Borrowed(*cache),
                    path: None,
                    origin: CacheOrigin::Borrowed,
                    persisted: Mutex::new(Vec::new()),
                    counters: Counters::default(),
                    device: Arc::clone(device),
                })
            }
            CacheLocation::Off => None,
            CacheLocation::File(path) => Some(path.clone()),
            CacheLocation::Folder(dir) => {
                Some(dir.join(format!("pipelines-{}.bin", hex(&expected.uuid))))
            }
        };
        let (data, origin) = match &path {
            Some(path) => load(path, &expected),
            None => (Vec::new(), CacheOrigin::Off),
        };
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&data);
        // SAFETY: valid create info; the initial data's header was checked against this device,
        // as VkPipelineCacheCreateInfo requires of data the driver did not write in this process.
        let raw = unsafe { device.raw.create_pipeline_cache(&info, None) }
            .map_err(vk_err("vkCreatePipelineCache"))?;
        let raw = Owned::new(device, raw, "lit pipeline cache", destroy_pipeline_cache);
        Ok(PipelineCache {
            raw: CacheHandle::Owned(raw),
            path,
            origin,
            persisted: Mutex::new(data),
            counters: Counters::default(),
            device: Arc::clone(device),
        })
    }

    pub(crate) fn raw(&self) -> vk::PipelineCache {
        match &self.raw {
            CacheHandle::Owned(owned) => owned.raw(),
            CacheHandle::Borrowed(cache) => *cache,
        }
    }

    /// What the cache started from.
    pub fn origin(&self) -> &CacheOrigin {
        &self.origin
    }

    /// What pipeline creation through this cache reported so far.
    pub fn stats(&self) -> CreationStats {
        self.counters.snapshot()
    }

    /// The driver's data for the cache now (`vkGetPipelineCacheData`): what [`PipelineCache::save`]
    /// writes. [`HEADER_SIZE`] bytes of header, then whatever the driver keeps.
    pub fn data(&self) -> Result<Vec<u8>> {
        // SAFETY: the cache is live and internally synchronised.
        unsafe { self.device.raw.get_pipeline_cache_data(self.raw()) }
            .map_err(vk_err("vkGetPipelineCacheData"))
    }

    /// Creates one graphics pipeline through the cache, counting its creation feedback.
    ///
    /// # Safety
    /// `info` is a valid create info for this cache's device, and every object it names is live.
    pub(crate) unsafe fn create_graphics(
        &self,
        info: vk::GraphicsPipelineCreateInfo<'_>,
    ) -> Result<vk::Pipeline> {
        // SAFETY: the caller's contract.
        unsafe { self.create(PipelineInfo::Graphics(info)) }
    }

    /// Creates one compute pipeline through the cache, counting its creation feedback.
    ///
    /// # Safety
    /// As [`PipelineCache::create_graphics`].
    pub(crate) unsafe fn create_compute(
        &self,
        info: vk::ComputePipelineCreateInfo<'_>,
    ) -> Result<vk::Pipeline> {
        // SAFETY: the caller's contract.
        unsafe { self.create(PipelineInfo::Compute(info)) }
    }

    /// # Safety
    /// As [`PipelineCache::create_graphics`].
    unsafe fn create(&self, info: PipelineInfo<'_>) -> Result<vk::Pipeline> {
        let mut feedback = vk::PipelineCreationFeedback::default();
        let mut request = vk::PipelineCreationFeedbackCreateInfo::default()
            .pipeline_creation_feedback(&mut feedback);
        let raw = &self.device.raw;
        // SAFETY: the caller's contract; the feedback structs are locals that outlive the call.
        let (call, created) = unsafe {
            match info {
                PipelineInfo::Graphics(info) => (
                    "vkCreateGraphicsPipelines",
                    raw.create_graphics_pipelines(
                        self.raw(),
                        &[info.push_next(&mut request)],
                        None,
                    ),
                ),
                PipelineInfo::Compute(info) => (
                    "vkCreateComputePipelines",
                    raw.create_compute_pipelines(self.raw(), &[info.push_next(&mut request)], None),
                ),
            }
        };
        let pipelines = created.map_err(|(_, result)| Error::Vulkan { call, result })?;
        self.counters.record(&feedback);
        pipelines
            .first()
            .copied()
            .ok_or(Error::Internal("pipeline creation returned no pipeline"))
    }

    /// The file it persists to, unless persistence is off.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Writes the cache to its file now (nothing when persistence is off or nothing changed).
    pub fn save(&self) -> Result<()> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let data = self.data()?;
        let mut persisted = self
            .persisted
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if *persisted == data {
            return Ok(());
        }
        write_atomically(path, &data)?;
        *persisted = data;
        Ok(())
    }
}

impl Drop for PipelineCache {
    fn drop(&mut self) {
        // The render is done; a cache that cannot be written only costs the next run its head start.
        let _ = self.save();
    }
}

/// # Safety
/// `cache` must come from `device`, with no pipeline creation using it in flight.
unsafe fn destroy_pipeline_cache(device: &ash::Device, cache: vk::PipelineCache) {
    // SAFETY: forwarded from the caller's contract.
    unsafe { device.destroy_pipeline_cache(cache, None) }
}

/// What [`PipelineCache::create`] creates.
enum PipelineInfo<'a> {
    Graphics(vk::GraphicsPipelineCreateInfo<'a>),
    Compute(vk::ComputePipelineCreateInfo<'a>),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(vendor: u32, device: u32, uuid: u8) -> Vec<u8> {
        let mut data = Vec::new();
        data.extend_from_slice(&32u32.to_le_bytes());
        data.extend_from_slice(&1u32.to_le_bytes());
        data.extend_from_slice(&vendor.to_le_bytes());
        data.extend_from_slice(&device.to_le_bytes());
        data.extend_from_slice(&[uuid; 16]);
        data
    }

    #[test]
    fn headers_parse_and_bad_ones_say_why() {
        let parsed = CacheHeader::parse(&header(0x10de, 7, 3)).expect("valid header");
        assert_eq!(
            (parsed.vendor_id, parsed.device_id, parsed.uuid),
            (0x10de, 7, [3; 16])
        );
        let short = CacheHeader::parse(&[0; 12]).unwrap_err();
        assert!(short.contains("shorter than the 32-byte header"), "{short}");
        let mut wrong_version = header(1, 2, 3);
        wrong_version[4] = 9;
        let err = CacheHeader::parse(&wrong_version).unwrap_err();
        assert!(err.contains("header version 9"), "{err}");
        let mut wrong_length = header(1, 2, 3);
        wrong_length[0] = 200;
        let err = CacheHeader::parse(&wrong_length).unwrap_err();
        assert!(err.contains("header length 200"), "{err}");
    }

    #[test]
    fn foreign_corrupt_and_missing_files_are_dropped_with_a_note() {
        let dir = tempfile::tempdir().expect("temp dir");
        let expected = CacheHeader::parse(&header(1, 2, 3)).expect("valid header");
        let path = dir.path().join("cache.bin");

        let (data, origin) = load(&path, &expected);
        assert!(data.is_empty());
        assert_eq!(origin, CacheOrigin::Missing { path: path.clone() });

        std::fs::write(&path, header(1, 2, 4)).expect("write");
        let (data, origin) = load(&path, &expected);
        assert!(data.is_empty());
        assert!(
            matches!(&origin, CacheOrigin::Rejected { reason, .. } if reason.contains("another device")),
            "{origin:?}"
        );

        std::fs::write(&path, b"not a cache").expect("write");
        let (data, origin) = load(&path, &expected);
        assert!(data.is_empty());
        assert!(matches!(origin, CacheOrigin::Rejected { .. }), "{origin:?}");

        let mut good = header(1, 2, 3);
        good.extend_from_slice(b"driver data");
        std::fs::write(&path, &good).expect("write");
        let (data, origin) = load(&path, &expected);
        assert_eq!(data, good);
        assert_eq!(
            origin,
            CacheOrigin::Loaded {
                path,
                bytes: good.len()
            }
        );
    }

    #[test]
    fn saves_replace_the_file_whole() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("nested").join("cache.bin");
        write_atomically(&path, b"first").expect("save");
        write_atomically(&path, b"second, longer").expect("save");
        assert_eq!(std::fs::read(&path).expect("read"), b"second, longer");
        // Only the target is left: the temporary file was renamed over it.
        let entries = std::fs::read_dir(path.parent().expect("parent"))
            .expect("list")
            .count();
        assert_eq!(entries, 1);
    }
}
