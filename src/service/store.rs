//! Durable puts and shared directories.
//!
//! `Maps.Put` and `Vehicles.Put` write their entry into the served directory before they
//! answer, in the formats the server loads (`<id>.yaml` + `<id>.pgm`, `<id>.toml`): each file
//! goes to a temporary name, is flushed to disk (`fsync`) and renamed over the old one, so a
//! reader sees the old file or the new one, never a part. A poller looks at the directories
//! every [`super::ServiceConfig::reload_interval_ms`] and loads what changed there, so replicas
//! serving one shared directory converge, and a restart serves what was put.
//!
//! A file's signature is its name, length and modification time; an entry is reloaded when
//! the signatures of the files with its stem (and, for a map, of its masks
//! `<id>.keepout.*` and `<id>.speed.*`) change; a map is dropped when its files are gone
//! (a vehicle stays until a restart: plans may name it).

use super::state::ServiceState;
use crate::map::filters::{encode_speed_mask, load_map_in_dir, MASK_STEM_TAILS, SPEED_SUFFIX};
use crate::map::ros::{encode_ros, ImageFormat};
use crate::map::{LoadOptions, MapHandle, OccupancyGrid};
use crate::model::VehicleProfile;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

/// Name, length and modification time of each file with one stem, in name order.
pub(crate) type Signature = Vec<(String, u64, Option<SystemTime>)>;

/// The signatures of the entries that came from, or were written to, the directories.
#[derive(Debug, Default)]
pub(crate) struct DiskIndex {
    maps: Mutex<HashMap<String, Signature>>,
    vehicles: Mutex<HashMap<String, Signature>>,
}

/// Map files by stem: `.yaml`, `.yml` and `.map` name a map (a PGM is read through its YAML).
const MAP_EXTENSIONS: [&str; 3] = ["yaml", "yml", "map"];

impl DiskIndex {
    /// Records the current signature of map `id` in `dir`.
    pub(crate) fn note_map(&self, dir: &Path, id: &str) {
        let sig = signature(dir, id);
        lock(&self.maps).insert(id.to_string(), sig);
    }

    /// Records the current signature of vehicle `id` in `dir`.
    pub(crate) fn note_vehicle(&self, dir: &Path, id: &str) {
        let sig = signature(dir, id);
        lock(&self.vehicles).insert(id.to_string(), sig);
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The files of one stem in a directory.
#[derive(Debug, Default)]
struct Stem {
    /// Their signature.
    signature: Signature,
    /// Each file's path, by lowercase extension.
    paths: Vec<(String, PathBuf)>,
}

impl Stem {
    /// The first of its files with one of `extensions`.
    fn path_with(&self, extensions: &[&str]) -> Option<&PathBuf> {
        self.paths
            .iter()
            .find(|(ext, _)| extensions.contains(&ext.as_str()))
            .map(|(_, p)| p)
    }
}

/// The regular files in `dir` grouped by stem (hidden ones left out), from one listing.
fn listing(dir: &Path) -> BTreeMap<String, Stem> {
    let mut out: BTreeMap<String, Stem> = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let Some(stem) = path
            .file_stem()
            .and_then(|s| s.to_str())
            .map(str::to_string)
        else {
            continue;
        };
        let Ok(meta) = entry.metadata() else {
            continue;
        };
        if stem.starts_with('.') || !meta.is_file() {
            continue;
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let name = entry.file_name().to_string_lossy().into_owned();
        let files = out.entry(stem).or_default();
        files
            .signature
            .push((name, meta.len(), meta.modified().ok()));
        files.paths.push((ext, path));
    }
    for files in out.values_mut() {
        files.signature.sort();
        files.paths.sort();
    }
    out
}

/// The signature of the files in `dir` whose stem is `id`, and of map `id`'s masks
/// (`<id>.keepout.*`, `<id>.speed.*`).
fn signature(dir: &Path, id: &str) -> Signature {
    let mut all = listing(dir);
    map_signature(&mut all, id)
}

/// The signature of stem `id` in a listing, with its masks' files.
fn map_signature(all: &mut BTreeMap<String, Stem>, id: &str) -> Signature {
    let mut sig = all.remove(id).map(|s| s.signature).unwrap_or_default();
    for tail in MASK_STEM_TAILS {
        if let Some(mask) = all.remove(&format!("{id}{tail}")) {
            sig.extend(mask.signature);
        }
    }
    sig
}

/// The temporary name `dir/name` is written under before it is renamed into place.
fn staging_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!(".{name}.tmp-{}", std::process::id()))
}

/// Files written to temporary names and flushed, to be renamed into place together: a
/// failure while writing any of them leaves the directory as it was.
struct Staged<'a> {
    dir: &'a Path,
    /// (temporary path, final name), in the order they are renamed.
    files: Vec<(PathBuf, String)>,
}

