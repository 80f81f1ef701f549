//! `manta row`: the row actuator (flags → [`RowDesign`] and [`RowOptions`] → study → files,
//! table or JSON).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use manta_studies::protocols::RiseControl;
use manta_studies::row::{self, write_row, RowDesign, RowOptions, RowSummary};
use manta_studies::StudyError;
use serde::Deserialize;

use crate::dome::set;
use crate::outdir;
use crate::progress::spinner;
use crate::snap::SnapArgs;

/// Flags of `manta row`.
#[derive(clap::Args, Clone, Debug)]
pub struct RowArgs {
    /// Scenario file (TOML) with a `[row]` table of the design's fields (heights, inlets, cell,
    /// thickness, radius, chamber_radius_offset, chamber_height_offset, youngs, poisson,
    /// density, mesh_size, gravity) and optionally `study = "row"`; flags override it.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Dome height of each cell from the root (mm), comma separated; `6.5x5` repeats a value.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    heights: Option<Vec<String>>,
    /// Inlet of each cell's chamber, comma separated (default: all on inlet 0).
    #[arg(long, value_delimiter = ',')]
    inlets: Option<Vec<usize>>,
    /// Inlets to actuate, comma separated (default: all).
    #[arg(long, value_delimiter = ',')]
    actuate: Option<Vec<usize>>,
    /// Cell size UC (mm).
    #[arg(long, allow_hyphen_values = true)]
    cell: Option<f64>,
    /// Sheet and dome thickness t (mm).
    #[arg(long, allow_hyphen_values = true)]
    thickness: Option<f64>,
    /// Dome base radius R (mm).
    #[arg(long, allow_hyphen_values = true)]
    radius: Option<f64>,
    /// Young's modulus E (MPa).
    #[arg(long, allow_hyphen_values = true)]
    youngs: Option<f64>,
    /// Poisson's ratio.
    #[arg(long, allow_hyphen_values = true)]
    poisson: Option<f64>,
    /// Element size on the domes and the sheet (mm).
    #[arg(long, allow_hyphen_values = true)]
    mesh_size: Option<f64>,
    /// Gravity along -z (row horizontal; TPU 95A density).
    #[arg(long)]
    gravity: bool,
    /// Nominal pressure step (kPa).
    #[arg(long, allow_hyphen_values = true)]
    pressure_step: Option<f64>,
    /// Highest pressure (kPa) if not every dome has inverted before.
    #[arg(long, allow_hyphen_values = true)]
    max_pressure: Option<f64>,
    /// How the chambers are filled: volume (a syringe, follows every snap) or pressure (a
    /// regulator: snapping domes jump).
    #[arg(long, value_enum)]
    control: Option<ControlArg>,
    #[command(flatten)]
    snap: SnapArgs,
    /// Write the design as a printable solid (binary STL, mm; one closed shell of thickness
    /// t per part: the sheet with its domes, each chamber) at --mesh-size and exit.
    #[arg(long, value_name = "FILE.stl")]
    stl: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out/row")]
    out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ControlArg {
    Volume,
    Pressure,
}

/// `6.5,6.5,3.2` or `6.5x3,3.2x2`.
pub(crate) fn parse_heights(items: &[String]) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for item in items {
        let (value, count) = match item.split_once('x') {
            Some((v, n)) => (v, n.trim().parse::<usize>().map_err(|_| {
                anyhow!("invalid --heights item `{item}`: expected HEIGHT or HEIGHTxCOUNT (e.g. 6.5x5)")
            })?),
            None => (item.as_str(), 1),
        };
        let h: f64 = value
            .trim()
            .parse()
            .map_err(|_| anyhow!("invalid --heights item `{item}`: expected a height in mm"))?;
        if count == 0 || count > 50 {
            bail!("invalid --heights item `{item}`: the count must be 1 to 50");
        }
        out.extend(std::iter::repeat_n(h, count));
    }
    Ok(out)
}

