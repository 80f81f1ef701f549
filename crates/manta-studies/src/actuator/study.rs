//! The actuator study: lock each set point, then burst the metastable row about it with
//! inertia and see where the strip comes to rest.

use std::time::Instant;

use serde::Serialize;

use super::design::{ActuatorDesign, BISTABLE_INLET, METASTABLE_INLET};
use crate::parallel::{run_jobs, thread_count};
use crate::protocols::{
    inflate_and_vent, inversion_pressure, peak_to_peak, pulse_burst, relax_to_stable, BurstOptions,
    InflationOptions, ScheduleRun, Surroundings,
};
use crate::row::RowFrame;
use crate::sheet::Sheet;
use crate::StudyError;

/// Which set point the strip is locked at before the burst.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SetPoint {
    /// The bistable row not actuated (the as-made strip, relaxed under its own loads).
    Flat,
    /// The bistable row inflated through its inversions, held and vented.
    Curved,
}

impl SetPoint {
    pub fn name(self) -> &'static str {
        match self {
            SetPoint::Flat => "flat",
            SetPoint::Curved => "curved",
        }
    }
}

/// Options of the actuator study. Times of the pulse are in periods `T1 = 1/f1` of the
/// strip's lowest mode about the set point.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorOptions {
    pub set_points: Vec<SetPoint>,
    /// How the bistable row is inflated and vented to lock the curved set point.
    pub inflation: InflationOptions,
    /// The pulse (its peak by default 1.5 x the metastable row's inversion pressure about the
    /// set point), its phases in periods `T1`, the integration, the return test.
    pub burst: BurstOptions,
    /// Set points locked and burst at the same time, each on its own thread and sheet (0: one
    /// per core); the results do not depend on it.
    pub jobs: usize,
}

impl Default for ActuatorOptions {
    fn default() -> Self {
        ActuatorOptions {
            set_points: vec![SetPoint::Flat, SetPoint::Curved],
            inflation: InflationOptions::default(),
            burst: BurstOptions::default(),
            jobs: 0,
        }
    }
}

impl ActuatorOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.set_points.is_empty() {
            return Err(StudyError::invalid(
                "set points",
                "an empty list",
                "flat, curved or both",
            ));
        }
        self.inflation.validate()?;
        self.burst.validate()
    }
}

/// A state of rest of the strip.
#[derive(Clone, Debug, Serialize)]
pub struct RestState {
    pub inverted: Vec<bool>,
    pub tip_displacement_mm: f64,
    pub curvature_per_mm: f64,
    #[serde(rename = "strain_energy_mJ")]
    pub strain_energy_mj: f64,
    pub stable: bool,
    pub negative_pivots: usize,
    #[serde(skip)]
    pub u: Vec<f64>,
}

/// One set point and the burst about it.
#[derive(Debug, Serialize)]
pub struct SetPointRun {
    pub name: &'static str,
    pub set_point: RestState,
    pub tip_displacement_mm: f64,
    /// The metastable row's inversion pressure about the set point (kPa), when computed.
    #[serde(rename = "metastable_inversion_pressure_kPa")]
    pub metastable_inversion_pressure_kpa: Option<f64>,
    #[serde(rename = "pulse_pressure_kPa")]
    pub pulse_pressure_kpa: f64,
    /// Rise, hold, vent and end of the run (s).
    pub pulse_times_s: [f64; 4],
    /// Most domes of the metastable row inverted at once during the run.
    pub most_inverted: usize,
    /// Peak-to-peak vertical tip motion over the run (mm).
    pub burst_amplitude_mm: f64,
    /// Largest departure of the tip from its set-point height (mm).
    pub burst_departure_mm: f64,
    /// Tip displacement at the end of the motion minus the set point's (mm): how far the
    /// ring-down has come back before the rest state is found by minimisation.
    pub end_departure_mm: f64,
    /// The state the strip rests in after the burst (`None` when the run failed).
    pub rest: Option<RestState>,
    pub returns_to_set_point: bool,
    /// Rest tip displacement minus the set point's (mm).
    pub return_error_mm: Option<f64>,
    pub final_inverted: Option<Vec<bool>>,
    pub first_frequency_hz: f64,
    pub energy_balance_error: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub step_cuts: usize,
    pub newton_iterations: usize,
    pub failure: Option<String>,
    #[serde(skip)]
    pub run: ScheduleRun,
}

