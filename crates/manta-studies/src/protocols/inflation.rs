//! Pneumatic actuation of a sheet, quasi-static: the pressure of the chosen inlets is raised
//! from zero along the stable path (a dome that snaps through jumps to its next stable state
//! at the pressure just past its limit, [`manta_solvers::follow_stable_path`]) until every dome
//! on those inlets has inverted, or a pressure bound; held; then vented to zero gauge pressure
//! along the stable path down (a dome that snaps back jumps as well). The vented state is
//! certified with every DOF free and the chambers vented.
//!
//! Each jump on the way up at which domes changed state is an *inversion event*: its pressure
//! (the last stable point before the jump, kPa) and the domes that inverted. With distinct dome
//! heights the events come one after another, and the state after each event is a plateau;
//! with [`InflationOptions::vent_plateaus`] every plateau is vented to its own stable state.
//!
//! Pressures are gauge pressures in kPa.

use manta_model::{ShellModel, VolumeControl};
use manta_solvers::{
    follow_stable_path, stability_certificate, trace_path, ConstraintFactory, CustomStep,
    FlowOptions, NewtonOptions, PathControl, PathOptions, StabilityOptions, StablePathEnd,
    StablePathOptions, StepConstraint, StepDecision, Termination,
};
use serde::{Deserialize, Serialize};

use super::relax::relax_to_stable;
use crate::sheet::Sheet;
use crate::StudyError;

/// How the chambers are filled on the way up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RiseControl {
    /// A syringe: the total chamber volume prescribed step by step (follows every snap).
    #[default]
    Volume,
    /// A pressure regulator: the stable path of pressure control, a snapping dome jumps to
    /// its next stable state at the pressure just past its limit.
    Pressure,
}

/// How a snap under pressure control (a jump of the stable path) decides where it lands.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SnapModel {
    /// Energy minimisation from the last stable state: the landing depends on the
    /// minimiser's steps where several stable states lie below the start of the snap.
    #[default]
    Minimize,
    /// The overdamped snap ([`manta_solvers::flow`]): the gradient flow in the sheet's lumped
    /// mass (mass-proportional damping dominating inertia) comes to rest, with the local
    /// error per step below `tolerance_mm` (mass-weighted RMS displacement); the minimisation
    /// only polishes the minimum it rests at.
    Overdamped {
        /// Local error per step (mm).
        tolerance_mm: f64,
    },
}

/// Options of [`inflate_and_vent`].
#[derive(Clone, Debug, PartialEq)]
pub struct InflationOptions {
    /// How the chambers are filled on the way up.
    pub control: RiseControl,
    /// Nominal pressure step of the vent (and of pressure control where volume control
    /// cannot go on), kPa, cut near snaps.
    pub step_kpa: f64,
    /// Nominal volume step as a fraction of the cap volume of the actuated domes (their
    /// mean); steps grow up to four times where the path is smooth.
    pub volume_step_fraction: f64,
    /// Highest pressure (kPa) raised to if not every dome has inverted before.
    pub max_pressure_kpa: f64,
    /// After the last dome inverted, the pressure is raised by this fraction more (the
    /// hold), so that the inverted domes are pressed past their snap.
    pub hold_fraction: f64,
    /// Vent every plateau (the state after each inversion event) to its stable state.
    pub vent_plateaus: bool,
    /// How snaps under pressure control land.
    pub snap: SnapModel,
}

impl Default for InflationOptions {
    fn default() -> Self {
        InflationOptions {
            control: RiseControl::Volume,
            step_kpa: 2.5,
            volume_step_fraction: 0.05,
            max_pressure_kpa: 300.0,
            hold_fraction: 0.1,
            vent_plateaus: false,
            snap: SnapModel::default(),
        }
    }
}

