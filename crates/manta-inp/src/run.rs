//! Executes the steps of a deck: builds the model of each step (the shell model, or the C3D10
//! solid model when the deck has solids; both behind [`DeckModel`]), runs its procedure, and
//! collects what `*NODE PRINT` / `*NODE FILE` asked for.
//!
//! `*STATIC` with NLGEOM follows the load factor `lambda = A(t)` (ramp `t / T` or the step's
//! `*AMPLITUDE`) by load control: `DIRECT` in fixed increments, otherwise adaptive increments
//! from the initial one; without NLGEOM the response is linear about the reference state.
//! `RIKS` is arc-length continuation in the load proportionality factor (reported as the time).
//! Each step starts from the state the previous one reached. Prescribed displacements are
//! `u = lambda ubar` in every step, so a DOF that is displaced at the start of a step cannot
//! become prescribed in it (an error says so). Reactions follow ABAQUS: `RF = f_int - f_ext` at
//! fixed DOFs (the force the support applies), zero elsewhere. `*FREQUENCY` computes natural
//! frequencies (consistent mass, shift-invert, `manta_dynamics::natural_frequencies`) about
//! the state at the start of the step and leaves that state to the next step. `*DYNAMIC`
//! integrates the equations of motion in time ([`crate::dynamic`]) from the state and velocity
//! reached; its increments are printed as those of a static step.

use std::collections::{BTreeMap, HashMap};

use manta_dynamics::{natural_frequencies, DynamicProblem, Mass, ModeOptions};
use manta_model::solid::{boundary_faces, tet10::FACES};
use manta_model::{ShellModel, StructuralModel};
use manta_solvers::{
    linear_response, trace_path, ArcLengthKind, PathControl, PathOptions, PathResult, StepDecision,
    Termination,
};
use serde::Serialize;

use crate::build_shell::build_shell_step;
use crate::build_solid::build_solid_step;
use crate::deck::{Deck, NodeOutput, Procedure, StaticKind, Step};
use crate::dynamic::dynamic_step;
use crate::InpError;

/// Memory the subspace iteration of a `*FREQUENCY` step may take (4 GiB).
pub const MAX_FREQUENCY_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// One printed node at one increment.
#[derive(Clone, Debug, Serialize)]
pub struct PrintRow {
    /// Step number (1-based).
    pub step: usize,
    pub increment: usize,
    /// Step time (s), or the load proportionality factor in a Riks step.
    pub time: f64,
    pub node: i64,
    pub set: String,
    pub u: Option<[f64; 3]>,
    pub rf: Option<[f64; 3]>,
}

/// How a step ended.
#[derive(Clone, Debug, Serialize)]
pub struct StepReport {
    pub name: String,
    pub procedure: String,
    pub completed: bool,
    pub increments: usize,
    pub final_time: f64,
    /// Why the step stopped early or was not executed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    #[serde(rename = "frequencies_Hz", skip_serializing_if = "Option::is_none")]
    pub frequencies_hz: Option<Vec<f64>>,
    /// `*DYNAMIC`: largest relative energy-balance error `|T + U - W + D - E0| / scale` over
    /// the step (manta-dynamics' audit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance_error: Option<f64>,
    /// `*DYNAMIC`: scheme, increments accepted / rejected / cut, Newton iterations.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integration: Option<String>,
}

/// Displacement state of one converged increment (for VTU series).
#[derive(Clone, Debug)]
pub struct Frame {
    pub step: usize,
    pub increment: usize,
    /// Total time over the steps (s).
    pub total_time: f64,
    /// Displacement per model node (mm).
    pub displacement: Vec<[f64; 3]>,
}

/// Results of all steps.
pub struct RunResult {
    pub steps: Vec<StepReport>,
    pub rows: Vec<PrintRow>,
    pub frames: Vec<Frame>,
    /// Reference nodes and triangles of the shell model (for VTU output).
    pub nodes: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
    pub warnings: Vec<String>,
    pub wall_s: f64,
}

impl RunResult {
    /// Whether every step completed.
    pub fn completed(&self) -> bool {
        self.steps.iter().all(|s| s.completed)
    }

