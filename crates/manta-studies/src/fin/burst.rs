//! Bursting the fin about a set point (the paper's Fig. 4c): the fin is locked in the stable
//! state of a subset of active bistable rows (none: flat; all: curved), then its metastable
//! rows' inlets get one pressure pulse (rise, hold, vent; the peak `pulse_factor` x their
//! inversion pressure about the set point) and the motion is integrated with inertia, in air
//! or in water ([`crate::protocols::medium`]), to rest.
//!
//! The pulse's phases count in periods of the fin's lowest mode in air whatever the medium
//! (the valve's timing), the free motion after it in periods of the lowest mode in the medium
//! (in water about 4 to 5 times longer: the added mass of a thin sheet is many times its own).
//!
//! Measured: the peak-to-peak vertical motion of the tip and of P1 (mm and as a fraction of
//! RS), the paths of points on the trailing edge in the spanwise–vertical plane (a front
//! view), the ringing frequency of the tip after the vent (its upward crossings of its mean),
//! the time after the vent at which the tip last leaves the settling band about the set point
//! (`max(return tolerance, 5 % of the amplitude)`), whether the fin comes back to the set point
//! (the same domes inverted, certified stable, the tip within the return tolerance) and the
//! energy audit (fluid drag included in the dissipation).

use std::time::Instant;

use serde::Serialize;

use super::design::{FinDesign, FinDome};
use super::planform::chord_at;
use super::study::{nearest_outline_node, run_subset, FinState};
use crate::protocols::{
    inversion_pressure, lowest_frequency, peak_to_peak, pulse_burst, ringing_frequency,
    BurstOptions, InflationOptions, Liquid, Medium, ScheduleRun, Surroundings,
};
use crate::sheet::Sheet;
use crate::StudyError;

/// Options of the fin burst.
#[derive(Clone, Debug, PartialEq)]
pub struct FinBurstOptions {
    /// Active bistable rows of the set point (0-based): empty is the flat fin, all of them
    /// the curved one.
    pub set_point: Vec<usize>,
    pub medium: Medium,
    /// How the set point's rows are inflated and vented, and the metastable rows' inversion
    /// pressure found.
    pub inflation: InflationOptions,
    /// The pulse (its peak by default 1.5 x the metastable rows' inversion pressure about the
    /// set point; its phases in periods `1/f1` of the fin about the set point in air, the same
    /// valve timing in air and water; the free motion after it in periods of the fin in its
    /// medium), the integration and the return test.
    pub burst: BurstOptions,
    /// Points on the trailing edge whose paths are recorded, evenly along the span.
    pub edge_points: usize,
}

impl Default for FinBurstOptions {
    fn default() -> Self {
        FinBurstOptions {
            set_point: vec![],
            medium: Medium::Air,
            inflation: InflationOptions::default(),
            burst: BurstOptions {
                // long enough for a few cycles of ringing to give a frequency
                ring_periods: 3.0,
                ..BurstOptions::default()
            },
            edge_points: 5,
        }
    }
}

impl FinBurstOptions {
    pub fn validate(&self, design: &FinDesign) -> Result<(), StudyError> {
        if let Some(&bad) = self.set_point.iter().find(|&&r| r >= design.bistable_rows) {
            return Err(StudyError::invalid(
                "set point",
                format!("row {}", bad + 1),
                &format!("bistable rows 1 to {}", design.bistable_rows),
            ));
        }
        if design.rows <= design.bistable_rows {
            return Err(StudyError::invalid(
                "rows",
                design.rows,
                &format!(
                    "more than the {} bistable rows: a burst pulses the metastable rows",
                    design.bistable_rows
                ),
            ));
        }
        if !(1..=50).contains(&self.edge_points) {
            return Err(StudyError::invalid(
                "edge points",
                self.edge_points,
                "1 to 50",
            ));
        }
        self.medium.validate()?;
        self.inflation.validate()?;
        self.burst.validate()
    }

    /// `flat`, `curved` or `rows_1_3` (1-based rows).
    pub fn set_point_name(&self, bistable_rows: usize) -> String {
        match self.set_point.len() {
            0 => "flat".into(),
            n if n == bistable_rows => "curved".into(),
            _ => {
                let rows: Vec<String> =
                    self.set_point.iter().map(|r| (r + 1).to_string()).collect();
                format!("rows_{}", rows.join("_"))
            }
        }
    }
}