impl InflationOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        for (field, v) in [
            ("pressure step", self.step_kpa),
            ("max pressure", self.max_pressure_kpa),
            ("volume step fraction", self.volume_step_fraction),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(StudyError::invalid(field, v, "a finite value > 0 kPa"));
            }
        }
        if let SnapModel::Overdamped { tolerance_mm } = self.snap {
            if !(tolerance_mm.is_finite() && tolerance_mm > 0.0) {
                return Err(StudyError::invalid(
                    "snap tolerance",
                    tolerance_mm,
                    "a finite value > 0 mm",
                ));
            }
        }
        if !(self.hold_fraction.is_finite() && (0.0..=1.0).contains(&self.hold_fraction)) {
            return Err(StudyError::invalid(
                "hold fraction",
                self.hold_fraction,
                "0 <= fraction <= 1",
            ));
        }
        Ok(())
    }
}

/// One point of the pressure path.
#[derive(Clone, Debug, Serialize)]
pub struct PressurePoint {
    pub pressure_kpa: f64,
    /// Total volume of the actuated chambers (mm^3).
    pub volume_mm3: f64,
    /// Signed apex height of every dome over its base plane (mm).
    pub dome_heights_mm: Vec<f64>,
    pub negative_pivots: Option<usize>,
    /// Reached by a jump (a snap under pressure control) from the previous point.
    pub jump: bool,
    /// Full displacements (not serialised).
    #[serde(skip)]
    pub u: Vec<f64>,
}

/// Domes that changed state between two points of the rise.
#[derive(Clone, Debug, Serialize)]
pub struct InversionEvent {
    /// The pressure maximum since the previous event (kPa): where these domes snap under
    /// pressure control.
    pub pressure_kpa: f64,
    /// Domes that inverted (indices into the design's domes).
    pub inverted: Vec<usize>,
    /// Domes that snapped back.
    pub reverted: Vec<usize>,
    /// Index of the first point with the new states in [`Inflation::rise`].
    pub point: usize,
}

/// A vented, certified state.
#[derive(Clone, Debug, Serialize)]
pub struct VentedState {
    /// Which domes are inverted.
    pub inverted: Vec<bool>,
    pub dome_heights_mm: Vec<f64>,
    pub strain_energy_mj: f64,
    /// Negative pivots of the tangent with every DOF free and the chambers vented.
    pub negative_pivots: usize,
    pub stable: bool,
    /// The vent path (pressure decreasing).
    #[serde(skip)]
    pub path: Vec<PressurePoint>,
    #[serde(skip)]
    pub u: Vec<f64>,
    /// How the vent path ended.
    pub vent_end: String,
}

/// Everything the actuation computed.
#[derive(Clone, Debug, Serialize)]
pub struct Inflation {
    /// Inlets pressurised.
    pub inlets: Vec<usize>,
    /// Domes on those inlets.
    pub actuated: Vec<usize>,
    /// The pressure path up (the hold included).
    #[serde(skip)]
    pub rise: Vec<PressurePoint>,
    pub events: Vec<InversionEvent>,
    /// How the rise ended.
    pub rise_end: String,
    /// Every actuated dome inverted on the way up.
    pub all_inverted: bool,
    /// The state vented from the top of the rise.
    pub vented: Option<VentedState>,
    /// Vented states of the plateaus but the last (with `vent_plateaus`), in event order; the
    /// last plateau is the top of the rise, vented in `vented`.
    pub plateaus: Vec<VentedState>,
    /// Newton and minimisation iterations.
    pub iterations: usize,
    /// Notes (how the rise went on where volume control stopped, ...).
    pub notes: Vec<String>,
    /// What failed (a vent that did not reach zero pressure): the states it would have given
    /// are missing.
    pub failures: Vec<String>,
    /// How the snaps under pressure control landed.
    pub snap: SnapModel,
}

/// Pairs of the Broyden correction of held factorisations ([`NewtonOptions::secant_memory`]):
/// a sheet's soft modes stiffen as it is inflated, and the held factorisation of the last
/// step is stale on them.
const SECANT_PAIRS: usize = 8;

