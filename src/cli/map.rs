//! `trackplan map ...`: map information, saving as map_server files, and footprint checks.

use super::{emit_json, outln, short, value, CliError};
use clap::{Args, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::filters::{encode_speed_mask, load_map_with_masks, MaskFiles, SPEED_SUFFIX};
use trackplan::map::ros::{encode_ros, ImageFormat};
use trackplan::map::{
    CollisionChecker, Footprint, LoadOptions, MapHandle, MapLimits, OccupancyGrid,
};
use trackplan::model::VehicleProfile;
use trackplan::plan::limits::MAX_YAW;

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
    /// Write the map as map_server files: `OUT.yaml` and its image beside it, which ROS 1 and
    /// Nav2 map_server load as they are (`mode: trinary`, or `mode: raw` for a map with
    /// costs). Unknown cells stay unknown whatever `--allow-unknown` says.
    Save {
        /// Which map to load.
        #[command(flatten)]
        source: MapSource,
        /// The YAML to write (`.yaml`); the image gets the same name with its own extension.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Image format: pgm or png.
        #[arg(long, default_value = "pgm", value_parser = ["pgm", "png"])]
        format: String,
    },
    /// Check whether the vehicle's footprint is free at a pose, and its clearance. A pose
    /// outside the map is an error (exit 2).
    Check {
        /// Which map to load.
        #[command(flatten)]
        source: MapSource,
        /// The pose as `x,y,yaw` (m, m, rad).
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Vehicle profile (TOML) whose footprint to check [default: the paper's Table 1].
        #[arg(long, value_name = "FILE")]
        vehicle: Option<PathBuf>,
        /// Print one line of JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// A map file and how to read it.
#[derive(Debug, Args)]
pub struct MapSource {
    /// Map file: `.yaml`/`.yml` (ROS), `.pgm`/`.png`/`.bmp` (ROS defaults) or `.map` (MovingAI).
    pub file: PathBuf,
    /// Resolution (m/cell) for formats that carry none [default: 0.05 for `.pgm`/`.png`/`.bmp`, 0.1 for
    /// `.map`; refused for `.yaml`, which states its own].
    #[arg(long, value_name = "M", allow_hyphen_values = true, value_parser = value::positive)]
    pub resolution: Option<f64>,
    /// Split every map cell into K x K cells (for coarse grids such as MovingAI maps).
    #[arg(long, value_name = "K", default_value_t = 1, allow_hyphen_values = true,
          value_parser = value::int_within(1, 1000))]
    pub upsample: usize,
    /// Treat the map's unknown cells as free (default: blocked).
    #[arg(long)]
    pub allow_unknown: bool,
    /// Keepout mask (map_server YAML + image of the map's geometry, Nav2 keepout filter):
    /// its occupied cells are kept out of, its in-between values add cost.
    #[arg(long, value_name = "MASK.yaml")]
    pub keepout: Option<PathBuf>,
    /// Speed mask (map_server YAML + image of the map's geometry, Nav2 speed filter with
    /// `filter_type` 1 or 2): profiles keep the limit wherever the footprint touches a cell.
    #[arg(long, value_name = "MASK.yaml")]
    pub speed_mask: Option<PathBuf>,
}

impl MapSource {
    /// The map as stored in the file (file-cell coordinates refer to this grid).
    pub(crate) fn load_base(&self) -> Result<OccupancyGrid, CliError> {
        let ext = self
            .file
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if self.resolution.is_some() && matches!(ext.as_deref(), Some("yaml" | "yml")) {
            return Err(format!(
                "--resolution is for maps that carry none (.pgm, .png, .bmp, .map); {} states its own",
                self.file.display()
            )
            .into());
        }
        let options = LoadOptions {
            resolution: self.resolution,
            unknown_is_free: self.allow_unknown,
            ..LoadOptions::default()
        };
        let masks = MaskFiles {
            keepout: self.keepout.as_deref(),
            speed: self.speed_mask.as_deref(),
        };
        Ok(load_map_with_masks(&self.file, masks, &options)?)
    }

    /// `base` upsampled as asked.
    pub(crate) fn finish(&self, base: &OccupancyGrid) -> Result<MapHandle, CliError> {
        Ok(MapHandle::new(
            base.upsampled(self.upsample, MapLimits::default())?,
        ))
    }

    /// The map, upsampled as asked.
    pub(crate) fn load(&self) -> Result<MapHandle, CliError> {
        self.finish(&self.load_base()?)
    }
}

/// `trackplan map save`: the loaded (and upsampled) map as `out` and its image.
fn save(source: &MapSource, out: &std::path::Path, format: &str) -> Result<(), CliError> {
    let format = if format == "png" {
        ImageFormat::Png
    } else {
        ImageFormat::Pgm
    };
    let is_yaml = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"));
    let stem = out.file_stem().and_then(|s| s.to_str()).filter(|_| is_yaml);
    let Some(stem) = stem else {
        return Err(format!("--out {} must name a .yaml file", out.display()).into());
    };
    let map = source.load()?;
    let image = format!("{stem}.{}", format.extension());
    let files = encode_ros(map.grid(), &image, format)?;
    let dir = out.parent().unwrap_or(std::path::Path::new(""));
    let write = |p: PathBuf, data: &[u8]| {
        std::fs::write(&p, data)
            .map_err(|e| CliError::from(format!("cannot write {}: {e}", p.display())))
    };
    write(dir.join(&image), &files.image)?;
    write(out.to_path_buf(), files.yaml.as_bytes())?;
    outln!("wrote {} and {}", out.display(), dir.join(&image).display())?;
    let speed_image = format!("{stem}.speed.{}", format.extension());
    if let Some(files) = encode_speed_mask(map.grid(), &speed_image, format)? {
        let yaml = dir.join(format!("{stem}{SPEED_SUFFIX}"));
        write(dir.join(&speed_image), &files.image)?;
        write(yaml.clone(), files.yaml.as_bytes())?;
        outln!(
            "wrote {} and {} (the speed mask)",
            yaml.display(),
            dir.join(&speed_image).display()
        )?;
    }
    Ok(())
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
    check_yaw(v[2])?;
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// Refuses a heading beyond ±[`MAX_YAW`] rad (it has lost its precision), like the service.
pub(crate) fn check_yaw(yaw: f64) -> Result<(), String> {
    if yaw.is_finite() && yaw.abs() <= MAX_YAW {
        Ok(())
    } else {
        Err(format!(
            "yaw {} rad is beyond ±{MAX_YAW:e} rad, where an angle has lost its precision",
            short(yaw)
        ))
    }
}

/// Runs a map command.
pub fn run(cmd: MapCmd) -> Result<(), CliError> {
    match cmd {
        MapCmd::Info { source, json } => {
            let map = source.load()?;
            let g = map.grid();
            let version = format!("{:016x}", map.version());
            if json {
                emit_json(&json!({
                    "width": g.width(),
                    "height": g.height(),
                    "resolution": g.resolution(),
                    "occupied_fraction": g.occupied_fraction(),
                    "version": version,
                }))?;
            } else {
                outln!("width: {} cells", g.width())?;
                outln!("height: {} cells", g.height())?;
                outln!("resolution: {} m/cell", g.resolution())?;
                outln!("occupied_fraction: {:.4}", g.occupied_fraction())?;
                outln!("version: {version}")?;
            }
        }
        MapCmd::Save {
            source,
            out,
            format,
        } => save(&source, &out, &format)?,
        MapCmd::Check {
            source,
            pose,
            vehicle,
            json,
        } => {
            let pose = parse_pose(&pose)?;
            let vehicle = VehicleProfile::load_or_default(vehicle.as_deref())?;
            let map = source.load()?;
            if !map.grid().contains(pose.position()) {
                let (o, (w, h)) = (map.grid().origin(), map.grid().extent());
                return Err(format!(
                    "pose ({}, {}) is outside the map (x {} to {} m, y {} to {} m)",
                    short(pose.x),
                    short(pose.y),
                    short(o.x),
                    short(o.x + w),
                    short(o.y),
                    short(o.y + h)
                )
                .into());
            }
            let (length, width, offset) = vehicle.footprint();
            let footprint = Footprint::new(length, width)?.with_offset(offset)?;
            let checker = CollisionChecker::new(map, footprint);
            let free = checker.pose_free(pose);
            let clearance = checker.pose_clearance(pose).metres();
            if json {
                emit_json(&json!({
                    "pose": [pose.x, pose.y, pose.yaw],
                    "free": free,
                    "clearance": clearance,
                }))?;
            } else {
                outln!("free: {free}")?;
                outln!("clearance: {clearance:.3} m")?;
            }
        }
    }
    Ok(())
}