/// Everything the fin burst computed.
#[derive(Debug, Serialize)]
pub struct FinBurst {
    pub set_point: String,
    /// `air` or `water`.
    pub medium: &'static str,
    /// The liquid's parameters in water.
    pub liquid: Option<Liquid>,
    /// The set point's state (its active rows, domes, P1, P2, tip, energy).
    pub set_point_state: FinState,
    #[serde(rename = "metastable_inversion_pressure_kPa")]
    pub metastable_inversion_pressure_kpa: Option<f64>,
    #[serde(rename = "pulse_pressure_kPa")]
    pub pulse_pressure_kpa: f64,
    /// Rise, hold and vent (s) and the end of the run (s).
    pub pulse_times_s: [f64; 4],
    pub rs_mm: f64,
    pub tip_amplitude_mm: f64,
    pub tip_amplitude_rs: f64,
    pub p1_amplitude_mm: f64,
    pub p1_amplitude_rs: f64,
    /// Largest departure of the tip from its set-point height (mm).
    pub tip_departure_mm: f64,
    /// Most metastable domes inverted at once.
    pub most_metastable_inverted: usize,
    #[serde(rename = "ringing_frequency_Hz")]
    pub ringing_frequency_hz: Option<f64>,
    /// Lowest natural frequency about the set point in the medium (Hz).
    #[serde(rename = "first_frequency_Hz")]
    pub first_frequency_hz: f64,
    /// Lowest natural frequency about the set point in air (Hz): the pulse's time unit.
    #[serde(rename = "first_frequency_air_Hz")]
    pub first_frequency_air_hz: f64,
    /// Added mass over the fin's own in the vertical direction (0 in air).
    pub added_mass_ratio: f64,
    /// After the end of the vent, when the tip last leaves the settling band (s); `None`
    /// when it is still outside at the end of the run.
    pub time_to_return_s: Option<f64>,
    pub returns_to_set_point: bool,
    /// Rest tip displacement minus the set point's (mm).
    pub return_error_mm: Option<f64>,
    /// Domes inverted at rest after the burst.
    pub rest_inverted: Option<Vec<bool>>,
    pub energy_balance_error: f64,
    /// Dissipated over the run by the damping, the material's viscosity and the fluid's
    /// drag (mJ).
    #[serde(rename = "dissipated_mJ")]
    pub dissipated_mj: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub failure: Option<String>,
    pub notes: Vec<String>,
    pub dofs: usize,
    pub factorizations: u64,
    pub wall_s: f64,
    /// Reference positions `(y, x)` of the trailing-edge points (mm).
    pub edge_points_mm: Vec<[f64; 2]>,
    #[serde(skip)]
    pub run: ScheduleRun,
}

/// The built fin in its medium with what the burst reads.
pub struct BurstFin {
    pub sheet: Sheet,
    pub domes: Vec<FinDome>,
    /// Mesh nodes of P1, P2 and the tip.
    pub nodes: [usize; 3],
    /// Mesh nodes of the trailing-edge points.
    pub edge: Vec<usize>,
}

/// Builds the design's sheet in `opts.medium` (buoyant under gravity in water).
pub fn build(design: &FinDesign, opts: &FinBurstOptions) -> Result<BurstFin, StudyError> {
    design.validate()?;
    opts.validate(design)?;
    let mut setup = design.setup();
    setup.liquid_density = opts.medium.liquid_density();
    let sheet = Sheet::build(setup)?;
    let nodes = [
        nearest_outline_node(&sheet, design.target_point(design.p1_span_fraction)),
        nearest_outline_node(&sheet, design.target_point(design.p2_span_fraction)),
        nearest_outline_node(&sheet, design.tip_point()),
    ];
    let poly = design.planform();
    let span = design.fin_span();
    let k = opts.edge_points;
    let edge = (1..=k)
        .filter_map(|j| {
            let y = span * j as f64 / k as f64;
            chord_at(y, &poly).map(|(_, te)| nearest_outline_node(&sheet, [te, y]))
        })
        .collect();
    Ok(BurstFin {
        sheet,
        domes: design.domes(),
        nodes,
        edge,
    })
}

/// Whether the buoyancy of `opts.medium` changes the design's set points (water under
/// gravity): then they must be locked in the medium, not taken from the fin study in air.
pub fn medium_changes_set_points(design: &FinDesign, opts: &FinBurstOptions) -> bool {
    design.gravity && opts.medium.liquid_density() > 0.0
}

/// Locks the set point in the burst's own sheet (the fin study's protocol).
pub fn lock(fin: &mut BurstFin, opts: &FinBurstOptions) -> Result<FinState, StudyError> {
    run_subset(
        &mut fin.sheet,
        &fin.domes,
        &opts.set_point,
        &opts.inflation,
        fin.nodes,
    )
}

/// The local chord of the planform at the span of `p` (mm; 0 off the span).
fn local_chord(poly: &[[f64; 2]], p: [f64; 3]) -> f64 {
    chord_at(p[1], poly).map_or(0.0, |(le, te)| te - le)
}