/// The stable path's settings of the rise and the vent: Broyden-corrected load steps, no
/// snap-back traces, and jumps as `snap` says.
fn sheet_path(sheet: &Sheet, end: f64, step: f64, snap: SnapModel) -> StablePathOptions {
    let mut opts = StablePathOptions {
        snap_back: None,
        ..StablePathOptions::new(end, step)
    };
    opts.newton.secant_memory = SECANT_PAIRS;
    if let SnapModel::Overdamped { tolerance_mm } = snap {
        opts.flow = Some(FlowOptions::new(sheet.model.lumped_volume(), tolerance_mm));
    }
    opts
}

fn total_volume(model: &ShellModel, cavities: &[usize], u: &[f64], lambda: f64) -> f64 {
    let states = model.cavity_states(u, lambda);
    cavities.iter().map(|&c| states[c].volume).sum()
}

fn point(
    sheet: &Sheet,
    cavities: &[usize],
    u: &[f64],
    lambda: f64,
    negative_pivots: Option<usize>,
    jump: bool,
) -> PressurePoint {
    PressurePoint {
        pressure_kpa: lambda,
        volume_mm3: total_volume(&sheet.model, cavities, u, lambda),
        dome_heights_mm: sheet.dome_heights(u),
        negative_pivots,
        jump,
        u: u.to_vec(),
    }
}

fn describe(end: &StablePathEnd, stopped: &str) -> String {
    match end {
        StablePathEnd::Stopped => stopped.to_string(),
        other => other.to_string(),
    }
}

/// Vents the state `u` at pressure `p` to zero along the stable path down and certifies it.
fn vent(
    sheet: &mut Sheet,
    cavities: &[usize],
    u: &[f64],
    p: f64,
    opts: &InflationOptions,
    iterations: &mut usize,
) -> Result<VentedState, StudyError> {
    let mut path = vec![];
    let mut last_u = u.to_vec();
    let mut end = String::from("already at zero pressure");
    if p > 0.0 {
        // A dome that snaps back under a venting regulator jumps at that pressure. Its unstable
        // branch runs back over the whole S of its p-V curve (up past the snap-through peak,
        // down the as-made branch), which an arc-length trace does not pass within its budget:
        // on a three-dome fin all 9 traces of the vent failed after 30 steps each, 39 % of
        // the run. So the vent jumps at once.
        let path_opts = sheet_path(sheet, 0.0, -opts.step_kpa, opts.snap);
        let res = follow_stable_path(&mut sheet.model, u, p, &path_opts, &mut |_| {
            StepDecision::Continue
        });
        *iterations += res.iterations;
        end = res.end.to_string();
        path = res
            .points
            .iter()
            .map(|q| {
                let jump = matches!(q.arrival, manta_solvers::Arrival::Jump { .. });
                point(sheet, cavities, &q.u, q.lambda, q.negative_pivots, jump)
            })
            .collect();
        if !res.end.completed() {
            return Err(StudyError::solve("vent", end));
        }
        last_u = res.points.last().map(|q| q.u.clone()).unwrap_or(last_u);
    }
    let cert = stability_certificate(
        &mut sheet.model,
        &last_u,
        0.0,
        &StabilityOptions {
            eigen_count: 0,
            ..StabilityOptions::default()
        },
    )
    .map_err(|e| StudyError::solve("vented state certificate", e.to_string()))?;
    let (mut negative_pivots, mut stable) = (cert.negative, cert.stable);
    if !stable {
        // The path's inertia comes from the last fresh factorisation of each step, so the
        // vented end can be a saddle the path did not see: leave it by minimisation (which
        // follows directions of negative curvature) and certify again.
        let relaxed = relax_to_stable(sheet, &last_u, 0.0)?;
        *iterations += relaxed.iterations;
        end = format!(
            "{end}; its end had {negative_pivots} negative pivot(s) and was relaxed by energy \
             minimisation to a state with {} negative pivot(s) ({:+.3} mJ of strain energy)",
            relaxed.negative_pivots,
            relaxed.strain_energy_mj - sheet.strain_energy_mj(&last_u)?
        );
        (negative_pivots, stable) = (relaxed.negative_pivots, relaxed.stable);
        last_u = relaxed.u;
    }
    Ok(VentedState {
        inverted: sheet.inverted(&last_u),
        dome_heights_mm: sheet.dome_heights(&last_u),
        strain_energy_mj: sheet.strain_energy_mj(&last_u)?,
        negative_pivots,
        stable,
        path,
        u: last_u,
        vent_end: end,
    })
}

