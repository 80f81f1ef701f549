//! `manta fin burst`: the fin pulsed about a set point (fin flags and burst flags →
//! [`FinDesign`] and [`FinBurstOptions`] → set point → burst → files, table or JSON).
//!
//! The set point comes from the fin study in the fin's `--out` (resumable and shared with
//! `manta fin` and `manta robot` runs of the same design there) unless the medium changes it
//! (water under gravity buoys the fin): then it is locked in the burst's own sheet. The burst's
//! files go to `OUT/burst_<set point>_<medium>`.

use anyhow::{anyhow, bail, Result};
use manta_studies::fin::burst::{build, lock, medium_changes_set_points, run_burst};
use manta_studies::fin::{write_fin_burst, FinBurst, FinBurstOptions, FinDesign, FinOptions};
use manta_studies::protocols::{Liquid, Medium};
use manta_studies::StudyError;

use crate::dome::set;
use crate::fin::{self, FinArgs};
use crate::outdir;
use crate::progress::spinner;
use crate::pulse::PulseArgs;

/// Flags of `manta fin burst`: those of `manta fin` (the design) and the burst's.
#[derive(clap::Args, Clone, Debug)]
pub struct FinBurstArgs {
    #[command(flatten)]
    fin: FinArgs,
    /// The set point: `flat` (no bistable row active), `curved` (all active) or a list of
    /// bistable rows from 1 (e.g. `1,3`).
    #[arg(long, default_value = "curved")]
    set_point: String,
    /// What the fin moves in: air (its own mass) or water (added mass, quadratic drag and,
    /// with --gravity, buoyancy; rho = 1000 kg/m^3).
    #[arg(long, value_enum, default_value = "air")]
    medium: MediumArg,
    /// Drag coefficient of the fin broadside to the flow (water).
    #[arg(long, allow_hyphen_values = true)]
    drag_coefficient: Option<f64>,
    /// Factor on strip theory's added mass rho pi c^2 / 4 per unit span (water).
    #[arg(long, allow_hyphen_values = true)]
    added_mass_coefficient: Option<f64>,
    /// The pulse's phases count in periods of the fin in air (the same valve timing in air
    /// and water), the free motion after it in periods of the fin in its medium.
    #[command(flatten)]
    pulse: PulseArgs,
    /// Trailing-edge points whose paths are recorded, evenly along the span.
    #[arg(long)]
    edge_points: Option<usize>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum MediumArg {
    Air,
    Water,
}

/// `flat` → `[]`, `curved` → every bistable row, `1,3` → `[0, 2]`.
fn parse_set_point(text: &str, bistable_rows: usize) -> Result<Vec<usize>> {
    match text.trim() {
        "flat" | "none" => return Ok(vec![]),
        "curved" => return Ok((0..bistable_rows).collect()),
        _ => {}
    }
    let mut rows = Vec::new();
    for item in text.split(',') {
        match item.trim().parse::<usize>() {
            Ok(r) if (1..=bistable_rows).contains(&r) && !rows.contains(&(r - 1)) => {
                rows.push(r - 1)
            }
            _ => bail!(
                "invalid --set-point item `{}`: expected flat, curved or distinct bistable rows \
                 1 to {bistable_rows}, comma separated",
                manta_output::shorten(item)
            ),
        }
    }
    rows.sort_unstable();
    Ok(rows)
}

impl FinBurstArgs {
    fn apply(&self) -> Result<(FinDesign, FinOptions, FinBurstOptions)> {
        if self.fin.subsets_given() {
            bail!("--subsets does not apply to a burst: give its set point with --set-point");
        }
        let (design, fin_opts) = self.fin.apply()?;
        let mut o = FinBurstOptions {
            set_point: parse_set_point(&self.set_point, design.bistable_rows)?,
            inflation: fin_opts.inflation.clone(),
            ..FinBurstOptions::default()
        };
        if let MediumArg::Water = self.medium {
            let mut liquid = Liquid::default();
            set(&mut liquid.drag_coefficient, self.drag_coefficient);
            set(
                &mut liquid.added_mass_coefficient,
                self.added_mass_coefficient,
            );
            o.medium = Medium::Water(liquid);
        } else if self.drag_coefficient.is_some() || self.added_mass_coefficient.is_some() {
            bail!("--drag-coefficient and --added-mass-coefficient need --medium water");
        }
        self.pulse.apply(&mut o.burst);
        set(&mut o.edge_points, self.edge_points);
        o.validate(&design).map_err(|e| anyhow!("{e}"))?;
        Ok((design, fin_opts, o))
    }
}

fn print_table(b: &FinBurst) {
    let sp = &b.set_point_state;
    println!(
        "fin burst about the {} set point (active rows {:?}) in {}: tip {:.2} mm, P1 {:.2} mm",
        b.set_point, sp.active_rows, b.medium, sp.tip_mm, sp.p1_mm
    );
    let show = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |x| format!("{x:.3}{unit}"));
    println!(
        "pulse {:.2} kPa (metastable inversion {}); f1 {:.2} Hz, added mass ratio {:.3}",
        b.pulse_pressure_kpa,
        show(b.metastable_inversion_pressure_kpa, " kPa"),
        b.first_frequency_hz,
        b.added_mass_ratio
    );
    println!(
        "tip amplitude {:.2} mm = {:.4} RS (RS {} mm), P1 amplitude {:.2} mm = {:.4} RS; \
         ringing {}",
        b.tip_amplitude_mm,
        b.tip_amplitude_rs,
        b.rs_mm,
        b.p1_amplitude_mm,
        b.p1_amplitude_rs,
        show(b.ringing_frequency_hz, " Hz")
    );
    println!(
        "returns to the set point: {} (rest tip - set point {}, settled {} after the vent)",
        b.returns_to_set_point,
        show(b.return_error_mm, " mm"),
        show(b.time_to_return_s, " s")
    );
    for n in &b.notes {
        println!("note: {n}");
    }
    if let Some(f) = &b.failure {
        println!("failed: {f}");
    }
    println!(
        "energy balance error {:.2e}; {} steps, {} DOFs, {} factorisations, {:.1} s",
        b.energy_balance_error, b.steps, b.dofs, b.factorizations, b.wall_s
    );
}

