//! What the service holds between calls: maps and vehicles (read-mostly registries), their
//! planners, the worker pool and the in-flight plans.
//!
//! Maps are prepared for every registered planner when they arrive, and planners are built
//! with their tables when a vehicle arrives, so a plan's budget is spent on searching only.
//! Entries are immutable `Arc`s swapped in whole: a plan holds the entry it started with.
//!
//! **Advanced API**: for embedding the service ([`crate::service::start_with_state`]) and for its
//! tests.

use super::config::ServiceConfig;
use super::metrics::Metrics;
use super::pool::WorkerPool;
use super::store::DiskIndex;
use crate::map::{LoadOptions, MapError, MapHandle, MapRegistry};
use crate::model::{
    fit, FitCoefficients, FitGrid, ModelKind, TurningModel, VehicleError, VehicleProfile,
};
use crate::plan::{Planner, PlannerConfig, PlannerError};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::Instant;
use thiserror::Error;

/// The id of the built-in vehicle (the paper's Table 1).
pub const DEFAULT_VEHICLE_ID: &str = "default";

/// A map as served.
#[derive(Debug)]
pub struct MapEntry {
    /// Its id.
    pub id: String,
    /// The grid and its derived fields.
    pub handle: MapHandle,
    /// A file name, or `put`.
    pub source: String,
}

impl MapEntry {
    /// The version as 16 hex digits.
    pub fn version_hex(&self) -> String {
        format!("{:016x}", self.handle.version())
    }
}

/// A vehicle with one prepared planner per turning model.
#[derive(Debug)]
pub struct VehicleRecord {
    /// Its id (`inline` for a profile sent with a request).
    pub id: String,
    /// The profile.
    pub vehicle: VehicleProfile,
    /// Fitted constants of a tracked profile (a tricycle has none).
    pub coefficients: Option<FitCoefficients>,
    /// One planner per turning model, with its model shared with the profiler.
    planners: Vec<(ModelKind, Arc<Planner>, Arc<TurningModel>)>,
}

impl VehicleRecord {
    /// Builds the planners of every turning model, with their heuristic tables, one thread
    /// per model (for start-up, when nothing else runs).
    pub fn build(id: &str, vehicle: VehicleProfile) -> Result<Self, StateError> {
        Self::build_on(id, vehicle, true)
    }

    /// [`Self::build`] on the calling thread only: what the set-up worker does, so a build
    /// while serving takes one core and leaves the others to planning.
    pub fn build_here(id: &str, vehicle: VehicleProfile) -> Result<Self, StateError> {
        Self::build_on(id, vehicle, false)
    }

    fn build_on(id: &str, vehicle: VehicleProfile, parallel: bool) -> Result<Self, StateError> {
        let coefficients = match &vehicle {
            VehicleProfile::Tracked(v) => Some(
                fit(v, &FitGrid::default())
                    .map_err(|e| StateError::Planner(PlannerError::Model(e.into())))?
                    .coefficients,
            ),
            VehicleProfile::Tricycle(_) => None,
        };
        // A tricycle has one model, whichever kind a request names.
        let kinds: &[ModelKind] = match &vehicle {
            VehicleProfile::Tracked(_) => &ModelKind::ALL,
            VehicleProfile::Tricycle(_) => &[ModelKind::Kinematic],
        };
        let one = |kind: ModelKind| -> Result<_, PlannerError> {
            let planner = Planner::for_profile(&vehicle, kind, PlannerConfig::default())?;
            planner.warm_up();
            let model = Arc::new(planner.model().clone());
            Ok((kind, Arc::new(planner), model))
        };
        let planners = if parallel {
            std::thread::scope(|scope| {
                let handles: Vec<_> = kinds
                    .iter()
                    .map(|&kind| scope.spawn(move || one(kind)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("planner build does not panic"))
                    .collect::<Result<Vec<_>, _>>()
            })?
        } else {
            kinds
                .iter()
                .map(|&kind| one(kind))
                .collect::<Result<Vec<_>, _>>()?
        };
        Ok(Self {
            id: id.to_string(),
            vehicle,
            coefficients,
            planners,
        })
    }

    /// The planner of `kind`; a vehicle with one model answers every kind with it.
    fn entry(&self, kind: ModelKind) -> &(ModelKind, Arc<Planner>, Arc<TurningModel>) {
        self.planners
            .iter()
            .find(|(k, _, _)| *k == kind)
            .or(self.planners.first().filter(|_| self.planners.len() == 1))
            .expect("every kind is built")
    }

    /// The planner for `kind`.
    pub fn planner(&self, kind: ModelKind) -> &Arc<Planner> {
        &self.entry(kind).1
    }

    /// The turning model of `kind`, shared with the profiler.
    pub fn model(&self, kind: ModelKind) -> &Arc<TurningModel> {
        &self.entry(kind).2
    }

    /// Prepares `map` for every planner of this vehicle.
    pub fn prepare(&self, map: &MapHandle) {
        for (_, planner, _) in &self.planners {
            planner.prepare(map);
        }
    }
}

/// Why the state could not be built or changed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StateError {
    /// A map failed to load.
    #[error(transparent)]
    Map(#[from] MapError),
    /// A vehicle profile failed to load.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A planner could not be built for a vehicle.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// A vehicles directory could not be read.
    #[error("cannot read vehicles directory {path}: {message}")]
    VehiclesDir {
        /// The directory.
        path: String,
        /// Why.
        message: String,
    },
}

/// Why a put was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PutError {
    /// The entry is not at the version the caller named (`None`: there is none).
    #[error("the map is at version {0:?}, not the one named")]
    VersionMismatch(Option<u64>),
    /// A quota of the server's configuration would be exceeded.
    #[error("quota `{quota}` is {limit}; this put would make it {requested}")]
    Quota {
        /// The configuration key.
        quota: &'static str,
        /// Its value.
        limit: u64,
        /// What the put would make it.
        requested: u64,
    },
    /// Building the entry failed.
    #[error(transparent)]
    State(#[from] StateError),
    /// The entry could not be written to the served directory; the put was undone.
    #[error("cannot write to the served directory: {0}")]
    NotDurable(String),
}

/// The cancel flags of running plans, so a shutdown can stop them.
#[derive(Debug, Default)]
pub struct InFlight {
    next: AtomicU64,
    flags: Mutex<HashMap<u64, Arc<AtomicBool>>>,
}

impl InFlight {
    /// Registers a plan; the returned ticket removes it when dropped.
    pub fn register(self: &Arc<Self>, flag: Arc<AtomicBool>) -> InFlightTicket {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        self.flags
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(id, flag.clone());
        InFlightTicket {
            owner: self.clone(),
            id,
            flag,
        }
    }

