//! `manta dome dynamic`: snap dynamics of the pneumatic dome cell (pressure pulse, hold,
//! venting, ring-down) or the strongly dissipative quasi-static mode; CSV time histories, PNG
//! plots, a ParaView animation and a JSON summary ([`manta_studies::dome::dynamic_report`]).

use std::path::PathBuf;

use anyhow::{Context, Result};
use manta_dynamics::scheme::DEFAULT_RHO_INF;
use manta_dynamics::Scheme;
use manta_output::OutputDir;
use manta_studies::dome::dynamic::{
    self, DynamicDomeOptions, DynamicDomeResult, MassKind, Protocol,
};
use manta_studies::dome::dynamic_report::{self, DynamicSummary};
use manta_studies::dome::DomeCell;

use crate::dome::{value_name, with_default, DomeFlags};

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SchemeArg {
    /// Energy-consistent midpoint (discrete gradient): the audit closes to the Newton tolerance.
    EnergyConsistent,
    /// Generalized-alpha with --rho-inf.
    Alpha,
    /// Newmark average acceleration (trapezoidal).
    Newmark,
}

impl From<Scheme> for SchemeArg {
    fn from(s: Scheme) -> Self {
        match s {
            Scheme::EnergyConsistent => SchemeArg::EnergyConsistent,
            Scheme::GeneralizedAlpha { .. } => SchemeArg::Alpha,
            Scheme::Newmark { .. } => SchemeArg::Newmark,
        }
    }
}

/// The scheme `--scheme` and `--rho-inf` select over `default` (`--rho-inf` alone selects
/// generalized-alpha).
pub(crate) fn scheme_of(
    scheme: Option<SchemeArg>,
    rho_inf: Option<f64>,
    default: Scheme,
) -> Scheme {
    match (scheme, rho_inf) {
        (Some(SchemeArg::EnergyConsistent), _) => Scheme::EnergyConsistent,
        (Some(SchemeArg::Alpha), r) => Scheme::GeneralizedAlpha {
            rho_inf: r.unwrap_or(DEFAULT_RHO_INF),
        },
        (Some(SchemeArg::Newmark), _) => Scheme::Newmark {
            beta: 0.25,
            gamma: 0.5,
        },
        (None, Some(r)) => Scheme::GeneralizedAlpha { rho_inf: r },
        (None, None) => default,
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MassArg {
    Lumped,
    Consistent,
}

impl MassArg {
    pub fn kind(self) -> MassKind {
        match self {
            MassArg::Lumped => MassKind::Lumped,
            MassArg::Consistent => MassKind::Consistent,
        }
    }
}

impl From<MassKind> for MassArg {
    fn from(m: MassKind) -> Self {
        match m {
            MassKind::Lumped => MassArg::Lumped,
            MassKind::Consistent => MassArg::Consistent,
        }
    }
}

/// Default output directory.
const DEFAULT_OUT: &str = "out/dome-dynamic";

fn defaults() -> DynamicDomeOptions {
    DynamicDomeOptions::default()
}

pub(crate) fn tolerance_default() -> String {
    defaults()
        .adaptive_tolerance_mm
        .map_or("none (fixed steps)".into(), |t| t.to_string())
}

/// Flags of `manta dome dynamic`; every option left out keeps the default
/// (`DynamicDomeOptions::default()`, or the `--config` file's value).
#[derive(clap::Args, Clone, Debug)]
pub struct DynamicArgs {
    #[command(flatten)]
    cell: DomeFlags,
    /// Peak pulse pressure (kPa); default: --pulse-factor x the static inversion pressure.
    #[arg(long, allow_hyphen_values = true, value_name = "KPA")]
    pulse_pressure: Option<f64>,
    #[arg(long, allow_hyphen_values = true,
        help = with_default("Peak pressure as a multiple of the static inversion pressure", defaults().pulse_factor))]
    pulse_factor: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "S",
        help = with_default("Rise time of the pulse (s)", defaults().rise_s))]
    rise: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "S",
        help = with_default("Venting time (s)", defaults().vent_s))]
    vent: Option<f64>,
    #[arg(long, allow_hyphen_values = true,
        help = with_default("Rayleigh damping ratio at f1 and 10 f1", defaults().damping_ratio))]
    damping: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "SECONDS",
        help = with_default("Relaxation time of the objective Kelvin–Voigt viscous material (s), in \
            addition to the Rayleigh damping; damping ratio tau omega / 2 per mode; 0: none",
            defaults().viscous_tau_s))]
    viscous_tau: Option<f64>,
    #[arg(long, value_enum,
        help = with_default("Integrator", value_name(SchemeArg::from(defaults().scheme))))]
    scheme: Option<SchemeArg>,
    #[arg(long, allow_hyphen_values = true,
        help = with_default("Spectral radius at infinity of generalized-alpha, 0..1", DEFAULT_RHO_INF))]
    rho_inf: Option<f64>,
    #[arg(long, value_enum,
        help = with_default("Mass matrix", value_name(MassArg::from(defaults().mass))))]
    mass: Option<MassArg>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Local error tolerance of the adaptive steps (mm)", tolerance_default()))]
    tolerance: Option<f64>,
    /// Fixed steps of this fraction of the lowest period instead of adaptive steps.
    #[arg(long, allow_hyphen_values = true)]
    fixed_step_fraction: Option<f64>,
    /// Strongly dissipative quasi-static mode (slow ramp up and down, rho_inf = 0, heavy mass
    /// damping) instead of the pulse.
    #[arg(long)]
    quasi_static: bool,
    /// Scenario file (TOML) with a `[dome]` table (cell) and a `[dynamic]` table (options);
    /// flags override it.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    #[arg(long, value_name = "DIR", help = with_default("Output directory", DEFAULT_OUT))]
    out: Option<PathBuf>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress indicator.
    #[arg(long)]
    quiet: bool,
}

