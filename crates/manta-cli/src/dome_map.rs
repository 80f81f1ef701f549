//! `manta dome map`: classification map of dome cells over a (height, thickness) grid, run in
//! parallel and resumable (finished points are kept in `OUT/map.csv`).
//!
//! Resuming: `OUT` is not replaced as a whole (it holds the finished points); it is locked
//! while a run uses it, `map.csv` gets one flushed row per finished point (a row cut off by a
//! kill is dropped on resume), and the other files are written to temp files and renamed.
//! Rerun the same command to compute only the missing points; other fixed cell parameters
//! on the same `OUT` are refused (`map_meta.json`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{anyhow, Result};
use manta_studies::dome::map::{parse_values, run_map, MapResult, MapSpec, DEFAULT_MAP_MESH_SIZE};
use manta_studies::dome::DomeCell;
use manta_studies::StudyError;

use crate::dome::{set, with_default};
use serde::Serialize;

/// Default output directory.
const DEFAULT_OUT: &str = "out/dome_map";

/// Help of `--mesh-size`: the map's default and the coarser mesh of `manta dome`.
fn mesh_size_help() -> String {
    format!(
        "Element size on the dome (mm); maps default to a coarser mesh than `manta dome` ({}) \
         [default: {DEFAULT_MAP_MESH_SIZE}]",
        DomeCell::default().mesh_size
    )
}

/// Flags of `manta dome map`.
#[derive(clap::Args, Clone, Debug)]
pub struct MapArgs {
    /// Dome heights h (mm): `start:stop:step` (inclusive) or a comma list.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "LIST",
        default_value = "1.5:7:0.5"
    )]
    pub heights: String,
    /// Thicknesses t (mm): `start:stop:step` (inclusive) or a comma list.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "LIST",
        default_value = "0.5:1.0:0.25"
    )]
    pub thicknesses: String,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Dome base radius R (mm)", DomeCell::default().radius))]
    pub radius: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Unit-cell side UC (mm)", DomeCell::default().cell))]
    pub cell: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM", help = mesh_size_help())]
    pub mesh_size: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "NU",
        help = with_default("Poisson's ratio nu, -1 < nu < 0.5", DomeCell::default().poisson))]
    pub poisson: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MPA",
        help = with_default("Young's modulus E (MPa)", DomeCell::default().youngs))]
    pub youngs: Option<f64>,
    /// Worker threads (points computed at once) [default: available cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[arg(long, value_name = "DIR",
        help = with_default("Output directory; an existing map there is resumed", DEFAULT_OUT))]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON on stdout (and nothing else on stdout).
    #[arg(long)]
    pub json: bool,
    #[arg(long, help = format!(
        "Run even when a point's mesh is estimated above {} nodes", crate::cost::NODE_LIMIT))]
    pub force: bool,
    /// No progress bar.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

#[derive(Serialize)]
struct Summary<'a> {
    points: usize,
    computed: usize,
    resumed: usize,
    counts: &'a std::collections::BTreeMap<String, usize>,
    wall_s: f64,
    mesh_size_mm: f64,
    threads: usize,
    out: &'a std::path::Path,
    files: &'a [PathBuf],
}

fn values(flag: &str, s: &str) -> Result<Vec<f64>> {
    parse_values(s).map_err(|e| {
        anyhow!(
            "invalid --{flag} '{}': {}",
            manta_output::shorten(s),
            manta_output::shorten(&e)
        )
    })
}

/// Refuses a map any of whose (valid) points is estimated above the node limit.
fn check_cost(spec: &MapSpec, force: bool) -> Result<()> {
    for c in spec.cells() {
        if c.validate(false).is_ok() {
            crate::cost::check_cell(&c, false, force)?;
        }
    }
    Ok(())
}

/// `manta dome map`.
pub fn run(args: &MapArgs) -> Result<i32> {
    let heights = values("heights", &args.heights)?;
    let thicknesses = values("thicknesses", &args.thicknesses)?;
    if args.threads == Some(0) {
        return Err(anyhow!("invalid --threads 0: expected at least 1"));
    }
    let mut spec = MapSpec::new(heights, thicknesses);
    if let Some(r) = args.radius {
        spec.radius = r;
        spec.base.radius = r;
    }
    if let Some(c) = args.cell {
        spec.cell = c;
        spec.base.cell = c;
    }
    set(&mut spec.base.mesh_size, args.mesh_size);
    set(&mut spec.base.poisson, args.poisson);
    set(&mut spec.base.youngs, args.youngs);
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    spec.validate().map_err(|e| anyhow!("{e}"))?;
    check_cost(&spec, args.force)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let dir = crate::outdir::open_resumable(&out)?;

    let bar = crate::progress::counter(
        args.quiet || args.json,
        0,
        "{bar:40} {pos}/{len} points [{elapsed}, eta {eta}]",
    );
    bar.enable_steady_tick(Duration::from_millis(250));
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = run_map(&spec, dir.path(), &progress, threads);
    bar.finish_and_clear();
    let r: MapResult = match result {
        Ok(r) => r,
        // a user error (bad value, infeasible shared parameter): exit 2 through main
        Err(e @ (StudyError::Invalid(_) | StudyError::Design(_))) => return Err(anyhow!("{e}")),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(1);
        }
    };
    if let Some(reason) = all_invalid(&r) {
        return Err(anyhow!(
            "every point of the map is invalid (rows kept in {}); the first: {reason}",
            out.join("map.csv").display()
        ));
    }
    let summary = Summary {
        points: r.points.len(),
        computed: r.computed,
        resumed: r.resumed,
        counts: &r.counts,
        wall_s: r.wall_s,
        mesh_size_mm: spec.base.mesh_size,
        threads,
        out: &out,
        files: &r.files,
    };
    if args.json {
        println!("{}", manta_output::to_json_pretty(&summary));
        return Ok(0);
    }
    println!(
        "{} points ({} computed, {} resumed from {}), mesh size {} mm, {} threads, {:.1} s",
        summary.points,
        r.computed,
        r.resumed,
        out.join("map.csv").display(),
        spec.base.mesh_size,
        threads,
        r.wall_s
    );
    for (class, n) in &r.counts {
        println!("  {class:<12} {n}");
    }
    let early = r.points.iter().filter(|p| p.ended_early()).count();
    if early > 0 {
        println!(
            "note: the indentation path ended early at {early} point(s) (see the termination \
             column); their class rests on the path up to there"
        );
    }
    println!("\nfiles written to {}:", out.display());
    for f in &r.files {
        println!("  {}", f.display());
    }
    Ok(0)
}

/// The reason of the first point when every point of `r` is `invalid`.
fn all_invalid(r: &MapResult) -> Option<String> {
    let first = r.points.first()?;
    r.points
        .iter()
        .all(|p| p.classification == "invalid")
        .then(|| {
            format!(
                "h = {} mm, t = {} mm: {}",
                first.height_mm, first.thickness_mm, first.termination
            )
        })
}