/// Runs `manta fin burst`.
pub fn run(args: &FinBurstArgs) -> Result<i32> {
    let (design, fin_opts, opts) = args.apply()?;
    if let Some(code) = fin::without_solving(&args.fin, &design)? {
        return Ok(code);
    }
    let name = format!(
        "burst_{}_{}",
        opts.set_point_name(design.bistable_rows),
        opts.medium.name()
    );
    let quiet = args.fin.quiet || args.fin.json;
    let mut burst_fin = build(&design, &opts).map_err(|e| anyhow!("{e}"))?;
    let set_point = if medium_changes_set_points(&design, &opts) {
        let bar = spinner(quiet);
        bar.set_message("locking the set point in water (buoyant)");
        let state = lock(&mut burst_fin, &opts);
        bar.finish_and_clear();
        match state {
            Ok(s) => s,
            Err(e @ StudyError::Invalid(_)) => return Err(anyhow!("{e}")),
            Err(e) => {
                eprintln!("error: set point: {e}");
                return Ok(1);
            }
        }
    } else {
        let subset = FinOptions {
            subsets: vec![opts.set_point.clone()],
            ..fin_opts
        };
        match fin::study(&args.fin, &design, &subset)? {
            Ok((mut result, _)) => result.states.remove(0),
            Err(code) => return Ok(code),
        }
    };
    let dir = outdir::open(&args.fin.out.join(&name))?;
    let bar = spinner(quiet);
    let result = run_burst(&design, &mut burst_fin, set_point, &opts, &|m: &str| {
        bar.set_message(m.to_string())
    });
    bar.finish_and_clear();
    let burst = match result {
        Ok(b) => b,
        Err(e @ StudyError::Invalid(_)) => return Err(outdir::abandon(dir, anyhow!("{e}"))),
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(outdir::finish(dir, 1));
        }
    };
    if let Err(e) = write_fin_burst(&burst, &burst_fin, dir.path()) {
        eprintln!("error: writing results: {e}");
        return Ok(outdir::finish(dir, 1));
    }
    if args.fin.json {
        println!("{}", serde_json::to_string_pretty(&burst)?);
    } else {
        print_table(&burst);
    }
    Ok(outdir::finish(dir, i32::from(burst.failure.is_some())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_points_parse_and_bad_items_are_named() {
        assert_eq!(parse_set_point("flat", 3).unwrap(), Vec::<usize>::new());
        assert_eq!(parse_set_point("curved", 3).unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_set_point("3,1", 3).unwrap(), vec![0, 2]);
        for bad in ["0", "4", "1,1", "x"] {
            let e = parse_set_point(bad, 3).unwrap_err().to_string();
            assert!(e.contains("--set-point"), "{bad}: {e}");
        }
    }
}