    /// Last printed values per node set: node displacements and the total reaction.
    pub fn last_per_set(&self) -> BTreeMap<String, SetSummary> {
        let mut out: BTreeMap<String, SetSummary> = BTreeMap::new();
        let mut last: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
        for r in &self.rows {
            let k = last.entry(&r.set).or_insert((r.step, r.increment));
            if (r.step, r.increment) > *k {
                *k = (r.step, r.increment);
            }
        }
        for r in &self.rows {
            if last[r.set.as_str()] != (r.step, r.increment) {
                continue;
            }
            let s = out.entry(r.set.clone()).or_default();
            s.step = r.step;
            s.increment = r.increment;
            s.time = r.time;
            if let Some(u) = r.u {
                s.u.push([r.node as f64, u[0], u[1], u[2]]);
            }
            if let Some(rf) = r.rf {
                let t = s.rf_total.get_or_insert([0.0; 3]);
                for i in 0..3 {
                    t[i] += rf[i];
                }
            }
        }
        out
    }
}

/// Last printed state of a node set.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SetSummary {
    pub step: usize,
    pub increment: usize,
    pub time: f64,
    /// `[node, u1, u2, u3]` (mm).
    pub u: Vec<[f64; 4]>,
    /// Sum of RF over the set (N), when RF was requested.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rf_total: Option<[f64; 3]>,
}

/// Load factor as a function of step time.
pub(crate) fn load_factor(
    deck: &Deck,
    amplitude: &Option<String>,
    t: f64,
    period: f64,
    total0: f64,
) -> f64 {
    match amplitude {
        None => t / period,
        Some(name) => {
            let a = &deck.amplitudes[name];
            a.value(if a.total_time { total0 + t } else { t })
        }
    }
}

fn procedure_name(p: &Procedure) -> &'static str {
    match p {
        Procedure::Static {
            kind: StaticKind::Riks { .. },
            ..
        } => "static riks",
        Procedure::Static { .. } => "static",
        Procedure::Dynamic { .. } => "dynamic",
        Procedure::Frequency { .. } => "frequency",
    }
}

/// The model of a step behind one pointer, shell or solid: a [`StructuralModel`] (the full
/// displacement, the full residual with the reactions at fixed DOFs, strain energy and mass).
pub trait DeckModel: StructuralModel {}

impl<M: StructuralModel> DeckModel for M {}

impl DynamicProblem for dyn DeckModel {
    /// Strain energy (mJ) for the energy audit of dynamic steps.
    fn strain_energy_of(&self, u: &[f64], lambda: f64) -> Option<f64> {
        self.total_strain_energy(u, lambda).ok()
    }
}

/// The model of one step (shell or solid) with its id maps.
pub struct StepBuild {
    pub model: Box<dyn DeckModel>,
    /// Deck node id of each model node.
    pub node_ids: Vec<i64>,
    pub index_of: HashMap<i64, usize>,
    pub amplitude: Option<String>,
    /// Reference nodes and surface triangles (for VTU output).
    pub nodes: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
    /// Deck element id of each model element (shell triangle or tetrahedron).
    pub element_ids: Vec<i64>,
    pub warnings: Vec<String>,
}

/// Solver messages name model DOFs (`dof 461`) and elements (`element 12`), 0-based: each
/// gets its deck node and DOF, or deck element id, appended (`dof 461 [DOF 3 of node 155]`).
pub fn in_deck_terms(text: &str, node_ids: &[i64], element_ids: &[i64]) -> String {
    let mut out = String::with_capacity(text.len() + 32);
    let mut rest = text;
    while let Some(k) = rest.find(['d', 'e']) {
        let (head, tail) = rest.split_at(k);
        out.push_str(head);
        let word = ["dof ", "element "]
            .into_iter()
            .find(|w| tail.starts_with(w));
        let preceded = out.chars().last().is_none_or(|c| !c.is_alphanumeric());
        let Some(word) = word.filter(|_| preceded) else {
            out.push_str(&tail[..1]);
            rest = &tail[1..];
            continue;
        };
        let digits: String = tail[word.len()..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        out.push_str(&tail[..word.len() + digits.len()]);
        rest = &tail[word.len() + digits.len()..];
        let Ok(i) = digits.parse::<usize>() else {
            continue;
        };
        let deck = if word == "dof " {
            node_ids
                .get(i / 3)
                .map(|n| format!(" [DOF {} of node {n}]", i % 3 + 1))
        } else {
            element_ids.get(i).map(|e| format!(" [deck element {e}]"))
        };
        out.push_str(&deck.unwrap_or_default());
    }
    out.push_str(rest);
    out
}

/// Builds the model of step `step`: shells or C3D10 solids, whichever the deck has.
pub fn build_step(deck: &Deck, step: usize) -> Result<StepBuild, InpError> {
    if deck.has_solids() {
        let b = build_solid_step(deck, step)?;
        // the boundary surface, corner triangles of the exterior faces
        let tets: Vec<[usize; 10]> = b.model.elements.iter().map(|e| e.nodes).collect();
        let triangles = boundary_faces(&tets)
            .into_iter()
            .map(|(e, f)| std::array::from_fn(|k| tets[e][FACES[f][k]]))
            .collect();
        Ok(StepBuild {
            nodes: b.model.nodes.clone(),
            triangles,
            model: Box::new(b.model),
            node_ids: b.node_ids,
            index_of: b.index_of,
            amplitude: b.amplitude,
            element_ids: b.tet_elements,
            warnings: b.warnings,
        })
    } else {
        let b = build_shell_step(deck, step)?;
        Ok(StepBuild {
            nodes: b.model.mesh.nodes.clone(),
            triangles: b.model.mesh.triangles.clone(),
            model: Box::new(b.model),
            node_ids: b.node_ids,
            index_of: b.index_of,
            amplitude: b.amplitude,
            element_ids: b.triangle_elements,
            warnings: b.warnings,
        })
    }
}

struct Printer<'a> {
    deck: &'a Deck,
    build: &'a StepBuild,
    step: usize,
    warnings: Vec<String>,
}