/// Bursts the fin about `set_point` (a state of `opts.set_point`'s rows, from [`lock`] or the
/// fin study in air); `progress` hears what is done.
pub fn run_burst(
    design: &FinDesign,
    fin: &mut BurstFin,
    set_point: FinState,
    opts: &FinBurstOptions,
    progress: &dyn Fn(&str),
) -> Result<FinBurst, StudyError> {
    let start = Instant::now();
    let before = manta_linalg::phases::snapshot();
    opts.validate(design)?;
    let wanted: Vec<usize> = opts.set_point.iter().map(|r| r + 1).collect();
    let dofs = fin.sheet.model.num_nodes() * 3;
    if set_point.active_rows != wanted || set_point.u.len() != dofs {
        return Err(StudyError::Invalid(format!(
            "the set point given is of rows {:?} with {} DOFs, not of rows {wanted:?} with {dofs}",
            set_point.active_rows,
            set_point.u.len()
        )));
    }
    if !set_point.failures.is_empty() || !set_point.stable {
        return Err(StudyError::solve(
            "set point",
            format!(
                "rows {wanted:?} did not vent to a certified stable state ({})",
                set_point.failures.join("; ")
            ),
        ));
    }
    let mut notes = Vec::new();
    if !set_point.as_intended {
        notes.push(format!(
            "the set point is not as intended: domes {:?} of active rows not inverted, domes \
             {:?} of other rows inverted",
            set_point
                .not_inverted
                .iter()
                .map(|d| d + 1)
                .collect::<Vec<_>>(),
            set_point
                .dragged_over
                .iter()
                .map(|d| d + 1)
                .collect::<Vec<_>>()
        ));
    }
    let inlets: Vec<usize> = (design.bistable_rows..design.rows).collect();
    let metastable = fin.sheet.domes_on(&inlets);
    progress("the metastable rows' inversion pressure about the set point");
    let critical = match opts.burst.pulse_pressure_kpa {
        Some(_) => None,
        None => {
            let (p, heard) = inversion_pressure(
                &mut fin.sheet,
                &inlets,
                &set_point.u,
                &metastable,
                &opts.inflation,
            )?;
            notes.extend(heard);
            p
        }
    };
    let peak = opts.burst.peak_kpa(critical)?;
    let poly = design.planform();
    let surroundings = Surroundings::of(&fin.sheet, &opts.medium, &set_point.u, &|p| {
        local_chord(&poly, p)
    })?;
    // the valve's timing does not depend on the medium: the pulse counts in periods of the
    // fin in air in both (in air that is the medium's own f1, which the burst finds)
    let f1_air = match opts.medium {
        Medium::Air => None,
        Medium::Water(_) => {
            let air = Surroundings::air(&fin.sheet);
            Some(lowest_frequency(&mut fin.sheet, &set_point.u, &air)?)
        }
    };
    let pulse = opts.burst.pulse(peak, f1_air);
    let reference = fin.sheet.mesh.mesh.nodes.clone();
    let (nodes, edge) = (fin.nodes, fin.edge.clone());
    let probes = |u: &[f64]| {
        let mut v = vec![u[3 * nodes[2] + 2], u[3 * nodes[0] + 2]];
        for &k in &edge {
            v.push(reference[k][1] + u[3 * k + 1]);
            v.push(reference[k][2] + u[3 * k + 2]);
        }
        v
    };
    let told = |t: f64, end: f64| progress(&format!("burst, t = {t:.4} of {end:.4} s"));
    let b = pulse_burst(
        &mut fin.sheet,
        &set_point.u,
        &inlets,
        &pulse,
        (&opts.burst.schedule, &surroundings),
        &probes,
        &told,
    )?;
    let mut out = summarise(design, fin, set_point, b, opts, &metastable);
    out.metastable_inversion_pressure_kpa = critical;
    out.pulse_pressure_kpa = peak;
    out.added_mass_ratio = surroundings.added_mass_ratio(&fin.sheet);
    out.first_frequency_air_hz = f1_air.unwrap_or(out.first_frequency_hz);
    out.notes = notes;
    out.dofs = dofs;
    out.factorizations = manta_linalg::phases::snapshot()
        .since(&before)
        .factorizations;
    out.wall_s = start.elapsed().as_secs_f64();
    Ok(out)
}

/// The time after `from` at which `tip` last leaves `|tip - tip0| <= band` (`None` when it
/// is outside at the last sample).
fn time_to_return(times: &[f64], tip: &[f64], tip0: f64, band: f64, from: f64) -> Option<f64> {
    let outside = |k: usize| (tip[k] - tip0).abs() > band;
    let last = tip.len().checked_sub(1)?;
    if outside(last) {
        return None;
    }
    let left = (0..tip.len())
        .rev()
        .find(|&k| outside(k) && times[k] >= from);
    Some(left.map_or(0.0, |k| times[k + 1] - from))
}