#[derive(serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Config {
    #[serde(default)]
    dome: DomeCell,
    #[serde(default)]
    dynamic: DynamicDomeOptions,
}

/// `manta dome dynamic`: flags and `--config` to options, the run, its files, the summary
/// (table or `--json`); exit code 1 when the run records a failure.
pub fn run(args: &DynamicArgs) -> Result<i32> {
    let cfg = read_config(args.config.as_ref())?;
    let cell = args.cell.apply(cfg.dome);
    let o = options(args, cfg.dynamic);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    // everything that needs no computation before the output directory, that before the run
    o.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
    cell.validate(true).map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::cost::check_cell(&cell, true, args.cell.force)?;
    let dir = crate::outdir::open(&out)?;
    let bar = crate::progress::spinner(args.quiet || args.json);
    bar.set_message(format!("dome dynamic, h = {} mm", cell.height));
    let result = dynamic::run(&cell, &o).map_err(|e| anyhow::anyhow!("{e}"));
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e) => return Err(crate::outdir::abandon(dir, e)),
    };
    let json = match write_files(&result, &cell, &dir) {
        Ok(j) => j,
        Err(e) => return Err(crate::outdir::abandon(dir, e)),
    };
    if args.json {
        println!("{json}");
    } else {
        print_summary(&result, &cell);
        println!("files written to {}", out.display());
    }
    Ok(crate::outdir::finish(
        dir,
        if result.failure.is_some() { 1 } else { 0 },
    ))
}

/// The `--config` file's cell and options, or the defaults without one.
fn read_config(path: Option<&PathBuf>) -> Result<Config> {
    Ok(match path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?
        }
        None => Config::default(),
    })
}