impl Printer<'_> {
    #[allow(clippy::too_many_arguments)]
    fn print(
        &mut self,
        outputs: &[NodeOutput],
        increment: usize,
        last: bool,
        time: f64,
        u_full: &[f64],
        reaction: &[f64],
        rows: &mut Vec<PrintRow>,
    ) {
        let fixed = self.build.model.fixed_dofs().unwrap_or_default();
        for o in outputs.iter().filter(|o| !o.to_file) {
            let due = (o.frequency > 0 && increment.is_multiple_of(o.frequency)) || last;
            if !due {
                continue;
            }
            let (set, ids): (String, Vec<i64>) = match &o.nset {
                Some(n) => (
                    n.clone(),
                    self.deck.nsets.get(n).cloned().unwrap_or_default(),
                ),
                None => ("ALL".into(), self.build.node_ids.clone()),
            };
            let mut outside = 0;
            for id in ids {
                let Some(&k) = self.build.index_of.get(&id) else {
                    outside += 1;
                    continue;
                };
                let pick = |v: &[f64], mask: bool| -> [f64; 3] {
                    std::array::from_fn(|c| {
                        let d = 3 * k + c;
                        if mask && !fixed[d] {
                            0.0
                        } else {
                            v[d]
                        }
                    })
                };
                rows.push(PrintRow {
                    step: self.step + 1,
                    increment,
                    time,
                    node: id,
                    set: set.clone(),
                    u: o.u.then(|| pick(u_full, false)),
                    rf: o.rf.then(|| pick(reaction, true)),
                });
            }
            if outside > 0 && increment == 1 {
                self.warnings.push(format!(
                    "step {}: *NODE PRINT set {set}: {outside} node(s) are not in the model (e.g. S6 mid-side nodes) and are not printed",
                    self.step + 1
                ));
            }
        }
    }
}

/// Validates every NSET named by the output requests.
fn check_outputs(deck: &Deck) -> Result<(), InpError> {
    for s in &deck.steps {
        for o in &s.node_outputs {
            if let Some(n) = &o.nset {
                if !deck.nsets.contains_key(n) {
                    return Err(InpError::at(
                        &s.at,
                        "NODE PRINT",
                        format!("NSET={n} is not defined"),
                    ));
                }
            }
        }
    }
    Ok(())
}
/// What a step hands to the next.
#[derive(Default)]
struct RunState {
    /// Full displacement reached (`None`: the reference state).
    u: Option<Vec<f64>>,
    /// Velocity at the end of a *DYNAMIC step (a static step ends at rest).
    v: Option<Vec<f64>>,
    /// Total time at the end of the steps run (s).
    total_time: f64,
}

/// The converged increments of a static or dynamic step and how it ended.
struct StepOutcome {
    /// Converged `(time, lambda, u)` of the step.
    points: Vec<(f64, f64, Vec<f64>)>,
    /// Inertia force `M a` of every point (`*DYNAMIC`; empty in a static step).
    inertia: Vec<Vec<f64>>,
    message: Option<String>,
    completed: bool,
    energy_balance_error: Option<f64>,
    integration: Option<String>,
}