    /// Plans registered now.
    pub fn len(&self) -> usize {
        self.flags.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// True when no plan is registered.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sets every registered plan's cancel flag.
    pub fn cancel_all(&self) {
        for flag in self
            .flags
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
        {
            flag.store(true, Ordering::Relaxed);
        }
    }
}

/// A registered plan. Dropping it (the call ended, the client went away) cancels the search
/// if it is still running and unregisters it.
#[derive(Debug)]
pub struct InFlightTicket {
    owner: Arc<InFlight>,
    id: u64,
    flag: Arc<AtomicBool>,
}

impl Drop for InFlightTicket {
    fn drop(&mut self) {
        self.flag.store(true, Ordering::Relaxed);
        self.owner
            .flags
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&self.id);
    }
}

/// Everything the gRPC services share.
#[derive(Debug)]
pub struct ServiceState {
    /// The settings.
    pub config: ServiceConfig,
    maps: RwLock<BTreeMap<String, Arc<MapEntry>>>,
    vehicles: RwLock<BTreeMap<String, Arc<VehicleRecord>>>,
    inline: Mutex<VecDeque<(VehicleProfile, Arc<VehicleRecord>)>>,
    /// The planning threads.
    pub pool: WorkerPool,
    /// The one set-up thread: inline vehicle builds, fits and puts wait here, in a bounded
    /// queue of their own, so they never take a planning thread.
    pub setup: WorkerPool,
    /// Running plans.
    pub in_flight: Arc<InFlight>,
    /// Set once a shutdown has begun: new calls are refused with UNAVAILABLE.
    pub draining: AtomicBool,
    /// Set when the grace period ran out and running plans were cancelled by the server.
    pub aborted: AtomicBool,
    /// Counters and histograms.
    pub metrics: Metrics,
    /// What the served directories held when last looked at.
    pub(crate) disk: DiskIndex,
}

impl ServiceState {
    /// Loads the default vehicle, the vehicles directory and the maps directory, builds every
    /// planner and prepares every map for it.
    pub fn load(config: ServiceConfig) -> Result<Self, StateError> {
        let mut vehicles = BTreeMap::new();
        vehicles.insert(
            DEFAULT_VEHICLE_ID.to_string(),
            Arc::new(VehicleRecord::build(
                DEFAULT_VEHICLE_ID,
                VehicleProfile::default(),
            )?),
        );
        if let Some(dir) = &config.vehicles_dir {
            for (id, vehicle) in load_vehicle_dir(dir)? {
                let record = VehicleRecord::build(&id, vehicle)?;
                vehicles.insert(id, Arc::new(record));
            }
        }
        let options = LoadOptions {
            unknown_is_free: config.unknown_is_free,
            ..LoadOptions::default()
        };
        let registry = MapRegistry::load_dir(&config.maps_dir, &options)?;
        for image in registry.unpaired_images() {
            tracing::warn!(
                image = %image.display(),
                "not served: no map YAML in the directory names this image (a PGM carries no \
                 resolution or origin; add a YAML beside it, see docs/maps.md)"
            );
        }
        let mut maps = BTreeMap::new();
        for (id, path, handle) in registry.iter() {
            for record in vehicles.values() {
                record.prepare(handle);
            }
            let source = path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            let entry = MapEntry {
                id: id.to_string(),
                handle: handle.clone(),
                source,
            };
            maps.insert(id.to_string(), Arc::new(entry));
        }
        let disk = DiskIndex::default();
        for id in maps.keys() {
            disk.note_map(&config.maps_dir, id);
        }
        if let Some(dir) = &config.vehicles_dir {
            for id in vehicles.keys().filter(|id| *id != DEFAULT_VEHICLE_ID) {
                disk.note_vehicle(dir, id);
            }
        }
        let pool = WorkerPool::new(config.worker_count(), config.queue);
        let setup = WorkerPool::named("trackplan-setup", 1, config.setup_queue);
        Ok(Self {
            config,
            maps: RwLock::new(maps),
            vehicles: RwLock::new(vehicles),
            inline: Mutex::new(VecDeque::new()),
            pool,
            setup,
            in_flight: Arc::new(InFlight::default()),
            draining: AtomicBool::new(false),
            aborted: AtomicBool::new(false),
            metrics: Metrics::new(),
            disk,
        })
    }

