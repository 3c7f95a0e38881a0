//! Measures the radial bands and tethers of a finished run again, from its `fields.h5` and
//! `scenario.toml`, without solving: for a run written before a measure changed.
//!
//!     cargo run --release -p scenarios --example remeasure_bands -- RUN_DIR THRESHOLD
//!
//! THRESHOLD is the run's densified threshold (`summary.json`'s `densified_below_j`). Prints
//! the radial band table and the tether table as CSV.

use std::path::PathBuf;

use fem::CellLocator;
use scenarios::{Scenario, radial_band_table, tether_table};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, dir, threshold] = args.as_slice() else {
        eprintln!("usage: remeasure_bands RUN_DIR THRESHOLD");
        std::process::exit(2);
    };
    let dir = PathBuf::from(dir);
    let threshold: f64 = threshold.parse().expect("THRESHOLD is a number");
    let text = std::fs::read_to_string(dir.join("scenario.toml")).expect("scenario.toml");
    let scenario = Scenario::parse_toml(&text).expect("a valid scenario");
    let stored = fem::io::read_fields(&dir.join("fields.h5")).expect("fields.h5");
    let mesh = stored.mesh();
    let holes = &scenario.geometry.holes;
    let bands = radial_band_table(&CellLocator::new(&mesh), holes, &stored.det_f, threshold);
    println!("particle,angle_deg,start,length,joins");
    for b in &bands {
        let joins = b.joins.map_or(String::new(), |j| j.to_string());
        println!(
            "{},{:.2},{:.4},{:.4},{joins}",
            b.particle, b.angle_deg, b.start, b.length
        );
    }
    println!("i,j,present,width,length");
    for t in tether_table(&mesh, holes, &stored.det_f, threshold) {
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.4}"));
        println!(
            "{},{},{},{},{}",
            t.pair[0],
            t.pair[1],
            t.present,
            opt(t.width),
            opt(t.length)
        );
    }
}
