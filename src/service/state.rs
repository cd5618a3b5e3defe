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
use crate::map::{LoadOptions, MapError, MapHandle, MapRegistry};
use crate::model::{fit, FitCoefficients, FitGrid, ModelKind, TurningModel, Vehicle, VehicleError};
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
    pub vehicle: Vehicle,
    /// Fitted constants of this profile.
    pub coefficients: FitCoefficients,
    /// One planner per turning model, with its model shared with the profiler.
    planners: Vec<(ModelKind, Arc<Planner>, Arc<TurningModel>)>,
}

impl VehicleRecord {
    /// Builds the planners of every turning model, with their heuristic tables.
    pub fn build(id: &str, vehicle: Vehicle) -> Result<Self, StateError> {
        let coefficients = fit(&vehicle, &FitGrid::default())
            .map_err(|e| StateError::Planner(PlannerError::Model(e.into())))?
            .coefficients;
        let planners = std::thread::scope(|scope| {
            let handles: Vec<_> = ModelKind::ALL
                .iter()
                .map(|&kind| {
                    let vehicle = &vehicle;
                    scope.spawn(move || -> Result<_, PlannerError> {
                        let planner = Planner::new(vehicle, kind, PlannerConfig::default())?;
                        planner.warm_up();
                        let model = Arc::new(planner.model().clone());
                        Ok((kind, Arc::new(planner), model))
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("planner build does not panic"))
                .collect::<Result<Vec<_>, _>>()
        })?;
        Ok(Self {
            id: id.to_string(),
            vehicle,
            coefficients,
            planners,
        })
    }

    fn entry(&self, kind: ModelKind) -> &(ModelKind, Arc<Planner>, Arc<TurningModel>) {
        self.planners
            .iter()
            .find(|(k, _, _)| *k == kind)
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
    inline: Mutex<VecDeque<(Vehicle, Arc<VehicleRecord>)>>,
    /// The planning threads.
    pub pool: WorkerPool,
    /// Running plans.
    pub in_flight: Arc<InFlight>,
    /// Set once a shutdown has begun: new calls are refused with UNAVAILABLE.
    pub draining: AtomicBool,
    /// Set when the grace period ran out and running plans were cancelled by the server.
    pub aborted: AtomicBool,
    /// Counters and histograms.
    pub metrics: Metrics,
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
                Vehicle::default(),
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
        let pool = WorkerPool::new(config.worker_count(), config.queue);
        Ok(Self {
            config,
            maps: RwLock::new(maps),
            vehicles: RwLock::new(vehicles),
            inline: Mutex::new(VecDeque::new()),
            pool,
            in_flight: Arc::new(InFlight::default()),
            draining: AtomicBool::new(false),
            aborted: AtomicBool::new(false),
            metrics: Metrics::new(),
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
    /// there) if the current version is `if_version` (`Some(None)`: only if absent).
    /// Returns the stored entry, or the current version when the condition fails.
    pub fn put_map(
        &self,
        id: &str,
        handle: MapHandle,
        if_version: Option<Option<u64>>,
    ) -> Result<Arc<MapEntry>, Option<u64>> {
        for record in self.vehicle_records() {
            record.prepare(&handle);
        }
        let entry = Arc::new(MapEntry {
            id: id.to_string(),
            handle,
            source: "put".to_string(),
        });
        let mut maps = self.maps.write().unwrap_or_else(|e| e.into_inner());
        let current = maps.get(id).map(|m| m.handle.version());
        if let Some(expected) = if_version {
            if expected != current {
                return Err(current);
            }
        }
        maps.insert(id.to_string(), entry.clone());
        Ok(entry)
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
        vehicle: Vehicle,
    ) -> Result<Arc<VehicleRecord>, StateError> {
        let record = Arc::new(VehicleRecord::build(id, vehicle)?);
        for map in self.maps() {
            record.prepare(&map.handle);
        }
        self.vehicles
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .insert(id.to_string(), record.clone());
        Ok(record)
    }

    /// The record for a profile sent inline, built (and every map prepared for it) on first
    /// use and kept in a small most-recently-used cache.
    pub fn inline_vehicle(&self, vehicle: Vehicle) -> Result<Arc<VehicleRecord>, StateError> {
        {
            let mut cache = self.inline.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(pos) = cache.iter().position(|(v, _)| *v == vehicle) {
                let entry = cache.remove(pos).expect("position is in range");
                let record = entry.1.clone();
                cache.push_front(entry);
                return Ok(record);
            }
        }
        let started = Instant::now();
        let record = Arc::new(VehicleRecord::build("inline", vehicle.clone())?);
        for map in self.maps() {
            record.prepare(&map.handle);
        }
        tracing::info!(
            vehicle = %vehicle.name,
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
fn load_vehicle_dir(dir: &Path) -> Result<Vec<(String, Vehicle)>, StateError> {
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
            Ok((id, Vehicle::from_file(&path)?))
        })
        .collect()
}