    /// The map with this id.
    pub fn map(&self, id: &str) -> Option<Arc<MapEntry>> {
        self.maps
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .get(id)
            .cloned()
    }

    /// Every map, in id order.
    pub fn maps(&self) -> Vec<Arc<MapEntry>> {
        self.maps
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .cloned()
            .collect()
    }

    /// Prepares `handle` for every vehicle, then stores it under `id` (replacing any map
    /// there) if the current version is `if_version` (`Some(None)`: only if absent) and the
    /// map quotas allow it.
    pub fn put_map(
        &self,
        id: &str,
        handle: MapHandle,
        if_version: Option<Option<u64>>,
    ) -> Result<Arc<MapEntry>, PutError> {
        let cells = handle.grid().width() as u64 * handle.grid().height() as u64;
        // Checked before the expensive preparation, and again under the lock.
        self.check_map_put(
            &self.maps.read().unwrap_or_else(|e| e.into_inner()),
            id,
            cells,
            if_version,
        )?;
        for record in self.vehicle_records() {
            record.prepare(&handle);
        }
        let entry = Arc::new(MapEntry {
            id: id.to_string(),
            handle,
            source: "put".to_string(),
        });
        let mut maps = self.maps.write().unwrap_or_else(|e| e.into_inner());
        self.check_map_put(&maps, id, cells, if_version)?;
        maps.insert(id.to_string(), entry.clone());
        Ok(entry)
    }

    /// Stops serving map `id` (plans holding it keep their copy).
    pub fn remove_map(&self, id: &str) -> Option<Arc<MapEntry>> {
        self.maps
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .remove(id)
    }

    /// Serves `entry` under `id` again, or nothing when `None` (undoes a put that could
    /// not be made durable).
    pub(crate) fn restore_map(&self, id: &str, entry: Option<Arc<MapEntry>>) {
        let mut maps = self.maps.write().unwrap_or_else(|e| e.into_inner());
        match entry {
            Some(e) => maps.insert(id.to_string(), e),
            None => maps.remove(id),
        };
    }

    /// Whether a map of `cells` may be stored under `id` now.
    fn check_map_put(
        &self,
        maps: &BTreeMap<String, Arc<MapEntry>>,
        id: &str,
        cells: u64,
        if_version: Option<Option<u64>>,
    ) -> Result<(), PutError> {
        let current = maps.get(id);
        if let Some(expected) = if_version {
            let version = current.map(|m| m.handle.version());
            if expected != version {
                return Err(PutError::VersionMismatch(version));
            }
        }
        if current.is_none() && maps.len() >= self.config.max_maps {
            return Err(PutError::Quota {
                quota: "max_maps",
                limit: self.config.max_maps as u64,
                requested: maps.len() as u64 + 1,
            });
        }
        let grid_cells =
            |m: &MapEntry| m.handle.grid().width() as u64 * m.handle.grid().height() as u64;
        let others: u64 = maps
            .iter()
            .filter(|(k, _)| k.as_str() != id)
            .map(|(_, m)| grid_cells(m))
            .sum();
        if others + cells > self.config.max_map_cells {
            return Err(PutError::Quota {
                quota: "max_map_cells",
                limit: self.config.max_map_cells,
                requested: others + cells,
            });
        }
        Ok(())
    }