impl StepOutcome {
    /// The outcome of a static step: no inertia, no energy audit.
    fn without_inertia(
        points: Vec<(f64, f64, Vec<f64>)>,
        message: Option<String>,
        completed: bool,
    ) -> Self {
        StepOutcome {
            points,
            inertia: Vec::new(),
            message,
            completed,
            energy_balance_error: None,
            integration: None,
        }
    }

    /// The report of step `name` run by `procedure`.
    fn into_report(self, name: String, procedure: String) -> StepReport {
        StepReport {
            name,
            procedure,
            completed: self.completed,
            increments: self.points.len(),
            final_time: self.points.last().map_or(0.0, |p| p.0),
            message: self.message,
            frequencies_hz: None,
            energy_balance_error: self.energy_balance_error,
            integration: self.integration,
        }
    }
}

/// Runs every step of a shell or C3D10 solid deck.
pub fn run_deck(deck: &Deck) -> Result<RunResult, InpError> {
    let start = std::time::Instant::now();
    if deck.steps.is_empty() {
        return Err(InpError::Model("deck has no *STEP".into()));
    }
    check_outputs(deck)?;
    let mut result = RunResult {
        steps: Vec::new(),
        rows: Vec::new(),
        frames: Vec::new(),
        nodes: Vec::new(),
        triangles: Vec::new(),
        warnings: deck.warnings.clone(),
        wall_s: 0.0,
    };
    let mut state = RunState::default();
    for k in 0..deck.steps.len() {
        if !run_step(deck, k, &mut state, &mut result)? {
            break;
        }
    }
    result.wall_s = start.elapsed().as_secs_f64();
    Ok(result)
}

/// Runs step `k` from `state` into `result` and advances `state` to the step's end; whether
/// the step completed (the steps after an incomplete one are not run).
fn run_step(
    deck: &Deck,
    k: usize,
    state: &mut RunState,
    result: &mut RunResult,
) -> Result<bool, InpError> {
    let step = &deck.steps[k];
    let procedure = step.procedure.clone().expect("parser requires a procedure");
    let name = procedure_name(&procedure).to_string();
    if let Procedure::Frequency { count, shift } = procedure {
        let mut build = build_into(deck, k, result)?;
        let (frequencies, fewer) =
            frequency_step(deck, k, &mut build, state.u.as_deref(), count, shift)?;
        if let Some(w) = &fewer {
            result.warnings.push(w.clone());
        }
        result.steps.push(StepReport {
            name: step.name.clone(),
            procedure: name,
            completed: true,
            increments: 1,
            final_time: 0.0,
            message: fewer,
            frequencies_hz: Some(frequencies),
            energy_balance_error: None,
            integration: None,
        });
        // a perturbation step: the next step starts from the same base state
        return Ok(true);
    }
    let mut build = build_into(deck, k, result)?;
    let u0 = start_state(step, &build, state.u.as_deref())?;
    let outcome = if let Procedure::Dynamic { .. } = procedure {
        let o = dynamic_step(
            deck,
            k,
            &mut build,
            &u0,
            state.v.as_deref(),
            state.total_time,
            &mut result.warnings,
        )?;
        state.v = Some(o.velocity);
        StepOutcome {
            points: o.points,
            inertia: o.inertia,
            message: o.message,
            completed: o.completed,
            energy_balance_error: Some(o.energy_balance_error),
            integration: Some(o.summary),
        }
    } else {
        state.v = None;
        let Procedure::Static { kind, period } = procedure else {
            unreachable!()
        };
        let amplitude = build.amplitude.clone();
        let total_time = state.total_time;
        StaticStep {
            deck,
            step,
            kind,
            period,
            amplitude,
            total_time,
        }
        .run(&mut build, &u0)?
    };
    let last_full = record_increments(deck, k, &build, &outcome, state.total_time, result)?;
    let report = outcome.into_report(step.name.clone(), name);
    let completed = report.completed;
    state.total_time += report.final_time;
    result.steps.push(report);
    if let Some(f) = last_full {
        state.u = Some(f);
    }
    Ok(completed)
}

/// The model of step `k` with its warnings moved into `result`; the first model built also
/// gives `result` its reference nodes and triangles (for VTU output).
fn build_into(deck: &Deck, k: usize, result: &mut RunResult) -> Result<StepBuild, InpError> {
    let mut build = build_step(deck, k)?;
    result.warnings.append(&mut build.warnings);
    if result.nodes.is_empty() {
        result.nodes = std::mem::take(&mut build.nodes);
        result.triangles = std::mem::take(&mut build.triangles);
    }
    Ok(build)
}