/// The options of the run: `base` (the defaults or the `--config` file's) with the flags given
/// on top.
fn options(args: &DynamicArgs, base: DynamicDomeOptions) -> DynamicDomeOptions {
    let mut o = base;
    if args.pulse_pressure.is_some() {
        o.pulse_pressure_kpa = args.pulse_pressure;
    }
    if let Some(v) = args.pulse_factor {
        o.pulse_factor = v;
    }
    if let Some(v) = args.rise {
        o.rise_s = v;
    }
    if let Some(v) = args.vent {
        o.vent_s = v;
    }
    if let Some(v) = args.damping {
        o.damping_ratio = v;
    }
    if let Some(v) = args.viscous_tau {
        o.viscous_tau_s = v;
    }
    o.scheme = scheme_of(args.scheme, args.rho_inf, o.scheme);
    if let Some(m) = args.mass {
        o.mass = m.kind();
    }
    if let Some(t) = args.tolerance {
        o.adaptive_tolerance_mm = Some(t);
    }
    if let Some(f) = args.fixed_step_fraction {
        o.adaptive_tolerance_mm = None;
        o.step_fraction = f;
    }
    if args.quasi_static {
        o.protocol = Protocol::QuasiStatic;
    }
    o
}

/// Writes the result files and `summary.json` into the staging directory `dir`; returns the
/// summary's JSON text.
fn write_files(result: &DynamicDomeResult, cell: &DomeCell, dir: &OutputDir) -> Result<String> {
    let files = dynamic_report::write_outputs(result, cell, dir.path())?;
    let files = files
        .iter()
        .map(|f| dir.final_path(f).display().to_string())
        .collect();
    let summary = DynamicSummary::new(result, cell, files);
    Ok(dynamic_report::write_summary(&summary, dir.path())?)
}

/// Prints the human summary of `result` on `cell`.
fn print_summary(result: &DynamicDomeResult, cell: &DomeCell) {
    let f = |v: Option<f64>, unit: &str| v.map(|x| format!("{x:.4e} {unit}")).unwrap_or("-".into());
    println!(
        "dome dynamic (h = {} mm, t = {} mm, {:?})",
        cell.height, cell.thickness, result.protocol
    );
    println!("  scheme                 {}", result.scheme);
    println!(
        "  first frequency        {:.1} Hz (flat state)",
        result.first_frequency_hz
    );
    println!(
        "  Rayleigh alpha, beta   {:.4e} 1/s, {:.4e} s",
        result.rayleigh.alpha, result.rayleigh.beta
    );
    if result.viscous_tau_s > 0.0 {
        println!(
            "  Kelvin-Voigt tau       {:.4e} s (dissipated {:.4e} mJ)",
            result.viscous_tau_s, result.viscous_dissipated_mj
        );
    }
    println!(
        "  static inversion       {}",
        f(result.static_inversion_pressure_kpa, "kPa")
    );
    println!(
        "  peak pressure          {:.3} kPa",
        result.peak_pressure_kpa
    );
    println!("  snap time              {}", f(result.snap_time_s, "s"));
    println!(
        "  snap duration          {}",
        f(result.snap_duration_s, "s")
    );
    println!(
        "  snap pressure          {}",
        f(result.snap_pressure_kpa, "kPa")
    );
    println!(
        "  snap-back pressure     {}",
        f(result.snap_back_pressure_kpa, "kPa")
    );
    println!(
        "  peak apex velocity     {:.4e} mm/s",
        result.peak_apex_velocity_mm_s
    );
    println!(
        "  ringing                {} , damping ratio {}",
        f(result.ringing_frequency_hz, "Hz"),
        result
            .ringing_damping_ratio
            .map(|z| format!("{z:.4}"))
            .unwrap_or("-".into())
    );
    println!(
        "  final state            {} (apex {:.4} mm down)",
        result.final_state, result.final_apex_displacement_mm
    );
    println!(
        "  energy balance error   {:.3e} (work {:.4e} mJ, dissipated {:.4e} mJ)",
        result.energy_balance_error, result.external_work_mj, result.dissipated_mj
    );
    println!(
        "  steps                  {} ({} rejected, {} cuts, {} Newton iterations), {} DOFs",
        result.steps,
        result.rejected_steps,
        result.step_cuts,
        result.newton_iterations,
        result.dofs
    );
    println!(
        "  wall                   {:.2} s ({:.1} steps/s)",
        result.wall_s, result.steps_per_second
    );
    if let Some(fl) = &result.failure {
        println!("  FAILURE                {fl}");
    }
}