fn summarise(
    design: &FinDesign,
    fin: &BurstFin,
    set_point: FinState,
    b: crate::protocols::Burst,
    opts: &FinBurstOptions,
    metastable: &[usize],
) -> FinBurst {
    let run = &b.run;
    let times: Vec<f64> = run.samples.iter().map(|s| s.time_s).collect();
    let tip: Vec<f64> = run.samples.iter().map(|s| s.probes[0]).collect();
    let p1: Vec<f64> = run.samples.iter().map(|s| s.probes[1]).collect();
    let rs = design.robot_span();
    let tip0 = set_point.tip_mm;
    let amplitude = peak_to_peak(tip.iter().copied());
    let p1_amplitude = peak_to_peak(p1.iter().copied());
    let [rise, hold, vent] = b.durations_s;
    let vent_end = rise + hold + vent;
    let band = opts.burst.return_tolerance_mm.max(0.05 * amplitude);
    let rest_tip = run.rest.as_ref().map(|r| r.u[3 * fin.nodes[2] + 2]);
    let returns = run.rest.as_ref().is_some_and(|r| {
        r.stable
            && r.inverted == set_point.inverted
            && rest_tip.is_some_and(|t| (t - tip0).abs() <= opts.burst.return_tolerance_mm)
    });
    let most = run
        .samples
        .iter()
        .map(|s| metastable.iter().filter(|&&d| s.inverted[d]).count())
        .max()
        .unwrap_or(0);
    FinBurst {
        set_point: opts.set_point_name(design.bistable_rows),
        medium: opts.medium.name(),
        liquid: match opts.medium {
            Medium::Water(l) => Some(l),
            Medium::Air => None,
        },
        metastable_inversion_pressure_kpa: None,
        pulse_pressure_kpa: 0.0,
        pulse_times_s: [rise, hold, vent, b.end_s],
        rs_mm: rs,
        tip_amplitude_mm: amplitude,
        tip_amplitude_rs: amplitude / rs,
        p1_amplitude_mm: p1_amplitude,
        p1_amplitude_rs: p1_amplitude / rs,
        tip_departure_mm: tip.iter().fold(0.0_f64, |m, &t| m.max((t - tip0).abs())),
        most_metastable_inverted: most,
        ringing_frequency_hz: ringing_frequency(&times, &tip, vent_end),
        first_frequency_hz: b.first_frequency_hz,
        added_mass_ratio: 0.0,
        first_frequency_air_hz: 0.0,
        time_to_return_s: time_to_return(&times, &tip, tip0, band, vent_end),
        returns_to_set_point: returns,
        return_error_mm: rest_tip.map(|t| t - tip0),
        rest_inverted: run.rest.as_ref().map(|r| r.inverted.clone()),
        energy_balance_error: run.energy_balance_error,
        dissipated_mj: run.samples.last().map_or(0.0, |s| s.energy.dissipated),
        steps: run.steps,
        rejected_steps: run.rejected_steps,
        newton_iterations: run.newton_iterations,
        failure: run.failure.clone(),
        notes: vec![],
        dofs: 0,
        factorizations: 0,
        wall_s: 0.0,
        edge_points_mm: fin
            .edge
            .iter()
            .map(|&k| {
                let p = fin.sheet.mesh.mesh.nodes[k];
                [p[1], p[0]]
            })
            .collect(),
        set_point_state: set_point,
        run: b.run,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_to_return_is_the_last_exit_from_the_band() {
        let times = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let tip = [0.0, 3.0, -2.0, 0.5, 0.05, 0.0];
        assert_eq!(time_to_return(&times, &tip, 0.0, 0.1, 0.5), Some(3.5));
        assert_eq!(time_to_return(&times, &tip, 0.0, 5.0, 0.5), Some(0.0));
        let still = [0.0, 3.0, -2.0, 0.5, 0.05, 2.0];
        assert_eq!(time_to_return(&times, &still, 0.0, 0.1, 0.5), None);
    }

    #[test]
    fn set_points_are_named_and_checked() {
        let design = FinDesign::default();
        let mut o = FinBurstOptions::default();
        assert_eq!(o.set_point_name(3), "flat");
        o.set_point = vec![0, 1, 2];
        assert_eq!(o.set_point_name(3), "curved");
        o.set_point = vec![0, 2];
        assert_eq!(o.set_point_name(3), "rows_1_3");
        o.set_point = vec![3];
        let e = o.validate(&design).unwrap_err().to_string();
        assert!(e.contains("set point") && e.contains("row 4"), "{e}");
        let no_metastable = FinDesign {
            rows: 3,
            ..FinDesign::default()
        };
        let e = FinBurstOptions::default()
            .validate(&no_metastable)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rows") && e.contains("metastable"), "{e}");
    }
}
