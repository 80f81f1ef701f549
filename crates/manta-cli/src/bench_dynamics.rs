//! `manta bench dynamics`: adaptive against fixed time steps on the dome-cell pulse.
//!
//! One fixed protocol for every run (the pulse of `manta dome dynamic` with the hold ending at
//! a fixed time, so that the vent starts at the same time in every run): rise `--rise`, hold to
//! `rise + --hold`, vent `--vent`, ring-down `--ring-periods` periods of the flat-state f1. The
//! peak pressure is 1.5 x the static inversion pressure (computed once). A reference run with
//! a very small fixed step (`--reference-steps` per period of f1) is compared with the adaptive
//! run and fixed-step runs at `--steps-per-period`. Errors against the reference:
//!
//! * snap time (the apex passes the sheet plane), s;
//! * apex displacement at the end of the run, mm;
//! * apex history: `max_t |x(t) - x_ref(t)|` over the whole run (L-infinity in time, the
//!   reference linearly interpolated at the run's step times), mm.
//!
//! The fixed step that matches the adaptive run's history error is interpolated log-log
//! between the bracketing fixed runs; the saving factor is its step count over the adaptive
//! run's attempted steps (accepted + rejected). Wall times are those of the whole run
//! (modes included) on whatever else the machine is doing: compare them as ratios.

use anyhow::{bail, Result};
use manta_dynamics::History;
use manta_studies::dome::dynamic::{self, DynamicDomeOptions, DynamicDomeResult};
use manta_studies::dome::DomeCell;
use serde::Serialize;

use crate::dome::{with_default, DomeFlags};
use crate::dome_dynamic::tolerance_default;

/// Flags of `manta bench dynamics`.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchDynamicsArgs {
    #[command(flatten)]
    cell: DomeFlags,
    /// Steps per period of f1 of the fixed-step runs.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', default_values_t = vec![20.0, 40.0, 80.0, 160.0])]
    steps_per_period: Vec<f64>,
    /// Steps per period of the reference run.
    #[arg(long, allow_hyphen_values = true, default_value_t = 400.0)]
    reference_steps: f64,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Local error tolerance of the adaptive run (mm)", tolerance_default()))]
    tolerance: Option<f64>,
    /// Rise time of the pulse (s).
    #[arg(long, allow_hyphen_values = true, default_value_t = DynamicDomeOptions::default().rise_s)]
    rise: f64,
    /// Hold time at the peak pressure (s).
    #[arg(long, allow_hyphen_values = true, default_value_t = 2e-3)]
    hold: f64,
    /// Venting time (s).
    #[arg(long, allow_hyphen_values = true, default_value_t = DynamicDomeOptions::default().vent_s)]
    vent: f64,
    /// Ring-down after venting, in periods of f1.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    ring_periods: f64,
    /// Relaxation time of the Kelvin–Voigt viscous material (s) in every run; 0: none (the
    /// viscous force is a second element loop per Newton iteration, as in the sheet bursts).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "SECONDS",
        default_value_t = 0.0
    )]
    viscous_tau: f64,
    /// Print JSON rows instead of the table.
    #[arg(long)]
    json: bool,
}

/// One run of the benchmark.
#[derive(Serialize, Clone, Debug)]
pub struct BenchDynamicsRow {
    pub run: String,
    pub steps: usize,
    pub rejected: usize,
    /// Steps cut after a Newton divergence (fixed-step runs too: they cut and double back).
    pub cuts: usize,
    pub newton_iterations: usize,
    pub wall_s: f64,
    pub steps_per_second: f64,
    pub snap_time_s: Option<f64>,
    pub snap_time_error_s: Option<f64>,
    pub final_apex_mm: f64,
    pub final_apex_error_mm: f64,
    pub history_error_mm: f64,
    pub final_state: String,
}

fn apex_of(r: &DynamicDomeResult) -> (Vec<f64>, Vec<f64>) {
    r.history
        .iter()
        .map(|s| (s.time_s, s.apex_displacement_mm))
        .unzip()
}