/// Displacement at the start of `step`: `u_state`, or the reference. A DOF the step
/// prescribes must not be displaced there, since prescribed values start from zero.
fn start_state(
    step: &Step,
    build: &StepBuild,
    u_state: Option<&[f64]>,
) -> Result<Vec<f64>, InpError> {
    let n = build.model.num_dofs();
    let u0 = u_state.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    if let Some(d) =
        (0..n).find(|&d| build.model.fixed_dofs().is_some_and(|f| f[d]) && u0[d].abs() > 1e-12)
    {
        return Err(InpError::at(&step.at, "STEP", format!(
            "DOF {} of node {} is prescribed in this step but already displaced by {:.6e} mm at its start; manta prescribes u = lambda * ubar from zero in every step (hold it free or prescribe it in one step)",
            d % 3 + 1,
            build.node_ids[d / 3],
            u0[d]
        )));
    }
    Ok(u0)
}

/// A `*STATIC` step and what its increments are measured against.
struct StaticStep<'a> {
    deck: &'a Deck,
    step: &'a Step,
    kind: StaticKind,
    period: f64,
    /// The amplitude the step's changes follow (`None`: ramp).
    amplitude: Option<String>,
    /// Total time at the start of the step (s).
    total_time: f64,
}

impl StaticStep<'_> {
    /// Runs the step from `u0`: linear without NLGEOM; with it Riks, load control along the
    /// ramp, or one load-control increment per time increment along a tabular amplitude.
    fn run(&self, build: &mut StepBuild, u0: &[f64]) -> Result<StepOutcome, InpError> {
        let step = self.step;
        if step.step_amplitude == Some(true) {
            return Err(InpError::at(
                &step.at,
                "STEP",
                "AMPLITUDE=STEP in a *STATIC step is not supported (static loads are ramped or follow an *AMPLITUDE)",
            ));
        }
        let riks = matches!(self.kind, StaticKind::Riks { .. });
        if riks && self.amplitude.is_some() {
            return Err(InpError::at(
                &step.at,
                "STEP",
                "a Riks step takes no AMPLITUDE",
            ));
        }
        if !step.nlgeom {
            if riks {
                return Err(InpError::at(
                    &step.at,
                    "STEP",
                    "RIKS needs NLGEOM (a linear analysis has no load path to follow)",
                ));
            }
            return self.linear(build);
        }
        let popts = path_options(step.max_increments);
        match self.kind {
            StaticKind::Riks { .. } => self.riks(build, u0, popts),
            StaticKind::Direct { .. } | StaticKind::Automatic { .. }
                if self.amplitude.is_none() =>
            {
                Ok(self.ramp(build, u0, popts))
            }
            StaticKind::Direct { dt } | StaticKind::Automatic { dt0: dt, .. } => {
                self.tabular(build, u0, popts, dt)
            }
        }
    }

    /// Without NLGEOM: the linear responses at load factors 0 and 1 about the reference state,
    /// interpolated at the load factor of every time increment.
    fn linear(&self, build: &mut StepBuild) -> Result<StepOutcome, InpError> {
        let (deck, step, period, amplitude) = (self.deck, self.step, self.period, &self.amplitude);
        let err = |e: manta_solvers::SolveError| {
            InpError::Model(in_deck_terms(
                &format!("step {}: linear solve failed: {e}", step.name),
                &build.node_ids,
                &build.element_ids,
            ))
        };
        let ua = linear_response(&mut *build.model, 0.0).map_err(err)?;
        let ub = linear_response(&mut *build.model, 1.0).map_err(err)?;
        let dt = match self.kind {
            StaticKind::Direct { dt } => dt,
            StaticKind::Automatic { dt0, .. } => dt0,
            StaticKind::Riks { .. } => unreachable!(),
        };
        let mut points: Vec<(f64, f64, Vec<f64>)> = Vec::new();
        let mut message = None;
        let mut completed = true;
        let mut t = 0.0;
        // INC bounds the increments (and the memory they take) as in NLGEOM steps
        while t < period * (1.0 - 1e-12) && points.len() < step.max_increments {
            t = (t + dt).min(period);
            let l = load_factor(deck, amplitude, t, period, self.total_time);
            let u: Vec<f64> = ua.iter().zip(&ub).map(|(a, b)| a + l * (b - a)).collect();
            points.push((t, l, u));
        }
        if t < period * (1.0 - 1e-12) {
            message = Some(format!(
                "INC={} increments used at time {t} of {period}: the time increment {dt} needs more",
                step.max_increments
            ));
            completed = false;
        }
        Ok(StepOutcome::without_inertia(points, message, completed))
    }

    /// `RIKS`: arc-length continuation from `u0` in the load proportionality factor (reported
    /// as the time), the arc lengths relative to the size of the linear response.
    fn riks(
        &self,
        build: &mut StepBuild,
        u0: &[f64],
        mut popts: PathOptions,
    ) -> Result<StepOutcome, InpError> {
        let StaticKind::Riks {
            initial,
            period: arc_period,
            min,
            max,
            max_lpf,
        } = self.kind
        else {
            unreachable!("run dispatches Riks steps here")
        };
        let u_lin = linear_response(&mut *build.model, 1.0)
            .map_err(|e| InpError::Model(format!("step {}: {e}", self.step.name)))?;
        let scale = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
        let control = PathControl::ArcLength {
            initial_step: initial / arc_period * scale,
            min_step: min / arc_period * scale,
            max_step: max / arc_period * scale,
            kind: ArcLengthKind::Cylindrical,
        };
        let goal = max_lpf.unwrap_or(f64::INFINITY);
        popts.lambda_max = goal;
        let mut seen = Vec::new();
        let r = trace_path(&mut *build.model, u0, 0.0, control, &popts, &mut |p| {
            seen.push((p.lambda, p.lambda, p.u.clone()));
            StepDecision::Continue
        });
        let points: Vec<(f64, f64, Vec<f64>)> = seen.into_iter().skip(1).collect();
        let got = points.last().map_or(0.0, |p| p.1);
        let mut message = stop_message(&r, goal, got, self.step.max_increments, build)
            .filter(|_| max_lpf.is_some() || !matches!(r.termination, Termination::MaxSteps));
        if max_lpf.is_none() && matches!(r.termination, Termination::MaxSteps) {
            message = None;
        }
        let completed = message.is_none();
        Ok(StepOutcome::without_inertia(points, message, completed))
    }

    /// Along the ramp (no amplitude): load control from `u0` to load factor 1, in fixed
    /// (`DIRECT`) or adaptive increments.
    fn ramp(&self, build: &mut StepBuild, u0: &[f64], mut popts: PathOptions) -> StepOutcome {
        let period = self.period;
        let (step_l, adaptive) = match self.kind {
            StaticKind::Direct { dt } => (dt / period, false),
            StaticKind::Automatic { dt0, .. } => (dt0 / period, true),
            StaticKind::Riks { .. } => unreachable!(),
        };
        popts.adaptive = adaptive;
        popts.lambda_max = 1.0;
        let mut seen = Vec::new();
        let r = trace_path(
            &mut *build.model,
            u0,
            0.0,
            PathControl::Load { step: step_l },
            &popts,
            &mut |p| {
                seen.push((p.lambda * period, p.lambda, p.u.clone()));
                StepDecision::Continue
            },
        );
        let points: Vec<(f64, f64, Vec<f64>)> = seen.into_iter().skip(1).collect();
        let got = points.last().map_or(0.0, |p| p.1);
        let message = stop_message(&r, 1.0, got, self.step.max_increments, build);
        let completed = message.is_none() && got >= 1.0 - 1e-9;
        StepOutcome::without_inertia(points, message, completed)
    }

    /// Along a tabular amplitude: one load-control increment from `u0` per time increment
    /// `dt`, to the amplitude's load factor at the increment's end.
    fn tabular(
        &self,
        build: &mut StepBuild,
        u0: &[f64],
        mut popts: PathOptions,
        dt: f64,
    ) -> Result<StepOutcome, InpError> {
        let (deck, step, period, amplitude) = (self.deck, self.step, self.period, &self.amplitude);
        let total_time = self.total_time;
        let mut points: Vec<(f64, f64, Vec<f64>)> = Vec::new();
        let mut message = None;
        popts.adaptive = true;
        let mut t = 0.0;
        let mut u = u0.to_vec();
        let mut l = load_factor(deck, amplitude, 0.0, period, total_time);
        if l != 0.0 {
            return Err(InpError::at(&step.at, "STEP", format!("the step's amplitude starts at {l}, not 0; manta needs the changing loads to start from their previous values")));
        }
        while t < period * (1.0 - 1e-12) && points.len() < step.max_increments {
            let t1 = (t + dt).min(period);
            let l1 = load_factor(deck, amplitude, t1, period, total_time);
            let dl = l1 - l;
            if dl != 0.0 {
                let o = PathOptions {
                    max_steps: 1,
                    lambda_max: l1.max(l),
                    lambda_min: l1.min(l),
                    ..popts
                };
                let mut got = None;
                let r = trace_path(
                    &mut *build.model,
                    &u,
                    l,
                    PathControl::Load { step: dl },
                    &o,
                    &mut |p| {
                        if p.step > 0 {
                            got = Some(p.u.clone());
                        }
                        StepDecision::Continue
                    },
                );
                match got {
                    Some(v) => u = v,
                    None => {
                        message = stop_message(&r, l1, l, step.max_increments, build)
                            .or(Some(format!("increment at time {t1} did not converge")));
                        break;
                    }
                }
            }
            t = t1;
            l = l1;
            points.push((t, l, u.clone()));
        }
        if message.is_none() && t < period * (1.0 - 1e-12) {
            message = Some(format!(
                "INC={} increments used at time {t}",
                step.max_increments
            ));
        }
        let completed = message.is_none();
        Ok(StepOutcome::without_inertia(points, message, completed))
    }
}