    /// The vehicle with this id.
    pub fn vehicle(&self, id: &str) -> Option<Arc<VehicleRecord>> {
        self.vehicles
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .get(id)
            .cloned()
    }

    /// Every registered vehicle, in id order.
    pub fn vehicle_records(&self) -> Vec<Arc<VehicleRecord>> {
        self.vehicles
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .cloned()
            .collect()
    }

    /// Builds planners for `vehicle`, prepares every map for them and stores it under `id`.
    pub fn put_vehicle(
        &self,
        id: &str,
        vehicle: VehicleProfile,
    ) -> Result<Arc<VehicleRecord>, PutError> {
        // Checked before the expensive build, and again under the lock.
        self.check_vehicle_put(&self.vehicles.read().unwrap_or_else(|e| e.into_inner()), id)?;
        let record = Arc::new(VehicleRecord::build_here(id, vehicle).map_err(PutError::State)?);
        for map in self.maps() {
            record.prepare(&map.handle);
        }
        let mut vehicles = self.vehicles.write().unwrap_or_else(|e| e.into_inner());
        self.check_vehicle_put(&vehicles, id)?;
        vehicles.insert(id.to_string(), record.clone());
        Ok(record)
    }

    /// Serves `record` under `id` again, or nothing when `None` (undoes a put that could
    /// not be made durable).
    pub(crate) fn restore_vehicle(&self, id: &str, record: Option<Arc<VehicleRecord>>) {
        let mut vehicles = self.vehicles.write().unwrap_or_else(|e| e.into_inner());
        match record {
            Some(r) => vehicles.insert(id.to_string(), r),
            None => vehicles.remove(id),
        };
    }

    /// Whether a vehicle may be stored under `id` now.
    fn check_vehicle_put(
        &self,
        vehicles: &BTreeMap<String, Arc<VehicleRecord>>,
        id: &str,
    ) -> Result<(), PutError> {
        if !vehicles.contains_key(id) && vehicles.len() >= self.config.max_vehicles {
            return Err(PutError::Quota {
                quota: "max_vehicles",
                limit: self.config.max_vehicles as u64,
                requested: vehicles.len() as u64 + 1,
            });
        }
        Ok(())
    }

    /// The record for a profile sent inline, if it is cached (most recently used first).
    pub fn cached_inline_vehicle(&self, vehicle: &VehicleProfile) -> Option<Arc<VehicleRecord>> {
        let mut cache = self.inline.lock().unwrap_or_else(|e| e.into_inner());
        let pos = cache.iter().position(|(v, _)| v == vehicle)?;
        let entry = cache.remove(pos).expect("position is in range");
        let record = entry.1.clone();
        cache.push_front(entry);
        Some(record)
    }

    /// The record for a profile sent inline, built (and every map prepared for it) on first
    /// use and kept in a small most-recently-used cache.
    pub fn inline_vehicle(
        &self,
        vehicle: VehicleProfile,
    ) -> Result<Arc<VehicleRecord>, StateError> {
        if let Some(record) = self.cached_inline_vehicle(&vehicle) {
            return Ok(record);
        }
        let started = Instant::now();
        let record = Arc::new(VehicleRecord::build_here("inline", vehicle.clone())?);
        for map in self.maps() {
            record.prepare(&map.handle);
        }
        tracing::info!(
            vehicle = %super::status::shown(vehicle.name()),
            build_ms = started.elapsed().as_secs_f64() * 1e3,
            "built planners for an inline vehicle profile"
        );
        let mut cache = self.inline.lock().unwrap_or_else(|e| e.into_inner());
        cache.push_front((vehicle, record.clone()));
        cache.truncate(self.config.inline_vehicle_cache);
        Ok(record)
    }
}

/// Every `*.toml` directly inside `dir`, by file stem, in name order.
fn load_vehicle_dir(dir: &Path) -> Result<Vec<(String, VehicleProfile)>, StateError> {
    let io = |e: std::io::Error| StateError::VehiclesDir {
        path: dir.display().to_string(),
        message: e.to_string(),
    };
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
            && path.is_file()
        {
            paths.push(path);
        }
    }
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let id = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if id == DEFAULT_VEHICLE_ID {
                return Err(StateError::VehiclesDir {
                    path: path.display().to_string(),
                    message: format!("the id `{DEFAULT_VEHICLE_ID}` is the built-in vehicle's"),
                });
            }
            Ok((id, VehicleProfile::from_file(&path)?))
        })
        .collect()
}