/// Inversion events of the rise: points where domes changed state, with the pressure
/// maximum since the previous event.
fn events(rise: &[PressurePoint]) -> Vec<InversionEvent> {
    let mut out = Vec::new();
    let mut peak = rise.first().map_or(0.0, |p| p.pressure_kpa);
    for k in 1..rise.len() {
        peak = peak.max(rise[k - 1].pressure_kpa);
        let before = &rise[k - 1].dome_heights_mm;
        let after = &rise[k].dome_heights_mm;
        let inverted: Vec<usize> = (0..after.len())
            .filter(|&d| before[d] >= 0.0 && after[d] < 0.0)
            .collect();
        let reverted: Vec<usize> = (0..after.len())
            .filter(|&d| before[d] < 0.0 && after[d] >= 0.0)
            .collect();
        if !inverted.is_empty() || !reverted.is_empty() {
            out.push(InversionEvent {
                pressure_kpa: peak,
                inverted,
                reverted,
                point: k,
            });
            peak = rise[k].pressure_kpa;
        }
    }
    out
}

/// Total volume of some chambers from the displacements alone (supports fixed at zero, no
/// prescribed displacements), for the volume targets of the rise.
struct ChamberVolumes {
    nodes: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

impl ChamberVolumes {
    fn new(sheet: &Sheet, cavities: &[usize]) -> Self {
        ChamberVolumes {
            nodes: sheet.mesh.mesh.nodes.clone(),
            triangles: cavities
                .iter()
                .flat_map(|&c| sheet.model.cavities[c].triangles.iter().copied())
                .collect(),
        }
    }

    fn total(&self, u: &[f64]) -> f64 {
        let x: Vec<[f64; 3]> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(k, p)| [p[0] + u[3 * k], p[1] + u[3 * k + 1], p[2] + u[3 * k + 2]])
            .collect();
        manta_model::cavity::volume(&x, &self.triangles)
    }
}

/// When the rise stops: every actuated dome inverted and the pressure back above its last
/// peak by the hold fraction, or the pressure bound; with `first_of`, also at the first point
/// where one of those domes inverted (the end of the first event that inverts one of them).
struct RiseStop<'a> {
    frames: &'a crate::sheet::DomeFrames,
    actuated: &'a [usize],
    hold_fraction: f64,
    max_pressure: f64,
    peak: f64,
    all_inverted_peak: Option<f64>,
    first_of: Option<&'a [usize]>,
    /// The domes inverted at the last point seen.
    previous: Option<Vec<bool>>,
    /// Why [`RiseStop::decide`] stopped the rise, once it has.
    stopped: Option<&'static str>,
}

impl RiseStop<'_> {
    /// Why the rise stopped where the observer stopped it.
    fn reason(&self) -> &'static str {
        self.stopped.unwrap_or("not stopped")
    }

    fn decide(&mut self, u: &[f64], pressure: f64) -> StepDecision {
        match self.stop_reason(u, pressure) {
            Some(why) => {
                self.stopped = Some(why);
                StepDecision::Stop
            }
            None => StepDecision::Continue,
        }
    }

    /// Why the rise stops at `(u, pressure)`, or `None` to go on.
    fn stop_reason(&mut self, u: &[f64], pressure: f64) -> Option<&'static str> {
        if pressure >= self.max_pressure {
            return Some("the highest pressure reached");
        }
        let inverted = self.frames.inverted(u);
        let previous = self.previous.replace(inverted.clone());
        if let (Some(targets), Some(before)) = (self.first_of, previous) {
            if targets.iter().any(|&d| !before[d] && inverted[d]) {
                return Some("one of the watched domes inverted");
            }
        }
        if !self.actuated.iter().all(|&d| inverted[d]) {
            self.peak = self.peak.max(pressure);
            self.all_inverted_peak = None;
            return None;
        }
        let peak = *self.all_inverted_peak.get_or_insert(self.peak);
        (pressure >= peak * (1.0 + self.hold_fraction))
            .then_some("every actuated dome inverted and held")
    }
}

