//! `manta actuator`: the combined bistable + metastable actuator (flags → [`ActuatorDesign`]
//! and [`ActuatorOptions`] → study → files, table or JSON).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use manta_studies::actuator::{
    self, write_actuator, ActuatorDesign, ActuatorOptions, ActuatorSummary, SetPoint,
};
use manta_studies::StudyError;
use serde::Deserialize;

use crate::dome::set;
use crate::outdir;
use crate::progress::spinner;
use crate::pulse::PulseArgs;
use crate::row::parse_heights;

/// Flags of `manta actuator`.
#[derive(clap::Args, Clone, Debug)]
pub struct ActuatorArgs {
    /// Scenario file (TOML) with an `[actuator]` table of the design's fields
    /// (bistable_heights, metastable_heights, cell, thickness, radius, chamber_radius_offset,
    /// chamber_height_offset, youngs, poisson, density, mesh_size, gravity) and optionally
    /// `study = "actuator"`; flags override it.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Dome heights of the bistable row from the root (mm), comma separated; `6.5x3,7.5x2`
    /// repeats values.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    bistable_heights: Option<Vec<String>>,
    /// Dome heights of the metastable row from the root (mm), as many as the bistable row's.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    metastable_heights: Option<Vec<String>>,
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
    /// Gravity along -z (strip horizontal; TPU 95A density).
    #[arg(long)]
    gravity: bool,
    /// Set points to burst about, comma separated.
    #[arg(long, value_delimiter = ',', value_enum)]
    set_points: Option<Vec<SetPointArg>>,
    #[command(flatten)]
    pulse: PulseArgs,
    /// Set points locked and burst at the same time, each on its own thread (0: one per
    /// core); the results do not depend on it.
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Output directory.
    #[arg(long, default_value = "out/actuator")]
    out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum SetPointArg {
    Flat,
    Curved,
}

impl ActuatorArgs {
    /// The design and options the flags give, over the defaults.
    pub fn apply(&self) -> Result<(ActuatorDesign, ActuatorOptions)> {
        let mut d = match &self.scenario {
            Some(path) => read_scenario(path)?,
            None => ActuatorDesign::default(),
        };
        if let Some(h) = &self.bistable_heights {
            d.bistable_heights = parse_heights(h)?;
        }
        if let Some(h) = &self.metastable_heights {
            d.metastable_heights = parse_heights(h)?;
        }
        set(&mut d.cell, self.cell);
        set(&mut d.thickness, self.thickness);
        set(&mut d.radius, self.radius);
        set(&mut d.youngs, self.youngs);
        set(&mut d.poisson, self.poisson);
        set(&mut d.mesh_size, self.mesh_size);
        d.gravity |= self.gravity;
        let mut o = ActuatorOptions {
            jobs: self.jobs,
            ..ActuatorOptions::default()
        };
        if let Some(s) = &self.set_points {
            o.set_points = s
                .iter()
                .map(|s| match s {
                    SetPointArg::Flat => SetPoint::Flat,
                    SetPointArg::Curved => SetPoint::Curved,
                })
                .collect();
        }
        self.pulse.apply(&mut o.burst);
        d.validate().map_err(|e| anyhow!("{e}"))?;
        o.validate().map_err(|e| anyhow!("{e}"))?;
        Ok((d, o))
    }
}

/// Top level of an actuator scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorScenario {
    study: Option<String>,
    #[serde(default)]
    actuator: ActuatorDesign,
}

fn read_scenario(path: &Path) -> Result<ActuatorDesign> {
    crate::dome::read_study_table(path, "actuator", |s: ActuatorScenario| {
        (s.study, s.actuator)
    })
}

fn print_table(s: &ActuatorSummary) {
    println!(
        "actuator: bistable row {:?} mm, metastable row {:?} mm",
        s.bistable_heights_mm, s.metastable_heights_mm
    );
    println!(
        "{:>8} {:>10} {:>10} {:>11} {:>11} {:>8} {:>9}  rest state",
        "set", "tip(mm)", "pulse(kPa)", "ampl(mm)", "return(mm)", "returns", "f1(Hz)"
    );
    for r in s.set_points {
        let rest = r
            .final_inverted
            .as_deref()
            .map_or("-".to_string(), crate::dome::inverted_marks);
        println!(
            "{:>8} {:>10.3} {:>10.2} {:>11.3} {:>11} {:>8} {:>9.2}  {rest}",
            r.name,
            r.tip_displacement_mm,
            r.pulse_pressure_kpa,
            r.burst_amplitude_mm,
            r.return_error_mm.map_or("-".into(), |e| format!("{e:.4}")),
            r.returns_to_set_point,
            r.first_frequency_hz
        );
        if let Some(f) = &r.failure {
            println!("failed ({}): {f}", r.name);
        }
    }
    for n in s.notes {
        println!("note: {n}");
    }
    for f in s.failures {
        println!("failed: {f}");
    }
    println!(
        "energy balance error {:.2e}; {} DOFs, {} factorisations, {:.1} s",
        s.energy_balance_error, s.dofs, s.factorizations, s.wall_s
    );
}

/// Runs `manta actuator`.
pub fn run(args: &ActuatorArgs) -> Result<i32> {
    let (design, opts) = args.apply()?;
    let dir = outdir::open(&args.out)?;
    let bar = spinner(args.quiet || args.json);
    bar.set_message(format!(
        "actuator of 2 x {} cells: locking and bursting",
        design.cells()
    ));
    let result = actuator::run(&design, &opts, &|m: &str| bar.set_message(m.to_string()));
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e @ StudyError::Invalid(_)) => return Err(outdir::abandon(dir, anyhow!("{e}"))),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(outdir::finish(dir, 1));
        }
    };
    let damping = opts.burst.schedule.damping_ratio;
    if let Err(e) = write_actuator(&result, damping, dir.path()) {
        eprintln!("error: writing results: {e}");
        return Ok(outdir::finish(dir, 1));
    }
    let summary = ActuatorSummary::of(&result, damping);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(&summary);
    }
    let failed = !result.failures.is_empty() || result.runs.iter().any(|r| r.failure.is_some());
    Ok(outdir::finish(dir, if failed { 1 } else { 0 }))
}