/// `manta bench dynamics`: the reference, adaptive and fixed-step runs, their errors against
/// the reference (table or `--json`) and the adaptive run's saving in steps.
pub fn run(args: &BenchDynamicsArgs) -> Result<i32> {
    check_args(args)?;
    let cell = args.cell.apply(DomeCell {
        mesh_size: 1.6,
        height: 3.2,
        ..DomeCell::default()
    });
    // the static inversion pressure once
    let mesh = cell.mesh(true)?;
    let mut model = cell.pneumatic_model(&mesh, None)?;
    let p_inv = dynamic::static_inversion_pressure(&cell, &mut model, mesh.apex_nodes[0], 2000.0)?
        .ok_or_else(|| anyhow::anyhow!("no inversion pressure found on the static path"))?;
    let defaults = DynamicDomeOptions::default();
    let Some(tolerance) = args.tolerance.or(defaults.adaptive_tolerance_mm) else {
        bail!("invalid --tolerance: give one (the default dynamic options use fixed steps)");
    };
    let base = DynamicDomeOptions {
        pulse_pressure_kpa: Some(defaults.pulse_factor * p_inv),
        rise_s: args.rise,
        vent_s: args.vent,
        // the hold ends at the same time in every run
        settle_periods: 1e9,
        max_hold_s: args.hold,
        ring_periods: args.ring_periods,
        viscous_tau_s: args.viscous_tau,
        frames: 1,
        ..DynamicDomeOptions::default()
    };
    let (reference, runs) = run_all(args, &cell, &base, tolerance)?;
    let against = Reference::new(&reference);
    let mut rows = vec![against.row(
        &format!("reference, fixed T1/{}", args.reference_steps),
        &reference,
    )];
    rows.extend(runs.iter().map(|(l, r)| against.row(l, r)));
    if args.json {
        println!("{}", manta_output::to_json_pretty(&rows));
        return Ok(0);
    }
    print_table(args, &cell, &reference, p_inv, &rows);
    print_saving(&rows);
    Ok(0)
}

/// Rejects `--steps-per-period` and `--reference-steps` values the benchmark cannot use.
fn check_args(args: &BenchDynamicsArgs) -> Result<()> {
    if args.steps_per_period.is_empty()
        || args
            .steps_per_period
            .iter()
            .any(|&s| !(s.is_finite() && s >= 4.0))
    {
        bail!("invalid --steps-per-period: every value must be >= 4");
    }
    if !(args.reference_steps.is_finite()
        && args
            .steps_per_period
            .iter()
            .all(|&s| s < args.reference_steps))
    {
        bail!(
            "invalid --reference-steps = {}: must exceed every --steps-per-period value",
            args.reference_steps
        );
    }
    Ok(())
}

/// Runs the reference, then the adaptive run and the fixed-step runs (labelled, in that
/// order) on `base`; a run that records a failure is an error.
fn run_all(
    args: &BenchDynamicsArgs,
    cell: &DomeCell,
    base: &DynamicDomeOptions,
    tolerance: f64,
) -> Result<(DynamicDomeResult, Vec<(String, DynamicDomeResult)>)> {
    let run_with = |label: String, o: DynamicDomeOptions| -> Result<(String, DynamicDomeResult)> {
        eprintln!("bench dynamics: {label} ...");
        let r = dynamic::run(cell, &o)?;
        if let Some(f) = &r.failure {
            bail!("{label}: {f}");
        }
        Ok((label, r))
    };
    let fixed = |spp: f64| DynamicDomeOptions {
        adaptive_tolerance_mm: None,
        step_fraction: 1.0 / spp,
        ..base.clone()
    };
    let (_, reference) = run_with(
        format!("reference, fixed T1/{}", args.reference_steps),
        fixed(args.reference_steps),
    )?;
    let mut runs = vec![run_with(
        format!("adaptive, tol {tolerance:.0e} mm"),
        DynamicDomeOptions {
            adaptive_tolerance_mm: Some(tolerance),
            ..base.clone()
        },
    )?];
    for &spp in &args.steps_per_period {
        runs.push(run_with(format!("fixed T1/{spp}"), fixed(spp))?);
    }
    Ok((reference, runs))
}

/// The reference run as the errors of the other runs need it.
struct Reference<'a> {
    result: &'a DynamicDomeResult,
    /// The reference apex history, linearly interpolated between its steps.
    apex: History,
    final_apex_mm: f64,
}

impl<'a> Reference<'a> {
    fn new(result: &'a DynamicDomeResult) -> Self {
        let (tr, xr) = apex_of(result);
        Reference {
            result,
            apex: History::Table {
                points: tr.into_iter().zip(xr.iter().copied()).collect(),
            },
            final_apex_mm: xr.last().copied().unwrap_or(0.0),
        }
    }