/// The rise under volume control from `u0` (zero pressure); then, if it stopped short
/// (a limit point in the volume), the stable path of pressure control from its last point.
/// With `first_of` it also stops once one of those domes has inverted.
#[allow(clippy::too_many_arguments)]
fn rise(
    sheet: &mut Sheet,
    cavities: &[usize],
    actuated: &[usize],
    first_of: Option<&[usize]>,
    u0: &[f64],
    opts: &InflationOptions,
    iterations: &mut usize,
    notes: &mut Vec<String>,
) -> (Vec<PressurePoint>, String) {
    let design = &sheet.setup.design;
    let cap = actuated
        .iter()
        .map(|&d| design.domes[d].cap().volume())
        .sum::<f64>()
        / actuated.len() as f64;
    let dv = opts.volume_step_fraction * cap;
    let chambers = ChamberVolumes::new(sheet, cavities);
    let cavities_v = cavities.to_vec();
    let factory: ConstraintFactory<'_, ShellModel> = Box::new(
        move |s: &CustomStep<'_>| -> Box<dyn StepConstraint<ShellModel>> {
            Box::new(VolumeControl {
                cavities: cavities_v.clone(),
                target: chambers.total(s.u0) + s.scale * dv,
            })
        },
    );
    let popts = PathOptions {
        max_steps: 2000,
        max_cuts: 6,
        locate_critical: false,
        probe_limit_points: false,
        max_step_growth: 4.0,
        newton: NewtonOptions {
            max_iter: 20,
            tangent_reuse: Some(0.25),
            inertia_from_last_factorization: true,
            secant_memory: SECANT_PAIRS,
            ..NewtonOptions::default()
        },
        ..PathOptions::default()
    };
    let mut stop = RiseStop {
        frames: &sheet.frames,
        actuated,
        hold_fraction: opts.hold_fraction,
        max_pressure: opts.max_pressure_kpa,
        peak: 0.0,
        all_inverted_peak: None,
        first_of,
        previous: None,
        stopped: None,
    };
    let mut points: Vec<PressurePoint> = vec![point(sheet, cavities, u0, 0.0, Some(0), false)];
    let mut end = String::from("not started");
    if opts.control == RiseControl::Volume {
        let res = trace_path(
            &mut sheet.model,
            u0,
            0.0,
            PathControl::Custom(factory),
            &popts,
            &mut |p| stop.decide(&p.u, p.lambda),
        );
        *iterations += res.total_iterations;
        points = res
            .points
            .iter()
            .map(|p| point(sheet, cavities, &p.u, p.lambda, p.negative_pivots, false))
            .collect();
        end = match &res.termination {
            Termination::ObserverStopped => stop.reason().to_string(),
            other => format!("volume control: {other:?}"),
        };
        if matches!(res.termination, Termination::ObserverStopped) {
            return (points, end);
        }
        // Volume control could not go on: the stable path of pressure control from there.
        notes.push(format!(
            "volume control stopped ({end}); the rise went on under pressure control"
        ));
    }
    let Some(last) = points.last().cloned() else {
        return (points, end);
    };
    // under pressure control from the start the start point is not shown to the observer
    stop.previous
        .get_or_insert_with(|| sheet.frames.inverted(&last.u));
    let path_opts = sheet_path(sheet, opts.max_pressure_kpa, opts.step_kpa, opts.snap);
    let res = follow_stable_path(
        &mut sheet.model,
        &last.u,
        last.pressure_kpa,
        &path_opts,
        &mut |p| stop.decide(&p.u, p.lambda),
    );
    *iterations += res.iterations;
    for q in res.points.iter().skip(1) {
        let jump = matches!(q.arrival, manta_solvers::Arrival::Jump { .. });
        points.push(point(
            sheet,
            cavities,
            &q.u,
            q.lambda,
            q.negative_pivots,
            jump,
        ));
    }
    end = describe(&res.end, stop.reason());
    (points, end)
}

