//! Every map under a directory, loaded once at start-up and looked up by id and version.

use super::filters::{is_mask_file, keepout_beside, load_map_in_dir, speed_beside};
use super::{LoadOptions, MapError, MapHandle};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The default registry directory, relative to the working directory.
pub const DEFAULT_MAP_DIR: &str = "maps";

/// Maps keyed by id (the file stem). Loading is strict: the first bad file fails the whole
/// registry with an error naming it, so a deployment never starts with a map silently missing.
#[derive(Debug, Clone, Default)]
pub struct MapRegistry {
    maps: BTreeMap<String, (PathBuf, MapHandle)>,
    unpaired: Vec<PathBuf>,
}

impl MapRegistry {
    /// Loads every `.yaml`, `.yml` and `.map` file directly inside `dir` (images are
    /// loaded through their YAML; other files are ignored), each with its masks
    /// `<stem>.keepout.yaml` and `<stem>.speed.yaml` applied when there are any (a mask is
    /// not a map of its own). Two files with one stem are an error.
    pub fn load_dir(dir: impl AsRef<Path>, options: &LoadOptions) -> Result<Self, MapError> {
        let dir = dir.as_ref();
        let entries = std::fs::read_dir(dir).map_err(|e| MapError::io(dir, &e))?;
        let (mut paths, mut images) = (Vec::new(), Vec::new());
        for entry in entries {
            let path = entry.map_err(|e| MapError::io(dir, &e))?.path();
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            if is_mask_file(&path) {
                continue;
            }
            if matches!(ext.as_deref(), Some("yaml" | "yml" | "map")) && path.is_file() {
                paths.push(path);
            } else if matches!(ext.as_deref(), Some("pgm" | "png" | "bmp")) && path.is_file() {
                images.push(path);
            }
        }
        paths.sort();
        images.sort();
        let mut registry = Self::default();
        for path in paths {
            let id = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_string();
            if let Some((first, _)) = registry.maps.get(&id) {
                return Err(MapError::DuplicateId {
                    id,
                    first: first.display().to_string(),
                    second: path.display().to_string(),
                });
            }
            let handle = MapHandle::new(load_map_in_dir(&path, options)?);
            registry.maps.insert(id, (path, handle));
        }
        // An image no YAML names carries no resolution or origin: report it rather than guess.
        let yaml_texts: Vec<String> = registry
            .maps
            .values()
            .flat_map(|(p, _)| [p.clone(), keepout_beside(p), speed_beside(p)])
            .filter(|p| p.extension().is_some_and(|e| e != "map"))
            .filter_map(|p| std::fs::read_to_string(p).ok())
            .collect();
        registry.unpaired = images
            .into_iter()
            .filter(|image| {
                let name = image
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or_default();
                !yaml_texts.iter().any(|t| t.contains(name))
            })
            .collect();
        Ok(registry)
    }

    /// The map with this id.
    pub fn get(&self, id: &str) -> Option<&MapHandle> {
        self.maps.get(id).map(|(_, h)| h)
    }

    /// The map with this id, only if its version matches.
    pub fn get_version(&self, id: &str, version: u64) -> Option<&MapHandle> {
        self.get(id).filter(|h| h.version() == version)
    }

    /// Images (`.pgm`, `.png`, `.bmp`) in the directory that no map file names (they carry no resolution or
    /// origin, so they are not served), in name order.
    pub fn unpaired_images(&self) -> &[PathBuf] {
        &self.unpaired
    }

    /// Ids in sorted order.
    pub fn ids(&self) -> impl Iterator<Item = &str> {
        self.maps.keys().map(String::as_str)
    }

    /// (id, file, map) in id order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Path, &MapHandle)> {
        self.maps
            .iter()
            .map(|(id, (p, h))| (id.as_str(), p.as_path(), h))
    }

    /// Number of maps.
    pub fn len(&self) -> usize {
        self.maps.len()
    }

    /// True when no maps were found.
    pub fn is_empty(&self) -> bool {
        self.maps.is_empty()
    }
}