    /// The row of run `r` named `label`, with its errors against the reference.
    fn row(&self, label: &str, r: &DynamicDomeResult) -> BenchDynamicsRow {
        let (t, x) = apex_of(r);
        let history_error = t
            .iter()
            .zip(&x)
            .map(|(&ti, &xi)| (xi - self.apex.value(ti)).abs())
            .fold(0.0, f64::max);
        let final_apex = x.last().copied().unwrap_or(0.0);
        BenchDynamicsRow {
            run: label.to_string(),
            steps: r.steps,
            rejected: r.rejected_steps,
            cuts: r.step_cuts,
            newton_iterations: r.newton_iterations,
            wall_s: r.wall_s,
            steps_per_second: r.steps_per_second,
            snap_time_s: r.snap_time_s,
            snap_time_error_s: r
                .snap_time_s
                .zip(self.result.snap_time_s)
                .map(|(a, b)| (a - b).abs()),
            final_apex_mm: final_apex,
            final_apex_error_mm: (final_apex - self.final_apex_mm).abs(),
            history_error_mm: history_error,
            final_state: r.final_state.clone(),
        }
    }
}

/// Prints the header (the cell, the pulse, the scheme) and one table line per run.
fn print_table(
    args: &BenchDynamicsArgs,
    cell: &DomeCell,
    reference: &DynamicDomeResult,
    p_inv: f64,
    rows: &[BenchDynamicsRow],
) {
    println!(
        "dome cell pulse: h = {} mm, t = {} mm, mesh {} mm, {} DOFs, f1 = {:.1} Hz, peak {:.2} kPa \
         (1.5 x static inversion {:.2} kPa), scheme {}, Kelvin–Voigt tau {} s",
        cell.height,
        cell.thickness,
        cell.mesh_size,
        reference.dofs,
        reference.first_frequency_hz,
        1.5 * p_inv,
        p_inv,
        reference.scheme,
        args.viscous_tau
    );
    println!(
        "errors vs the reference: snap time (s), apex at the end (mm), apex history \
         max_t |x - x_ref| (mm)"
    );
    println!(
        "{:<28} {:>7} {:>6} {:>6} {:>8} {:>9} {:>8} {:>10} {:>11} {:>10} {:>10} {:>7} {:>9}",
        "run",
        "steps",
        "rej",
        "cuts",
        "newton",
        "wall_s",
        "steps/s",
        "snap_s",
        "snap_err_s",
        "end_err",
        "hist_err",
        "wall/ad",
        "state"
    );
    let ad_wall = rows[1].wall_s;
    for r in rows {
        println!(
            "{:<28} {:>7} {:>6} {:>6} {:>8} {:>9.2} {:>8.2} {:>10} {:>11} {:>10.3e} {:>10.3e} {:>7.2} {:>9}",
            r.run,
            r.steps,
            r.rejected,
            r.cuts,
            r.newton_iterations,
            r.wall_s,
            r.steps_per_second,
            r.snap_time_s
                .map(|v| format!("{v:.5e}"))
                .unwrap_or("-".into()),
            r.snap_time_error_s
                .map(|v| format!("{v:.2e}"))
                .unwrap_or("-".into()),
            r.final_apex_error_mm,
            r.history_error_mm,
            r.wall_s / ad_wall.max(1e-12),
            r.final_state
        );
    }
}

/// Prints the fixed step count of the adaptive run's history error (interpolated log-log
/// between the bracketing fixed runs) and the adaptive run's saving factor in steps.
fn print_saving(rows: &[BenchDynamicsRow]) {
    // fixed step of the adaptive run's accuracy (log-log in history error vs steps)
    let ad = &rows[1];
    let mut fixed_rows: Vec<&BenchDynamicsRow> = rows[2..].iter().collect();
    fixed_rows.sort_by_key(|a| a.steps);
    let bracket = fixed_rows.windows(2).find(|w| {
        w[0].history_error_mm >= ad.history_error_mm && w[1].history_error_mm <= ad.history_error_mm
    });
    let attempted = (ad.steps + ad.rejected + ad.cuts) as f64;
    match bracket {
        Some(w) if w[0].history_error_mm > w[1].history_error_mm && w[1].history_error_mm > 0.0 => {
            let (e0, e1) = (w[0].history_error_mm.ln(), w[1].history_error_mm.ln());
            let (s0, s1) = ((w[0].steps as f64).ln(), (w[1].steps as f64).ln());
            let s = (s0 + (ad.history_error_mm.ln() - e0) * (s1 - s0) / (e1 - e0)).exp();
            println!(
                "fixed steps of equal history error ({:.3e} mm): {:.0} (between {} and {}); \
                 adaptive attempted {} (accepted {} + rejected {} + cut {}): saving factor {:.2} in steps",
                ad.history_error_mm,
                s,
                w[0].run,
                w[1].run,
                attempted,
                ad.steps,
                ad.rejected,
                ad.cuts,
                s / attempted
            );
        }
        _ => println!(
            "the adaptive history error {:.3e} mm is not bracketed by the fixed runs: add \
             --steps-per-period values",
            ad.history_error_mm
        ),
    }
}