/// Everything the actuator study computed.
pub struct ActuatorResult {
    pub design: ActuatorDesign,
    pub sheet: Sheet,
    pub frame: RowFrame,
    pub runs: Vec<SetPointRun>,
    /// Notes of the curved set point's inflation.
    pub notes: Vec<String>,
    /// Set points that could not be locked or burst, and why.
    pub failures: Vec<String>,
    pub dofs: usize,
    pub factorizations: u64,
    pub wall_s: f64,
}

fn rest_state(frame: &RowFrame, r: &crate::protocols::Relaxed) -> RestState {
    RestState {
        inverted: r.inverted.clone(),
        tip_displacement_mm: frame.tip_displacement(&r.u),
        curvature_per_mm: frame.curvature(&r.u),
        strain_energy_mj: r.strain_energy_mj,
        stable: r.stable,
        negative_pivots: r.negative_pivots,
        u: r.u.clone(),
    }
}

/// Locks a set point: the relaxed as-made strip, or the bistable row inflated, held and
/// vented from it.
fn lock(
    sheet: &mut Sheet,
    frame: &RowFrame,
    which: SetPoint,
    opts: &ActuatorOptions,
    notes: &mut Vec<String>,
) -> Result<RestState, StudyError> {
    let n = sheet.model.num_nodes() * 3;
    sheet.pressurise(&[])?;
    let flat = relax_to_stable(sheet, &vec![0.0; n], 0.0)?;
    if which == SetPoint::Flat {
        return Ok(rest_state(frame, &flat));
    }
    let inflation = inflate_and_vent(sheet, &[BISTABLE_INLET], &flat.u, &opts.inflation)?;
    notes.extend(
        inflation
            .notes
            .iter()
            .map(|n| format!("curved set point: {n}")),
    );
    let Some(v) = inflation.vented.filter(|v| v.stable) else {
        return Err(StudyError::solve(
            "curved set point",
            format!(
                "the bistable row did not vent to a certified stable state ({}; {})",
                inflation.rise_end,
                inflation.failures.join("; ")
            ),
        ));
    };
    sheet.pressurise(&[])?;
    let relaxed = relax_to_stable(sheet, &v.u, 0.0)?;
    let bistable = sheet.domes_on(&[BISTABLE_INLET]);
    if !bistable.iter().any(|&d| relaxed.inverted[d]) {
        notes.push(
            "curved set point: no dome of the bistable row stayed inverted after venting \
             (the row did not lock; the burst runs about the flat state it returned to)"
                .into(),
        );
    }
    Ok(rest_state(frame, &relaxed))
}