impl<'a> Staged<'a> {
    fn new(dir: &'a Path) -> Self {
        Self {
            dir,
            files: Vec::new(),
        }
    }

    /// Writes `data` under a temporary name for `name`, flushed to disk.
    fn add(&mut self, name: &str, data: &[u8]) -> std::io::Result<()> {
        let tmp = staging_path(self.dir, name);
        // Registered first, so a failed write's part is removed too.
        self.files.push((tmp.clone(), name.to_string()));
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(data)?;
        file.sync_all()
    }

    /// Renames every file into place in order, then flushes the directory (which makes the
    /// renames durable).
    fn commit(mut self) -> std::io::Result<()> {
        for (tmp, name) in std::mem::take(&mut self.files) {
            std::fs::rename(&tmp, self.dir.join(&name)).inspect_err(|_| {
                let _ = std::fs::remove_file(&tmp);
            })?;
        }
        if let Ok(d) = std::fs::File::open(self.dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for Staged<'_> {
    /// Removes what was staged and not committed.
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Writes `data` to `dir/name` atomically: a temporary file, flushed, renamed over.
fn write_atomic(dir: &Path, name: &str, data: &[u8]) -> std::io::Result<()> {
    let mut staged = Staged::new(dir);
    staged.add(name, data)?;
    staged.commit()
}

/// Writes map `id` to `dir` as `<id>.pgm` then `<id>.yaml` (the YAML last, so a poller that
/// sees it finds its image), its speed mask as `<id>.speed.pgm` and `<id>.speed.yaml` (before
/// the map) or, without one, removes those; and removes other map files with the same stem.
/// Every file is written and flushed under a temporary name before any is renamed into
/// place, so a failed write (a full disk) leaves the old map and masks as they were.
/// A keepout mask is part of the grid's cells and costs, so an old `<id>.keepout.*` is
/// removed: the directory then loads back exactly what was put.
pub(crate) fn persist_map(dir: &Path, id: &str, grid: &OccupancyGrid) -> std::io::Result<()> {
    let other = |e: crate::map::MapError| std::io::Error::other(e.to_string());
    let speed_image = format!("{id}.speed.pgm");
    let mut staged = Staged::new(dir);
    let speed = encode_speed_mask(grid, &speed_image, ImageFormat::Pgm).map_err(other)?;
    if let Some(files) = &speed {
        staged.add(&speed_image, &files.image)?;
        staged.add(&format!("{id}{SPEED_SUFFIX}"), files.yaml.as_bytes())?;
    }
    let files = encode_ros(grid, &format!("{id}.pgm"), ImageFormat::Pgm).map_err(other)?;
    staged.add(&format!("{id}.pgm"), &files.image)?;
    staged.add(&format!("{id}.yaml"), files.yaml.as_bytes())?;
    staged.commit()?;
    if speed.is_none() {
        for name in [format!("{id}{SPEED_SUFFIX}"), speed_image] {
            let stale = dir.join(name);
            if stale.exists() {
                std::fs::remove_file(stale)?;
            }
        }
    }
    for ext in ["yaml", "yml", "pgm", "png", "bmp"] {
        let stale = dir.join(format!("{id}.keepout.{ext}"));
        if stale.exists() {
            std::fs::remove_file(stale)?;
        }
    }
    for ext in ["yml", "map"] {
        let other = dir.join(format!("{id}.{ext}"));
        if other.exists() {
            std::fs::remove_file(other)?;
        }
    }
    Ok(())
}

/// Writes vehicle `id` to `dir` as `<id>.toml`.
pub(crate) fn persist_vehicle(
    dir: &Path,
    id: &str,
    vehicle: &VehicleProfile,
) -> std::io::Result<()> {
    write_atomic(
        dir,
        &format!("{id}.toml"),
        vehicle.to_toml_string().as_bytes(),
    )
}

/// Loads what changed in the maps and vehicles directories since the last look.
fn rescan(state: &Arc<ServiceState>) {
    let dir = state.config.maps_dir.clone();
    let options = LoadOptions {
        unknown_is_free: state.config.unknown_is_free,
        ..LoadOptions::default()
    };
    let mut all = listing(&dir);
    let ids: Vec<String> = all
        .iter()
        .filter(|(id, s)| {
            !MASK_STEM_TAILS.iter().any(|t| id.ends_with(t))
                && s.path_with(&MAP_EXTENSIONS).is_some()
        })
        .map(|(id, _)| id.clone())
        .collect();
    let mut on_disk: BTreeMap<String, (Signature, PathBuf)> = BTreeMap::new();
    for id in ids {
        let path = all[&id].path_with(&MAP_EXTENSIONS).expect("kept").clone();
        on_disk.insert(id.clone(), (map_signature(&mut all, &id), path));
    }
    for (id, (sig, path)) in &on_disk {
        if lock(&state.disk.maps).get(id) == Some(sig) {
            continue;
        }
        match load_map_in_dir(path, &options) {
            Ok(grid) => match state.put_map(id, MapHandle::new(grid), None) {
                Ok(entry) => {
                    tracing::info!(map = %id, version = %entry.version_hex(), "map reloaded from disk")
                }
                Err(e) => tracing::warn!(map = %id, error = %e, "map on disk not served"),
            },
            // A half-copied file from elsewhere: try again at the next look.
            Err(e) => {
                tracing::warn!(map = %id, error = %e, "map on disk does not load");
                continue;
            }
        }
        lock(&state.disk.maps).insert(id.clone(), sig.clone());
    }
    let gone: Vec<String> = lock(&state.disk.maps)
        .keys()
        .filter(|id| !on_disk.contains_key(*id))
        .cloned()
        .collect();
    for id in gone {
        state.remove_map(&id);
        lock(&state.disk.maps).remove(&id);
        tracing::info!(map = %id, "map removed from disk: no longer served");
    }
    let Some(dir) = state.config.vehicles_dir.clone() else {
        return;
    };
    for (id, stem) in listing(&dir) {
        let Some(path) = stem.path_with(&["toml"]).cloned() else {
            continue;
        };
        let sig = stem.signature;
        if lock(&state.disk.vehicles).get(&id) == Some(&sig) || id == super::DEFAULT_VEHICLE_ID {
            continue;
        }
        match VehicleProfile::from_file(&path)
            .map_err(|e| e.to_string())
            .and_then(|v| state.put_vehicle(&id, v).map_err(|e| e.to_string()))
        {
            Ok(_) => tracing::info!(vehicle = %id, "vehicle reloaded from disk"),
            Err(e) => {
                tracing::warn!(vehicle = %id, error = %e, "vehicle on disk not served");
                continue;
            }
        }
        lock(&state.disk.vehicles).insert(id, sig);
    }
}

/// Looks at the directories every `interval` until `stopped` turns true; the loading runs on
/// the set-up worker, so it waits its turn like any put.
pub(crate) async fn poll(
    state: Arc<ServiceState>,
    interval: Duration,
    mut stopped: tokio::sync::watch::Receiver<bool>,
) {
    loop {
        tokio::select! {
            _ = tokio::time::sleep(interval) => {}
            _ = stopped.wait_for(|s| *s) => return,
        }
        let s = state.clone();
        // A full set-up queue: look again next time.
        let _ = state.setup.run(move || rescan(&s)).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::{Cell, MapLimits, SpeedMask, SpeedUnit};

    fn grid_with_limit(value: u8) -> OccupancyGrid {
        let g = OccupancyGrid::filled(
            4,
            3,
            0.5,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        let mask = SpeedMask::new(SpeedUnit::Percent, 0.0, 1.0, vec![value; 12]).unwrap();
        g.with_speed_mask(mask).unwrap()
    }

    #[test]
    fn a_failed_write_leaves_the_map_and_its_masks_as_they_were() {
        let dir = std::env::temp_dir().join(format!("trackplan-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        persist_map(&dir, "m", &grid_with_limit(50)).unwrap();
        let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
        let before: Vec<Vec<u8>> = ["m.yaml", "m.pgm", "m.speed.yaml", "m.speed.pgm"]
            .iter()
            .map(|n| read(n))
            .collect();
        // The map image cannot be staged (a directory holds its temporary name), after the
        // new speed mask was: nothing on disk may change.
        std::fs::create_dir(staging_path(&dir, "m.pgm")).unwrap();
        assert!(persist_map(&dir, "m", &grid_with_limit(20)).is_err());
        let after: Vec<Vec<u8>> = ["m.yaml", "m.pgm", "m.speed.yaml", "m.speed.pgm"]
            .iter()
            .map(|n| read(n))
            .collect();
        assert_eq!(before, after);
        assert!(!staging_path(&dir, "m.speed.pgm").exists());
        assert!(!staging_path(&dir, "m.speed.yaml").exists());
        // Once it can be written, the new mask and map land together.
        std::fs::remove_dir(staging_path(&dir, "m.pgm")).unwrap();
        persist_map(&dir, "m", &grid_with_limit(20)).unwrap();
        assert_ne!(read("m.speed.pgm"), before[3]);
        let loaded = load_map_in_dir(&dir.join("m.yaml"), &LoadOptions::default()).unwrap();
        assert_eq!(loaded.speed_mask().map(|m| m.values()[0]), Some(20));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