/// Path-following options of an NLGEOM static step of at most `max_increments` increments.
fn path_options(max_increments: usize) -> PathOptions {
    let mut popts = PathOptions {
        max_steps: max_increments,
        locate_critical: false,
        probe_limit_points: false,
        // a deck's displacement-controlled increments may snap to the next
        // equilibrium, as in ABAQUS/CalculiX (Riks traces the path instead)
        check_jumps: false,
        ..PathOptions::default()
    };
    popts.newton.max_iter = 25;
    popts
}

/// Why the path `r` traced towards load factor `lambda_goal` stopped short (`got`: the last
/// converged load factor), in deck terms; `None` when it did not.
fn stop_message(
    r: &PathResult,
    lambda_goal: f64,
    got: f64,
    max_increments: usize,
    build: &StepBuild,
) -> Option<String> {
    match &r.termination {
        Termination::NotConverged { step: s, lambda, residual_norm, reason } => Some(format!(
            "increment {s} did not converge at load factor {lambda:.6} (residual {residual_norm:.3e} N): {}; last converged load factor {got:.6}",
            in_deck_terms(reason, &build.node_ids, &build.element_ids)
        )),
        Termination::MaxSteps if got < lambda_goal - 1e-9 => Some(format!(
            "INC={max_increments} increments used before the end of the step (load factor {got:.6})"
        )),
        Termination::CriticalPoint { .. } => Some(format!("stopped at a critical point at load factor {got:.6}")),
        _ => None,
    }
}