/// The burst about a locked set point: the metastable row pulsed to `pulse_factor` x its
/// inversion pressure about the set point ([`inversion_pressure`]; about a curved set point at
/// mesh 1.6 the first critical point of its inlet's path is a 7.5 mm bistable dome snapping
/// back at 3.1 kPa, where the metastable domes invert near 28 kPa).
fn burst(
    sheet: &mut Sheet,
    frame: &RowFrame,
    which: SetPoint,
    set_point: RestState,
    opts: &ActuatorOptions,
    progress: &(dyn Fn(&str) + Sync),
    notes: &mut Vec<String>,
) -> Result<SetPointRun, StudyError> {
    let inlet = [METASTABLE_INLET];
    let critical = match opts.burst.pulse_pressure_kpa {
        Some(_) => None,
        None => {
            let metastable = sheet.domes_on(&inlet);
            let (p, heard) =
                inversion_pressure(sheet, &inlet, &set_point.u, &metastable, &opts.inflation)?;
            notes.extend(
                heard
                    .iter()
                    .map(|n| format!("{} set point: {n}", which.name())),
            );
            p
        }
    };
    let peak = opts.burst.peak_kpa(critical)?;
    let pulse = opts.burst.pulse(peak, None);
    let probes = |u: &[f64]| {
        let (x, z) = frame.tip_position(u);
        vec![frame.tip_displacement(u), x, z]
    };
    let told = |t: f64, end: f64| {
        progress(&format!(
            "{}: burst, t = {t:.4} of {end:.4} s",
            which.name()
        ))
    };
    let air = Surroundings::air(sheet);
    let b = pulse_burst(
        sheet,
        &set_point.u,
        &inlet,
        &pulse,
        (&opts.burst.schedule, &air),
        &probes,
        &told,
    )?;
    let [rise, hold, vent] = b.durations_s;
    Ok(summarise(
        frame,
        which,
        set_point,
        critical,
        peak,
        [rise, hold, vent, b.end_s],
        b.run,
        opts,
    ))
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    frame: &RowFrame,
    which: SetPoint,
    set_point: RestState,
    critical: Option<f64>,
    peak: f64,
    times: [f64; 4],
    run: ScheduleRun,
    opts: &ActuatorOptions,
) -> SetPointRun {
    let tips: Vec<f64> = run.samples.iter().map(|s| s.probes[0]).collect();
    let tip0 = set_point.tip_displacement_mm;
    let departure = tips.iter().fold(0.0_f64, |m, &t| m.max((t - tip0).abs()));
    let rest = run.rest.as_ref().map(|r| rest_state(frame, r));
    let return_error = rest.as_ref().map(|r| r.tip_displacement_mm - tip0);
    let returns = rest.as_ref().is_some_and(|r| {
        r.stable
            && r.inverted == set_point.inverted
            && (r.tip_displacement_mm - tip0).abs() <= opts.burst.return_tolerance_mm
    });
    // the metastable row's domes come after the bistable row's
    let cells = set_point.inverted.len() / 2;
    let most = run
        .samples
        .iter()
        .map(|s| s.inverted[cells..].iter().filter(|&&i| i).count())
        .max()
        .unwrap_or(0);
    SetPointRun {
        name: which.name(),
        tip_displacement_mm: tip0,
        metastable_inversion_pressure_kpa: critical,
        pulse_pressure_kpa: peak,
        pulse_times_s: times,
        most_inverted: most,
        burst_amplitude_mm: peak_to_peak(tips.iter().copied()),
        burst_departure_mm: departure,
        end_departure_mm: tips.last().map_or(0.0, |t| t - tip0),
        final_inverted: rest.as_ref().map(|r| r.inverted.clone()),
        rest,
        returns_to_set_point: returns,
        return_error_mm: return_error,
        first_frequency_hz: run.first_frequency_hz,
        energy_balance_error: run.energy_balance_error,
        steps: run.steps,
        rejected_steps: run.rejected_steps,
        step_cuts: run.step_cuts,
        newton_iterations: run.newton_iterations,
        failure: run.failure.clone(),
        set_point,
        run,
    }
}

/// Locks set point `which` and bursts about it; its notes are added to `notes`.
fn lock_and_burst(
    sheet: &mut Sheet,
    frame: &RowFrame,
    which: SetPoint,
    opts: &ActuatorOptions,
    progress: &(dyn Fn(&str) + Sync),
    notes: &mut Vec<String>,
) -> Result<SetPointRun, StudyError> {
    progress(&format!("{}: locking the set point", which.name()));
    let set_point = lock(sheet, frame, which, opts, notes)?;
    progress(&format!(
        "{}: the metastable row's inversion pressure",
        which.name()
    ));
    burst(sheet, frame, which, set_point, opts, progress, notes)
}

/// Runs the actuator study; `progress` is told what is being done (from the threads of the
/// set points, see [`ActuatorOptions::jobs`]).
pub fn run(
    design: &ActuatorDesign,
    opts: &ActuatorOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<ActuatorResult, StudyError> {
    let start = Instant::now();
    let before = manta_linalg::phases::snapshot();
    design.validate()?;
    opts.validate()?;
    let sheet = Sheet::build(design.setup())?;
    let frame = RowFrame::strip(&sheet.mesh, design.cells(), 2, design.cell);
    let set_points = &opts.set_points;
    let done = run_jobs(
        set_points.len(),
        thread_count(opts.jobs, set_points.len()),
        || Sheet::build(design.setup()),
        |sheet, k| {
            let mut notes = Vec::new();
            let run = lock_and_burst(sheet, &frame, set_points[k], opts, progress, &mut notes);
            (run, notes)
        },
        &mut |_, _| Ok(()),
    )?;
    let (mut runs, mut notes, mut failures) = (Vec::new(), Vec::new(), Vec::new());
    for ((run, run_notes), which) in done.into_iter().zip(set_points) {
        notes.extend(run_notes);
        match run {
            Ok(r) => runs.push(r),
            // a set point that cannot be reached or burst is reported; the others go on
            Err(StudyError::Solve { stage, message }) => {
                failures.push(format!("{} set point: {stage}: {message}", which.name()))
            }
            Err(e) => return Err(e),
        }
    }
    Ok(ActuatorResult {
        design: design.clone(),
        dofs: sheet.model.num_nodes() * 3,
        sheet,
        frame,
        runs,
        notes,
        failures,
        factorizations: manta_linalg::phases::snapshot()
            .since(&before)
            .factorizations,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