impl RowArgs {
    /// The design and options the flags give, over the defaults.
    pub fn apply(&self) -> Result<(RowDesign, RowOptions)> {
        let mut d = match &self.scenario {
            Some(path) => read_scenario(path)?,
            None => RowDesign::default(),
        };
        if let Some(h) = &self.heights {
            d.heights = parse_heights(h)?;
        }
        if let Some(i) = &self.inlets {
            d.inlets = i.clone();
        }
        set(&mut d.cell, self.cell);
        set(&mut d.thickness, self.thickness);
        set(&mut d.radius, self.radius);
        set(&mut d.youngs, self.youngs);
        set(&mut d.poisson, self.poisson);
        set(&mut d.mesh_size, self.mesh_size);
        d.gravity |= self.gravity;
        let mut o = RowOptions::default();
        set(&mut o.inflation.step_kpa, self.pressure_step);
        set(&mut o.inflation.max_pressure_kpa, self.max_pressure);
        if let Some(c) = self.control {
            o.inflation.control = match c {
                ControlArg::Volume => RiseControl::Volume,
                ControlArg::Pressure => RiseControl::Pressure,
            };
        }
        o.inflation.snap = self.snap.model()?;
        if let Some(a) = &self.actuate {
            o.actuate = a.clone();
        }
        d.validate().map_err(|e| anyhow!("{e}"))?;
        o.inflation.validate().map_err(|e| anyhow!("{e}"))?;
        let inlets = d.inlet_ids();
        if let Some(bad) = o.actuate.iter().find(|a| !inlets.contains(a)) {
            bail!("invalid --actuate {bad}: expected one of the row's inlets {inlets:?}");
        }
        Ok((d, o))
    }
}

/// Top level of a row scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RowScenario {
    study: Option<String>,
    #[serde(default)]
    row: RowDesign,
}

fn read_scenario(path: &Path) -> Result<RowDesign> {
    crate::dome::read_study_table(path, "row", |s: RowScenario| (s.study, s.row))
}

fn print_table(s: &RowSummary) {
    println!(
        "row of {} cells, heights {:?} mm: {:?}",
        s.heights_mm.len(),
        s.heights_mm,
        s.classification
    );
    for (d, p) in s.inversion_domes.iter().zip(&s.inversion_pressures_kpa) {
        println!("  dome {} inverted at {p:.2} kPa", d + 1);
    }
    println!(
        "{:>6} {:>12} {:>10} {:>12} {:>11} {:>7}  inverted",
        "state", "from(kPa)", "tip(mm)", "curv(1/mm)", "energy(mJ)", "stable"
    );
    for (k, st) in s.states.iter().enumerate() {
        let inv = crate::dome::inverted_marks(&st.inverted);
        println!(
            "{:>6} {:>12.2} {:>10.3} {:>12.5} {:>11.3} {:>7}  {inv}",
            k + 1,
            st.from_pressure_kpa,
            st.tip_displacement_mm,
            st.curvature_per_mm,
            st.strain_energy_mj,
            st.stable
        );
    }
    for n in s.notes {
        println!("note: {n}");
    }
    for f in s.failures {
        println!("failed: {f}");
    }
    println!(
        "{} DOFs, {} factorisations, {:.1} s; {}",
        s.dofs,
        s.factorizations,
        s.wall_s,
        crate::snap::describe(s.snap)
    );
}

/// Runs `manta row`.
pub fn run(args: &RowArgs) -> Result<i32> {
    let (design, opts) = args.apply()?;
    if let Some(path) = &args.stl {
        return crate::stl::export(&design.setup(), path, args.json);
    }
    let dir = outdir::open(&args.out)?;
    let bar = spinner(args.quiet || args.json);
    bar.set_message(format!(
        "row of {} cells: inflating, holding, venting",
        design.heights.len()
    ));
    let result = row::run(&design, &opts);
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e @ StudyError::Invalid(_)) => return Err(outdir::abandon(dir, anyhow!("{e}"))),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(outdir::finish(dir, 1));
        }
    };
    if let Err(e) = write_row(&result, dir.path()) {
        eprintln!("error: writing results: {e}");
        return Ok(outdir::finish(dir, 1));
    }
    let summary = RowSummary::of(&result);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(&summary);
    }
    // exit 1 where a vent failed or the class could not be decided (the files are kept)
    let code = if result.inflation.failures.is_empty()
        && result.classification != row::RowClass::Inconclusive
    {
        0
    } else {
        1
    };
    Ok(outdir::finish(dir, code))
}