/// Prints and records (as VTU frames) every converged increment of step `k`, the reactions
/// with the inertia forces of a dynamic step added; the full displacement of the last one.
fn record_increments(
    deck: &Deck,
    k: usize,
    build: &StepBuild,
    outcome: &StepOutcome,
    total_time: f64,
    result: &mut RunResult,
) -> Result<Option<Vec<f64>>, InpError> {
    let step = &deck.steps[k];
    let mut printer = Printer {
        deck,
        build,
        step: k,
        warnings: Vec::new(),
    };
    let count = outcome.points.len();
    let mut last_full = None;
    for (i, (t, l, u)) in outcome.points.iter().enumerate() {
        let full = build.model.full_displacement(u, *l);
        let mut r = build
            .model
            .full_residual(u, *l)
            .map_err(|e| InpError::Model(format!("step {}: reaction: {e}", step.name)))?;
        if let Some(ma) = outcome.inertia.get(i) {
            for (rd, f) in r.iter_mut().zip(ma) {
                *rd += f;
            }
        }
        printer.print(
            &step.node_outputs,
            i + 1,
            i + 1 == count,
            *t,
            &full,
            &r,
            &mut result.rows,
        );
        result.frames.push(Frame {
            step: k + 1,
            increment: i + 1,
            total_time: total_time + t,
            displacement: full.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        });
        last_full = Some(full);
    }
    result.warnings.append(&mut printer.warnings);
    Ok(last_full)
}