/// Checks the options and `inlets`, and pressurises them: the domes they feed and their
/// chambers' cavities.
fn pressurised(
    sheet: &mut Sheet,
    inlets: &[usize],
    opts: &InflationOptions,
) -> Result<(Vec<usize>, Vec<usize>), StudyError> {
    opts.validate()?;
    let actuated = sheet.domes_on(inlets);
    if actuated.is_empty() {
        return Err(StudyError::invalid(
            "inlets",
            format!("{inlets:?}"),
            "inlets that feed at least one dome chamber",
        ));
    }
    let cavities: Vec<usize> = actuated
        .iter()
        .filter_map(|&d| sheet.dome_cavity[d])
        .collect();
    sheet.pressurise(inlets)?;
    Ok((actuated, cavities))
}

/// The inversion events of the rise of [`inflate_and_vent`] alone (no vent), up to the first
/// event that inverts one of `targets` (the rise stops there: the events after it cost most
/// of the rise and nobody reads them), for a caller that needs only where domes snap; the
/// inlets are left pressurised.
pub fn first_inversion_events(
    sheet: &mut Sheet,
    inlets: &[usize],
    u0: &[f64],
    targets: &[usize],
    opts: &InflationOptions,
) -> Result<Vec<InversionEvent>, StudyError> {
    let (actuated, cavities) = pressurised(sheet, inlets, opts)?;
    let (mut iterations, mut notes) = (0, Vec::new());
    let (rise, _) = rise(
        sheet,
        &cavities,
        &actuated,
        Some(targets),
        u0,
        opts,
        &mut iterations,
        &mut notes,
    );
    Ok(events(&rise))
}

/// Fills the chambers of `inlets`, holds and vents (see the module docs). The sheet starts
/// from its as-made state `u0` (zeros) or any stable state given, at zero pressure.
pub fn inflate_and_vent(
    sheet: &mut Sheet,
    inlets: &[usize],
    u0: &[f64],
    opts: &InflationOptions,
) -> Result<Inflation, StudyError> {
    let (actuated, cavities) = pressurised(sheet, inlets, opts)?;
    let mut iterations = 0;
    let (mut notes, mut failures) = (Vec::new(), Vec::new());
    let (rise, rise_end) = rise(
        sheet,
        &cavities,
        &actuated,
        None,
        u0,
        opts,
        &mut iterations,
        &mut notes,
    );
    let events = events(&rise);
    let top = rise.last().expect("the start point");
    let all_inverted = actuated.iter().all(|&d| top.dome_heights_mm[d] < 0.0);
    let (top_u, top_p) = (top.u.clone(), top.pressure_kpa);
    let vented = match vent(sheet, &cavities, &top_u, top_p, opts, &mut iterations) {
        Ok(v) => Some(v),
        Err(e) => {
            failures.push(format!("venting from {top_p:.2} kPa failed: {e}"));
            None
        }
    };
    let mut plateaus = Vec::new();
    if opts.vent_plateaus {
        // the last plateau is vented from the top of the rise (same domes inverted)
        for ev in events.iter().take(events.len().saturating_sub(1)) {
            let p = &rise[ev.point];
            let (u, pressure) = (p.u.clone(), p.pressure_kpa);
            match vent(sheet, &cavities, &u, pressure, opts, &mut iterations) {
                Ok(v) => plateaus.push(v),
                Err(e) => failures.push(format!(
                    "venting the plateau at {pressure:.2} kPa failed: {e}"
                )),
            }
        }
    }
    Ok(Inflation {
        inlets: inlets.to_vec(),
        actuated,
        rise,
        events,
        rise_end,
        all_inverted,
        vented,
        plateaus,
        iterations,
        notes,
        failures,
        snap: opts.snap,
    })
}
