//! Rebuilds the maps shipped in `maps/`: `cargo run --release --bin make_maps -- maps/`.

use std::path::PathBuf;
use std::process::ExitCode;
use trackplan::map::ros::{write_ros, ImageFormat};
use trackplan::tools::generate::project_maps;

fn main() -> ExitCode {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "maps".into()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return ExitCode::from(2);
    }
    for (id, grid) in project_maps() {
        if let Err(e) = write_ros(&grid, &dir, id, ImageFormat::Pgm) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        println!(
            "{id}: {} x {} cells at {} m, version {:016x}",
            grid.width(),
            grid.height(),
            grid.resolution(),
            grid.version()
        );
    }
    ExitCode::SUCCESS
}