/// `*FREQUENCY`: the lowest `count` natural frequencies (Hz, ascending; nearest `shift` Hz
/// when given) of the consistent-mass model about the base state, the state at the start of
/// the step (the end of the previous step, or the reference). The step is a perturbation: its
/// own loads would have no effect (refused), prescribed values must be those already reached.
/// A model with fewer free DOFs than `count` has fewer modes: they are returned with a warning
/// (the second value; `manta solve` prints the warnings on stderr and in its JSON summary).
fn frequency_step(
    deck: &Deck,
    k: usize,
    build: &mut StepBuild,
    u_state: Option<&[f64]>,
    count: usize,
    shift: Option<f64>,
) -> Result<(Vec<f64>, Option<String>), InpError> {
    let step = &deck.steps[k];
    if let Some(at) = step
        .cloads
        .iter()
        .map(|l| &l.at)
        .chain(step.dloads.iter().map(|l| &l.at))
        .next()
    {
        return Err(InpError::at(at, "FREQUENCY", "loads in a *FREQUENCY step have no effect on the natural frequencies: move them to a *STATIC step before it"));
    }
    let n = build.model.num_dofs();
    let u = u_state.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    // At lambda = 1 the step's model holds every load and prescribed value of the previous step
    // (nothing changes in this step); before the first step the reference state is lambda = 0.
    let lambda = if k == 0 { 0.0 } else { 1.0 };
    let full = build.model.full_displacement(&u, lambda);
    let fixed = build.model.fixed_dofs().unwrap_or_default().to_vec();
    if let Some(d) =
        (0..n).find(|&d| fixed[d] && (full[d] - u[d]).abs() > 1e-9 * (1.0 + u[d].abs()))
    {
        return Err(InpError::at(&step.at, "STEP", format!(
            "*FREQUENCY step prescribes DOF {} of node {} to {:.6e} mm, but the base state has {:.6e} mm: a frequency step is a perturbation about the state reached (prescribe displacements in a *STATIC step before it)",
            d % 3 + 1, build.node_ids[d / 3], full[d], u[d]
        )));
    }
    let n_free = fixed.iter().filter(|&&f| !f).count();
    // the block iteration keeps about 2 count vectors of n values several times over
    let block = n_free.min((2 * count).max(count + 8));
    let bytes = 4.0 * 8.0 * block as f64 * n as f64;
    if bytes > MAX_FREQUENCY_BYTES {
        return Err(InpError::at(&step.at, "FREQUENCY", format!(
            "{count} eigenvalues of a model with {n_free} free DOFs would need about {:.1} GiB for the subspace iteration, more than the {:.0} GiB allowed: ask for fewer",
            bytes / (1u64 << 30) as f64,
            MAX_FREQUENCY_BYTES / (1u64 << 30) as f64
        )));
    }
    let mass = Mass::Consistent(build.model.consistent_mass());
    let opts = ModeOptions {
        shift_hz: shift.unwrap_or(0.0),
        ..ModeOptions::default()
    };
    let modes =
        natural_frequencies(&mut *build.model, &mass, &u, lambda, count, &opts).map_err(|e| {
            InpError::at(
                &step.at,
                "FREQUENCY",
                in_deck_terms(
                    &format!("modal analysis failed: {e} (a *DENSITY is needed for the mass)"),
                    &build.node_ids,
                    &build.element_ids,
                ),
            )
        })?;
    let frequencies: Vec<f64> = modes.iter().map(|m| m.frequency_hz).collect();
    let fewer = (frequencies.len() < count).then(|| {
        format!(
            "{}: *FREQUENCY asked for {count} eigenvalues, step {} gives {}: the model has {n_free} free DOFs",
            step.at,
            step.name,
            frequencies.len()
        )
    });
    Ok((frequencies, fewer))
}

/// Convenience for tests and tools: the shell model of step 1.
pub fn first_step_model(deck: &Deck) -> Result<ShellModel, InpError> {
    Ok(build_shell_step(deck, 0)?.model)
}

#[cfg(test)]
mod tests {
    use super::in_deck_terms;

    #[test]
    fn model_dofs_and_elements_get_their_deck_ids() {
        let nodes = [10, 20, 30];
        let elements = [7, 9];
        assert_eq!(
            in_deck_terms(
                "broke down at dof 5 (pivot); element 1: degenerate; 3 dofs, undof 2, dof 99",
                &nodes,
                &elements
            ),
            "broke down at dof 5 [DOF 3 of node 20] (pivot); element 1 [deck element 9]: degenerate; 3 dofs, undof 2, dof 99"
        );
    }
}
