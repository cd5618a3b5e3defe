//! `trackplan map ...`: map information and footprint checks.

use super::{print_json, CliError};
use clap::{Args, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::{
    load_map, CollisionChecker, Footprint, LoadOptions, MapHandle, MapLimits, OccupancyGrid,
};
use trackplan::model::Vehicle;

/// Map commands.
#[derive(Debug, Subcommand)]
pub enum MapCmd {
    /// Print a map's size, resolution, occupied fraction and version.
    Info {
        /// Which map to load.
        #[command(flatten)]
        source: MapSource,
        /// Print one line of JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Check whether the default footprint is free at a pose, and its clearance.
    Check {
        /// Which map to load.
        #[command(flatten)]
        source: MapSource,
        /// The pose as `x,y,yaw` (m, m, rad). Parsed by the command (not clap) so a bad
        /// value is a one-line error like every other.
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Print one line of JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// A map file and how to read it.
#[derive(Debug, Args)]
pub struct MapSource {
    /// Map file: `.yaml`/`.yml` (ROS), `.pgm` (ROS defaults) or `.map` (MovingAI).
    pub file: PathBuf,
    /// Resolution (m/cell) for formats that carry none (`.map`, bare `.pgm`).
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Split every map cell into K x K cells (for coarse grids such as MovingAI maps).
    #[arg(long, default_value_t = 1)]
    pub upsample: usize,
}

impl MapSource {
    /// The map as stored in the file (file-cell coordinates refer to this grid).
    pub(crate) fn load_base(&self) -> Result<OccupancyGrid, CliError> {
        let options = LoadOptions {
            resolution: self.resolution,
            ..LoadOptions::default()
        };
        Ok(load_map(&self.file, &options)?)
    }

    /// `base` upsampled as asked.
    pub(crate) fn finish(&self, base: &OccupancyGrid) -> Result<MapHandle, CliError> {
        if self.upsample == 0 {
            return Err("--upsample must be at least 1".into());
        }
        Ok(MapHandle::new(
            base.upsampled(self.upsample, MapLimits::default())?,
        ))
    }

    /// The map, upsampled as asked.
    pub(crate) fn load(&self) -> Result<MapHandle, CliError> {
        self.finish(&self.load_base()?)
    }
}

pub(crate) fn parse_pose(s: &str) -> Result<Pose2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("pose {s:?} must be x,y,yaw (three numbers)"));
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("pose component {p:?} is not a finite number"))?;
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// Runs a map command.
pub fn run(cmd: MapCmd) -> Result<(), CliError> {
    match cmd {
        MapCmd::Info { source, json } => {
            let map = source.load()?;
            let g = map.grid();
            let version = format!("{:016x}", map.version());
            if json {
                print_json(&json!({
                    "width": g.width(),
                    "height": g.height(),
                    "resolution": g.resolution(),
                    "occupied_fraction": g.occupied_fraction(),
                    "version": version,
                }));
            } else {
                println!("width: {} cells", g.width());
                println!("height: {} cells", g.height());
                println!("resolution: {} m/cell", g.resolution());
                println!("occupied_fraction: {:.4}", g.occupied_fraction());
                println!("version: {version}");
            }
        }
        MapCmd::Check { source, pose, json } => {
            let pose = parse_pose(&pose)?;
            let map = source.load()?;
            let checker = CollisionChecker::new(map, Footprint::from_vehicle(&Vehicle::default())?);
            let free = checker.pose_free(pose);
            let clearance = checker.pose_clearance(pose);
            if json {
                print_json(&json!({
                    "pose": [pose.x, pose.y, pose.yaw],
                    "free": free,
                    "clearance": clearance,
                }));
            } else {
                println!("free: {free}");
                println!("clearance: {clearance:.3} m");
            }
        }
    }
    Ok(())
}
