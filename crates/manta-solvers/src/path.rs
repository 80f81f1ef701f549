//! Path following (continuation) of `r(u, λ) = 0`.
//!
//! Every step is a tangent predictor followed by a bordered Newton corrector
//! ([`crate::newton`]) closed by a [`StepConstraint`] built from the [`PathControl`]:
//!
//! * **Predictor**: at the last converged point solve `K b = q`. For arc-length,
//!   `Δλ = ±Δs / √(b·b + ψ²‖q‖²)`, `Δu = Δλ b`, with the sign of `Δu_prev·b + ψ²‖q‖² Δλ_prev`
//!   (Feng's angle criterion with the previous converged increment; first step:
//!   `opts.initial_direction`). A corrector that converges behind the last point
//!   (`Δu·Δu_pred + ψ²‖q‖² Δλ Δλ_pred <= 0`, the other intersection of the constraint with
//!   the path) is a failed attempt: the step is cut instead of reversing the trace. For the other controls the linearised constraint gives
//!   `Δλ = -g(u0, λ0) / (∂g/∂u·b + ∂g/∂λ)`, `Δu = Δλ b` (load control: `Δλ = step`; displacement
//!   control: `Δλ = step / b[dof]`).
//! * **Step size**: after a converged step the size is multiplied by
//!   `√(desired_iterations / effort)` clamped to `[0.5, 2]`, where the effort is the number of
//!   Newton corrections; with tangent reuse, whose corrections are cheap and converge
//!   linearly, it is the number of fresh factorisations plus a quarter of the corrections
//!   (rounded up), so a step whose held tangent converges without refreshing can grow; on failure it is halved, up to
//!   `max_cuts` times per step. For arc-length the size stays in `[min_step, max_step]`; for
//!   load, displacement and custom control it is a multiple in `[2^-max_cuts, g]` of the
//!   nominal step, `g = max_step_growth` (default 1: the nominal step is never exceeded). Load and displacement steps are signed
//!   as given; `initial_direction` only orients the first arc-length step.
//! * **Folds** (option `anticipate_folds`, load control): at every converged point the
//!   smallest tangent eigenvalue and its rate along the path predict where the branch ends
//!   ([`crate::fold`]); a step that would pass that fold is shortened towards it, and within
//!   the resolution one step just past it, with a small Newton budget, decides: if it fails
//!   the trace ends there without cuts.
//! * **Stability**: the negative pivot count of the full tangent (with low-rank terms) is
//!   recorded at every converged point; a change between consecutive points of the same branch
//!   is a critical point, located and classified by [`crate::critical`].
//! * Under load or custom control a step that fails at the smallest size is followed (option
//!   `probe_limit_points`) by a probe with cylindrical arc-length steps of 1, 2, 4, 8, 16 times
//!   the last increment norm from the last point; if a probe crosses a change of the negative
//!   count (displacement control is not probed: its turning points are not visible in the
//!   inertia of `K`) the critical point is
//!   located and the trace stops with [`Termination::CriticalPoint`] (e.g. pressure control at
//!   a limit point).
//! * **Branch switching** (option `branch_switch`): after a critical point classified as a
//!   bifurcation, with the unit null vector `φ` (sign chosen so that its largest-magnitude
//!   component is positive) at the bracket equilibrium `x_c` nearest singularity, the bordered
//!   Newton is solved with the constraint `φ·(u - u_c) = η`, `η = branch_switch_scale ·
//!   ‖Δu_last‖` (predictor `u_c + η φ`, `λ_c`). The converged point starts a new branch
//!   (`PathPoint::branch + 1`; inertia changes across branches are not critical points) and
//!   the trace continues with the same control, the previous increment being `x - x_c`
//!   (so arc-length keeps moving away from the fundamental path).
//! * **Stops**: the observer sees every point; then `stop_on_critical`, then
//!   `lambda_min/lambda_max` are checked.
//! * **Jump check** (option `check_jumps`, load/displacement/custom control): if the corrector
//!   moved far from the predictor (`‖u1 - u_pred‖ > 0.25 ‖u1 - u0‖`), the equilibrium half way
//!   (`‖u - u0‖ = ½‖u1 - u0‖`, cylinder centred at the last point) is solved. The step is
//!   rejected as a snap-through jump (and cut) if that fails, if its negative count is neither
//!   that of `u0` nor of `u1`, or if the controlled quantity (`λ` for load control, `u[dof]`
//!   for displacement control) at the midpoint is outside the range of the step (±10 %): the
//!   control variable must be monotone along an accepted step.

use std::ops::ControlFlow;

use crate::arc_length::{ArcLengthConstraint, ArcLengthKind};
use crate::constraint::{DofControl, HyperplaneConstraint, LoadControl, StepConstraint};
use crate::critical::{analyze_critical, CriticalKind, CriticalPoint, Detection};
use crate::eigen::full_tangent_eigen;
use crate::error::{linalg_text, SolveError};
use crate::fold::{plan, FoldAnticipation, FoldPlan, FoldWatch};
use crate::newton::{newton_core, NewtonOptions, NewtonOutcome};
use crate::problem::{dot, norm, Problem, Tangent};

/// What the caller of a custom control learns about the step to build.
#[derive(Debug, Clone, Copy)]
pub struct CustomStep<'a> {
    /// Step number (1-based).
    pub step: usize,
    /// Step-size fraction in `(0, 1]` (1 = nominal step; halved on failures).
    pub scale: f64,
    /// Last converged displacements.
    pub u0: &'a [f64],
    /// Last converged load factor.
    pub lambda0: f64,
}

/// Factory of per-step constraints for [`PathControl::Custom`] (e.g. volume control with a
/// target volume `V0 + scale·ΔV` per step).
pub type ConstraintFactory<'c, P> =
    Box<dyn FnMut(&CustomStep<'_>) -> Box<dyn StepConstraint<P> + 'c> + 'c>;

/// How each step of the path is controlled.
pub enum PathControl<'c, P: Problem + ?Sized> {
    /// Load control with increment `step` of `λ` (signed).
    Load {
        /// `Δλ` per step.
        step: f64,
    },
    /// Displacement control of one DOF with increment `step` (signed); `λ` is free.
    Dof {
        /// Controlled DOF.
        dof: usize,
        /// `Δu[dof]` per step.
        step: f64,
    },
    /// Arc-length control.
    ArcLength {
        /// First arc length `Δs`.
        initial_step: f64,
        /// Smallest arc length.
        min_step: f64,
        /// Largest arc length.
        max_step: f64,
        /// Constraint kind.
        kind: ArcLengthKind,
    },
    /// User constraint per step (e.g. volume/syringe control).
    Custom(ConstraintFactory<'c, P>),
}

/// Options of [`trace_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathOptions {
    /// Newton corrector options.
    pub newton: NewtonOptions,
    /// Maximum number of steps (default 100).
    pub max_steps: usize,
    /// Maximum number of step halvings per step (default 6).
    pub max_cuts: usize,
    /// Adapt the step size to the iteration count (default true).
    pub adaptive: bool,
    /// Desired Newton iterations per step (default 5).
    pub desired_iterations: usize,
    /// Sign (+1/-1) of `Δλ` of the first arc-length step (default +1).
    pub initial_direction: f64,
    /// Stop once `λ ≥ lambda_max` (load control lands exactly on it). Default +∞.
    pub lambda_max: f64,
    /// Stop once `λ ≤ lambda_min`. Default -∞.
    pub lambda_min: f64,
    /// Stop at the first critical point (default false).
    pub stop_on_critical: bool,
    /// Locate critical points by bisection (default true).
    pub locate_critical: bool,
    /// Bisection stops when the bracket is narrower than this fraction of the step secant
    /// (default 1e-4).
    pub critical_tolerance: f64,
    /// Maximum number of bisections (default 40).
    pub max_bisections: usize,
    /// `|φ·q| / (|φ||q|)` at or above this is a limit point, below a bifurcation (default 0.1).
    pub limit_point_threshold: f64,
    /// Number of eigenpairs near zero estimated at critical points (default 3).
    pub eigen_count: usize,
    /// Iterations of the eigen estimator (default 50).
    pub eigen_iterations: usize,
    /// Probe for a limit point when load/custom control fails (default true).
    pub probe_limit_points: bool,
    /// Switch to the bifurcated branch at bifurcations (default false).
    pub branch_switch: bool,
    /// Branch-switch amplitude: `η = scale · ‖Δu_last‖` along the unit null vector (default 0.5).
    pub branch_switch_scale: f64,
    /// Estimate the eigenvalue of the tangent nearest zero at every point (costly; default
    /// false).
    pub compute_min_eigen: bool,
    /// Reject load/displacement/custom steps whose corrector jumped to a distant equilibrium
    /// (snap-through), see [`trace_path`] (default true).
    pub check_jumps: bool,
    /// Largest step of load, displacement and custom control as a multiple of the nominal
    /// step (default 1: the nominal step is never exceeded).
    pub max_step_growth: f64,
    /// Under load control, predict where the branch ends from the smallest tangent eigenvalue
    /// and approach it instead of cutting failed steps (see [`crate::fold`]; default off).
    pub anticipate_folds: Option<FoldAnticipation>,
}

impl Default for PathOptions {
    fn default() -> Self {
        Self {
            newton: NewtonOptions::default(),
            max_steps: 100,
            max_cuts: 6,
            adaptive: true,
            desired_iterations: 5,
            initial_direction: 1.0,
            lambda_max: f64::INFINITY,
            lambda_min: f64::NEG_INFINITY,
            stop_on_critical: false,
            locate_critical: true,
            critical_tolerance: 1e-4,
            max_bisections: 40,
            limit_point_threshold: 0.1,
            eigen_count: 3,
            eigen_iterations: 50,
            probe_limit_points: true,
            branch_switch: false,
            branch_switch_scale: 0.5,
            compute_min_eigen: false,
            check_jumps: true,
            max_step_growth: 1.0,
            anticipate_folds: None,
        }
    }
}

/// A converged point of the path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPoint {
    /// Step number (0 = start point).
    pub step: usize,
    /// Displacements.
    pub u: Vec<f64>,
    /// Load factor.
    pub lambda: f64,
    /// Negative eigenvalue count of the full tangent (None if it could not be factorised).
    pub negative_pivots: Option<usize>,
    /// Newton iterations of the corrector.
    pub iterations: usize,
    /// Step size used (arc length, or `Δλ`, `Δu[dof]`, scale for custom control).
    pub arc_length_step: f64,
    /// Total potential, if the problem provides one.
    pub energy: Option<f64>,
    /// Eigenvalue of `K` nearest zero (only with `compute_min_eigen`).
    pub min_eigen_estimate: Option<f64>,
    /// Branch number (incremented by each branch switch).
    pub branch: usize,
}

/// Decision of the observer after each converged point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepDecision {
    /// Keep going.
    Continue,
    /// Stop the trace.
    Stop,
}

/// Why the trace ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// `max_steps` steps done.
    MaxSteps,
    /// `λ` reached `lambda_max` or `lambda_min`.
    LambdaBound,
    /// The observer asked to stop.
    ObserverStopped,
    /// Stopped at a critical point (`stop_on_critical`, or a limit point that the control
    /// cannot pass); index into `critical_points`.
    CriticalPoint {
        /// Index into [`PathResult::critical_points`].
        index: usize,
    },
    /// A step failed at the smallest step size; all converged points are kept.
    NotConverged {
        /// Failing step.
        step: usize,
        /// Load factor of the last iterate.
        lambda: f64,
        /// Residual norm of the last iterate.
        residual_norm: f64,
        /// Plain-English reason.
        reason: String,
    },
}

/// Result of [`trace_path`].
#[derive(Debug, Clone)]
pub struct PathResult {
    /// Converged points (the first is the start point).
    pub points: Vec<PathPoint>,
    /// Detected critical points.
    pub critical_points: Vec<CriticalPoint>,
    /// Why the trace ended.
    pub termination: Termination,
    /// Total Newton iterations (including failed attempts and bisections).
    pub total_iterations: usize,
    /// Total number of step halvings.
    pub step_cuts: usize,
    /// Non-fatal notes (failed branch switch, failed eigen estimate, ...).
    pub warnings: Vec<String>,
}

/// A converged state used internally.
#[derive(Debug, Clone)]
pub(crate) struct State {
    pub u: Vec<f64>,
    pub lambda: f64,
    pub q: Vec<f64>,
    pub negative: Option<usize>,
    pub energy: Option<f64>,
    pub iterations: usize,
    /// Newton effort of the step that found it (see the module docs, step size).
    pub effort: usize,
}

impl State {
    pub(crate) fn from_outcome(o: NewtonOutcome) -> Self {
        let effort = match o.reused_tangent {
            true => o.report.factorizations + o.report.iterations.div_ceil(4),
            false => o.report.iterations,
        };
        Self {
            negative: o.report.inertia.map(|i| i.negative),
            energy: o.report.energy,
            effort,
            iterations: o.report.iterations,
            u: o.u,
            lambda: o.lambda,
            q: o.q,
        }
    }
}

fn not_converged(step: usize, e: &SolveError) -> Termination {
    match e {
        SolveError::NotConverged {
            lambda,
            residual_norm,
            reason,
            ..
        } => Termination::NotConverged {
            step,
            lambda: *lambda,
            residual_norm: *residual_norm,
            reason: reason.clone(),
        },
        other => Termination::NotConverged {
            step,
            lambda: f64::NAN,
            residual_norm: f64::NAN,
            reason: other.to_string(),
        },
    }
}

/// `b = K⁻¹ q` at the last converged state (re-factorising if needed).
pub(crate) fn tangent_load_solution<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    last: &State,
) -> Result<Vec<f64>, SolveError> {
    if !tangent.is_factorized() {
        tangent
            .assemble(problem, &last.u, last.lambda)
            .map_err(|e| SolveError::NotConverged {
                step: None,
                iteration: 0,
                lambda: last.lambda,
                residual_norm: f64::NAN,
                reason: format!("predictor: {e}"),
            })?;
    }
    let mut b = last.q.clone();
    tangent.solve(&mut b).map_err(SolveError::Linear)?;
    Ok(b)
}

/// One arc-length step from `last` (shared by the arc-length control and the limit probe).
#[allow(clippy::too_many_arguments)]
pub(crate) fn arc_length_step<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    last: &State,
    prev: Option<&(Vec<f64>, f64)>,
    kind: ArcLengthKind,
    ds: f64,
    initial_direction: f64,
    newton: &NewtonOptions,
    step: usize,
) -> Result<NewtonOutcome, SolveError> {
    let b = tangent_load_solution(problem, tangent, last)?;
    let mut c = ArcLengthConstraint::new(kind, ds, norm(&last.q));
    let sign = match prev {
        Some((du, dl)) => {
            let s = dot(du, &b) + c.load_weight * dl;
            if s == 0.0 || !s.is_finite() {
                initial_direction.signum()
            } else {
                s.signum()
            }
        }
        None => {
            if initial_direction < 0.0 {
                -1.0
            } else {
                1.0
            }
        }
    };
    let dl = c.predictor(&b, sign);
    if dl == 0.0 {
        return Err(SolveError::NotConverged {
            step: Some(step),
            iteration: 0,
            lambda: last.lambda,
            residual_norm: f64::NAN,
            reason: "arc-length predictor undefined (K⁻¹q is zero or not finite)".into(),
        });
    }
    c.predictor_du = b.iter().map(|x| dl * x).collect();
    c.predictor_dlambda = dl;
    let up: Vec<f64> = last
        .u
        .iter()
        .zip(&c.predictor_du)
        .map(|(a, d)| a + d)
        .collect();
    let o = newton_core(
        problem,
        tangent,
        &last.u,
        last.lambda,
        &up,
        last.lambda + dl,
        Some(&mut c),
        newton,
        Some(step),
    )?;
    // The constraint surface also meets the path behind the last point: a corrector that
    // converged there (increment against the predictor) would reverse the trace.
    let forward =
        o.u.iter()
            .zip(&last.u)
            .zip(&c.predictor_du)
            .map(|((a, b), d)| (a - b) * d)
            .sum::<f64>()
            + c.load_weight * (o.lambda - last.lambda) * dl;
    if forward <= 0.0 {
        return Err(SolveError::NotConverged {
            step: Some(step),
            iteration: o.report.iterations,
            lambda: o.lambda,
            residual_norm: o.report.residual_norm,
            reason: "the arc-length corrector converged behind the last point (against the \
                     predictor)"
                .into(),
        });
    }
    Ok(o)
}

/// A step closed by a general constraint, with the linearised tangent predictor.
pub(crate) fn constrained_step<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    last: &State,
    c: &mut dyn StepConstraint<P>,
    newton: &NewtonOptions,
    step: usize,
) -> Result<(NewtonOutcome, Vec<f64>), SolveError> {
    let (mut up, mut lp) = (last.u.clone(), last.lambda);
    if let Ok(b) = tangent_load_solution(problem, tangent, last) {
        let cv = c.evaluate(problem, &last.u, last.lambda, &last.u, last.lambda)?;
        let denom = cv.du_dot(&b) + cv.d_dlambda;
        let dl = -cv.value / denom;
        if denom != 0.0 && dl.is_finite() {
            up.iter_mut().zip(&b).for_each(|(x, bi)| *x += dl * bi);
            lp += dl;
        }
    }
    let o = newton_core(
        problem,
        tangent,
        &last.u,
        last.lambda,
        &up,
        lp,
        Some(c),
        newton,
        Some(step),
    )?;
    Ok((o, up))
}

/// The fold plan of the next step (load control with fold anticipation only).
fn planned_step<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &Tangent,
    control: &PathControl<'_, P>,
    opts: &PathOptions,
    folds: &FoldWatch,
    last: &State,
    h: f64,
) -> FoldPlan {
    match (control, &opts.anticipate_folds) {
        (PathControl::Load { step: dl }, Some(settings)) => {
            let target = (last.lambda + h * dl).clamp(opts.lambda_min, opts.lambda_max);
            let point = (last.u.as_slice(), last.lambda, last.q.as_slice());
            let fold = folds.fold_ahead(problem, tangent, point, target);
            plan(settings, last.lambda, target, *dl, fold)
        }
        _ => FoldPlan::Regular,
    }
}

fn increment(a: &State, b: &State) -> (Vec<f64>, f64) {
    (
        b.u.iter().zip(&a.u).map(|(x, y)| x - y).collect(),
        b.lambda - a.lambda,
    )
}

/// Traces the equilibrium path from `(start_u, start_lambda)` (first corrected to equilibrium
/// at fixed `λ`). The observer sees every converged point, including the start point, and can
/// stop the trace. Never panics on numerical trouble: failures end the trace with
/// [`Termination::NotConverged`], keeping all converged points.
pub fn trace_path<'c, P: Problem + ?Sized>(
    problem: &mut P,
    start_u: &[f64],
    start_lambda: f64,
    control: PathControl<'c, P>,
    opts: &PathOptions,
    observer: &mut dyn FnMut(&PathPoint) -> StepDecision,
) -> PathResult {
    match Tracer::start(problem, start_u, start_lambda, control, opts, observer) {
        Ok(tracer) => tracer.run(),
        Err(termination) => PathResult {
            termination,
            ..empty_result()
        },
    }
}

/// The running trace of [`trace_path`]: the problem and its settings, the last converged state,
/// the step size and the result gathered so far.
struct Tracer<'t, 'o, 'c, P: Problem + ?Sized> {
    problem: &'t mut P,
    control: PathControl<'c, P>,
    opts: &'t PathOptions,
    observer: &'t mut (dyn FnMut(&PathPoint) -> StepDecision + 'o),
    /// Corrector settings of every step (`opts.newton` with the inertia always computed).
    newton: NewtonOptions,
    tangent: Tangent,
    fixed: Option<Vec<bool>>,
    num_dofs: usize,
    res: PathResult,
    /// Last converged state.
    last: State,
    /// Increment `(Δu, Δλ)` that led to `last` (None before the first step).
    prev: Option<(Vec<f64>, f64)>,
    branch: usize,
    folds: FoldWatch,
    /// Number of the current step (0 = start point).
    step: usize,
    /// Step size (arc length, or multiple of the nominal step), and its bounds.
    h: f64,
    h_min: f64,
    h_max: f64,
}

/// The initial step size and its bounds `(h, h_min, h_max)`: the arc lengths of arc-length
/// control, else multiples `[2^-max_cuts, max_step_growth]` of the nominal step starting at 1.
fn initial_step_sizes<P: Problem + ?Sized>(
    control: &PathControl<'_, P>,
    opts: &PathOptions,
) -> (f64, f64, f64) {
    match control {
        PathControl::ArcLength {
            initial_step,
            min_step,
            max_step,
            ..
        } => {
            let lo = min_step.abs().min(max_step.abs());
            let hi = min_step.abs().max(max_step.abs());
            (initial_step.abs().clamp(lo, hi), lo, hi)
        }
        _ => (
            1.0,
            0.5f64.powi(opts.max_cuts as i32),
            opts.max_step_growth.max(1.0),
        ),
    }
}

/// A corrected step with, for the non-arc-length controls, its predictor and the quantity
/// that must be monotone along it (for the jump check).
type CorrectedStep = Result<(NewtonOutcome, Option<(Vec<f64>, Monotone)>), SolveError>;

/// Round-off margin of the load-factor bound `b`.
fn lambda_tolerance(b: f64) -> f64 {
    1e-12 * b.abs().max(1.0)
}

fn empty_result() -> PathResult {
    PathResult {
        points: Vec::new(),
        critical_points: Vec::new(),
        termination: Termination::MaxSteps,
        total_iterations: 0,
        step_cuts: 0,
        warnings: Vec::new(),
    }
}

impl<'t, 'o, 'c, P: Problem + ?Sized> Tracer<'t, 'o, 'c, P> {
    /// Checks the start state and corrects it to equilibrium at fixed `λ`; on failure the
    /// end of the (empty) trace.
    fn start(
        problem: &'t mut P,
        start_u: &[f64],
        start_lambda: f64,
        control: PathControl<'c, P>,
        opts: &'t PathOptions,
        observer: &'t mut (dyn FnMut(&PathPoint) -> StepDecision + 'o),
    ) -> Result<Self, Termination> {
        let n = problem.num_dofs();
        let failed = |reason: String| Termination::NotConverged {
            step: 0,
            lambda: start_lambda,
            residual_norm: f64::NAN,
            reason,
        };
        if start_u.len() != n {
            return Err(failed(format!(
                "the start state has {} entries but the problem has {n} dofs",
                start_u.len()
            )));
        }
        let mut newton = opts.newton;
        newton.compute_inertia = true;
        let mut tangent = match Tangent::new(problem.pattern()) {
            Ok(t) => t,
            Err(e) => return Err(failed(linalg_text(&e))),
        };
        let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(|f| f.to_vec());
        let last = match newton_core(
            problem,
            &mut tangent,
            start_u,
            start_lambda,
            start_u,
            start_lambda,
            None,
            &newton,
            Some(0),
        ) {
            Ok(o) => State::from_outcome(o),
            Err(e) => return Err(not_converged(0, &e)),
        };
        let mut res = empty_result();
        res.total_iterations += last.iterations;
        let (h, h_min, h_max) = initial_step_sizes(&control, opts);
        Ok(Self {
            problem,
            control,
            opts,
            observer,
            newton,
            tangent,
            fixed,
            num_dofs: n,
            res,
            last,
            prev: None,
            branch: 0,
            folds: FoldWatch::default(),
            step: 0,
            h,
            h_min,
            h_max,
        })
    }

    /// Records the start point, then takes steps until one of the stops.
    fn run(mut self) -> PathResult {
        let termination = match self.trace() {
            ControlFlow::Break(end) => end,
            ControlFlow::Continue(()) => Termination::MaxSteps,
        };
        self.res.termination = termination;
        self.res
    }

    fn trace(&mut self) -> ControlFlow<Termination> {
        let start = self.last.clone();
        self.record(&start, 0.0);
        self.watch_folds(&start);
        if (self.observer)(&self.res.points[0]) == StepDecision::Stop {
            return ControlFlow::Break(Termination::ObserverStopped);
        }
        while self.step < self.opts.max_steps {
            self.step += 1;
            self.take_step()?;
        }
        ControlFlow::Continue(())
    }

    /// Eigenvalue of the factorised tangent nearest zero (with `compute_min_eigen` only); a
    /// failed estimate is a warning.
    fn min_eigen(&mut self) -> Option<f64> {
        if !self.opts.compute_min_eigen || !self.tangent.is_factorized() {
            return None;
        }
        let fixed = self.fixed.as_deref();
        match full_tangent_eigen(&self.tangent, None, fixed, 1, self.opts.eigen_iterations) {
            Ok(e) => e.values.first().copied(),
            Err(err) => {
                self.res
                    .warnings
                    .push(format!("eigenvalue estimate failed: {}", linalg_text(&err)));
                None
            }
        }
    }

    /// Appends the converged `state` as a path point of the current step and branch, reached
    /// with step size `size`; returns its index.
    fn record(&mut self, state: &State, size: f64) -> usize {
        let point = PathPoint {
            step: self.step,
            u: state.u.clone(),
            lambda: state.lambda,
            negative_pivots: state.negative,
            iterations: state.iterations,
            arc_length_step: size,
            energy: state.energy,
            min_eigen_estimate: self.min_eigen(),
            branch: self.branch,
        };
        self.res.points.push(point);
        self.res.points.len() - 1
    }

    /// Feeds the smallest eigenvalue of the tangent at `state` to the fold watch (with fold
    /// anticipation only).
    fn watch_folds(&mut self, state: &State) {
        if let Some(settings) = &self.opts.anticipate_folds {
            let definite = state.negative == Some(0);
            let fixed = self.fixed.as_deref();
            self.folds
                .observe(&self.tangent, definite, fixed, settings.iterations);
        }
    }

    /// One step of the path: the fold plan, the corrector with step cuts, then the new point,
    /// the next step size, the critical point passed, the stops and the branch switch.
    fn take_step(&mut self) -> ControlFlow<Termination> {
        let regular_h = self.h;
        let fold_plan = planned_step(
            self.problem,
            &self.tangent,
            &self.control,
            self.opts,
            &self.folds,
            &self.last,
            self.h,
        );
        if let (Some(target), PathControl::Load { step: dl }) = (fold_plan.target(), &self.control)
        {
            self.h = (target - self.last.lambda) / *dl;
        }
        let newton = match (fold_plan, &self.opts.anticipate_folds) {
            (FoldPlan::Decide(_), Some(s)) => NewtonOptions {
                max_factorizations: self.newton.max_factorizations.min(s.decide_factorizations),
                ..self.newton
            },
            _ => self.newton,
        };
        let (o, size_used) = match self.correct_with_cuts(fold_plan, &newton) {
            Ok(converged) => converged,
            Err(e) => return ControlFlow::Break(self.failed_step(&e)),
        };
        let new = State::from_outcome(o);
        self.res.total_iterations += new.iterations;
        let idx = self.record(&new, size_used);
        self.watch_folds(&new);
        if fold_plan != FoldPlan::Regular {
            self.h = regular_h;
        }
        self.adapt_step_size(new.effort);
        let crit_index = self.detect_critical(&new, idx);
        let decision = (self.observer)(&self.res.points[idx]);
        let increment_last = increment(&self.last, &new);
        let last_du_norm = norm(&increment_last.0);
        self.prev = Some(increment_last);
        self.last = new;
        self.check_stops(decision, crit_index)?;
        if let Some(ci) = crit_index {
            self.switch_branch(ci, last_du_norm, &newton)?;
        }
        ControlFlow::Continue(())
    }

    /// Multiplies the step size by `√(desired_iterations / effort)` clamped to `[0.5, 2]`,
    /// within `[h_min, h_max]` (with `adaptive` only).
    fn adapt_step_size(&mut self, effort: usize) {
        if self.opts.adaptive {
            let f = (self.opts.desired_iterations.max(1) as f64 / effort.max(1) as f64)
                .sqrt()
                .clamp(0.5, 2.0);
            self.h = (self.h * f).clamp(self.h_min, self.h_max);
        }
    }

    /// The stops after a converged point, in order: the observer's decision, a critical point
    /// with `stop_on_critical`, the load-factor bounds.
    fn check_stops(
        &self,
        decision: StepDecision,
        crit_index: Option<usize>,
    ) -> ControlFlow<Termination> {
        if decision == StepDecision::Stop {
            return ControlFlow::Break(Termination::ObserverStopped);
        }
        if let Some(ci) = crit_index {
            if self.opts.stop_on_critical {
                return ControlFlow::Break(Termination::CriticalPoint { index: ci });
            }
        }
        let (lambda, opts) = (self.last.lambda, self.opts);
        if lambda >= opts.lambda_max - lambda_tolerance(opts.lambda_max)
            || lambda <= opts.lambda_min + lambda_tolerance(opts.lambda_min)
        {
            return ControlFlow::Break(Termination::LambdaBound);
        }
        ControlFlow::Continue(())
    }

    /// The corrector of the current step, halving the step size after each failed attempt
    /// (up to `max_cuts`, not below `h_min`; a step deciding a predicted fold is not cut).
    /// Returns the converged outcome and the step size used.
    fn correct_with_cuts(
        &mut self,
        fold_plan: FoldPlan,
        newton: &NewtonOptions,
    ) -> Result<(NewtonOutcome, f64), SolveError> {
        let mut cuts = 0usize;
        loop {
            let (attempt, size_used) = self.attempt(newton);
            let e = match attempt {
                Ok(o) => return Ok((o, size_used)),
                Err(e) => e,
            };
            self.tangent.invalidate();
            if let SolveError::NotConverged { iteration, .. } = &e {
                self.res.total_iterations += iteration;
            }
            let decided = matches!(fold_plan, FoldPlan::Decide(_));
            if decided || cuts >= self.opts.max_cuts || self.h <= self.h_min * (1.0 + 1e-12) {
                if decided {
                    log::debug!(
                        "path: the branch ends after λ = {:.6e} (the step past its predicted \
                         fold failed)",
                        self.last.lambda
                    );
                }
                return Err(e);
            }
            cuts += 1;
            self.res.step_cuts += 1;
            self.h = (0.5 * self.h).max(self.h_min);
        }
    }

    /// One attempt at the current step size: predictor and corrector of the control, then
    /// (with `check_jumps`, non-arc-length control) the snap-through jump check. Returns the
    /// outcome and the step size used.
    fn attempt(&mut self, newton: &NewtonOptions) -> (Result<NewtonOutcome, SolveError>, f64) {
        let (corrected, size_used) = self.predict_and_correct(newton);
        let checked = match corrected {
            Ok((o, Some((up, mono)))) if self.opts.check_jumps => {
                match jump_check(
                    self.problem,
                    &mut self.tangent,
                    &self.last,
                    &o,
                    &up,
                    mono,
                    self.opts,
                    self.step,
                    &mut self.res,
                ) {
                    None => Ok(o),
                    Some(reason) => Err(SolveError::NotConverged {
                        step: Some(self.step),
                        iteration: o.report.iterations,
                        lambda: o.lambda,
                        residual_norm: o.report.residual_norm,
                        reason,
                    }),
                }
            }
            Ok((o, _)) => Ok(o),
            Err(e) => Err(e),
        };
        (checked, size_used)
    }

    /// The step of the control at size `h`: its outcome with, for the non-arc-length
    /// controls, the predictor and the quantity that must be monotone along the step (for the
    /// jump check); and the step size used (`Δλ`, `Δu[dof]`, the scale or the arc length).
    fn predict_and_correct(&mut self, newton: &NewtonOptions) -> (CorrectedStep, f64) {
        let (h, step, last) = (self.h, self.step, &self.last);
        let mut size_used = h;
        let attempt = match &mut self.control {
            PathControl::Load { step: dl } => {
                let opts = self.opts;
                let target = (last.lambda + h * *dl).clamp(opts.lambda_min, opts.lambda_max);
                size_used = target - last.lambda;
                let mut c = LoadControl { target };
                constrained_step(self.problem, &mut self.tangent, last, &mut c, newton, step)
                    .map(|(o, up)| (o, Some((up, Monotone::Lambda))))
            }
            PathControl::Dof { dof, step: d } => {
                size_used = h * *d;
                let target = last.u.get(*dof).copied().unwrap_or(f64::NAN) + h * *d;
                let dof = *dof;
                let mut c = DofControl { dof, target };
                constrained_step(self.problem, &mut self.tangent, last, &mut c, newton, step)
                    .map(|(o, up)| (o, Some((up, Monotone::Dof(dof)))))
            }
            PathControl::Custom(factory) => {
                let mut c = factory(&CustomStep {
                    step,
                    scale: h,
                    u0: &last.u,
                    lambda0: last.lambda,
                });
                constrained_step(
                    self.problem,
                    &mut self.tangent,
                    last,
                    c.as_mut(),
                    newton,
                    step,
                )
                .map(|(o, up)| (o, Some((up, Monotone::Nothing))))
            }
            PathControl::ArcLength { kind, .. } => arc_length_step(
                self.problem,
                &mut self.tangent,
                last,
                self.prev.as_ref(),
                *kind,
                h,
                self.opts.initial_direction,
                newton,
                step,
            )
            .map(|o| (o, None)),
        };
        (attempt, size_used)
    }

    /// The end of a trace whose step failed at the smallest size: not converged, or (load and
    /// custom control, `probe_limit_points`) the critical point an arc-length probe found.
    fn failed_step(&mut self, e: &SolveError) -> Termination {
        let mut end = not_converged(self.step, e);
        let probe_ok = matches!(
            self.control,
            PathControl::Load { .. } | PathControl::Custom(_)
        );
        if probe_ok && self.opts.probe_limit_points {
            if let Some(idx) = probe_limit(
                self.problem,
                &mut self.tangent,
                &self.last,
                self.prev.as_ref(),
                self.opts,
                self.step,
                &mut self.res,
            ) {
                end = Termination::CriticalPoint { index: idx };
            }
        }
        end
    }

    /// A critical point between the last point and `new` (point `idx`): a change of the
    /// negative count within one branch, located and classified. Returns its index.
    fn detect_critical(&mut self, new: &State, idx: usize) -> Option<usize> {
        let (Some(a), Some(b)) = (self.last.negative, new.negative) else {
            return None;
        };
        if a == b || self.res.points[idx - 1].branch != self.branch {
            return None;
        }
        let cp = analyze_critical(
            self.problem,
            &mut self.tangent,
            &self.last,
            new,
            (idx - 1, idx),
            Detection::InertiaChange,
            self.opts,
            &mut self.res,
        );
        self.tangent.invalidate();
        self.res.critical_points.push(cp);
        Some(self.res.critical_points.len() - 1)
    }

    /// Branch switching at critical point `ci` (a bifurcation, with `branch_switch`): the
    /// equilibrium on the hyperplane `φ·(u - u_c) = η` starts a new branch (see the module
    /// docs). A failed switch is a warning and the trace goes on along the original branch.
    fn switch_branch(
        &mut self,
        ci: usize,
        last_du_norm: f64,
        newton: &NewtonOptions,
    ) -> ControlFlow<Termination> {
        let cp = &self.res.critical_points[ci];
        let wanted = self.opts.branch_switch && cp.kind == CriticalKind::Bifurcation;
        if !wanted || self.step >= self.opts.max_steps {
            return ControlFlow::Continue(());
        }
        let Some(BranchStart {
            direction: t,
            eta,
            u_c: bu,
            lambda_c: bl,
        }) = branch_start(cp, last_du_norm, self.opts, self.num_dofs)
        else {
            return ControlFlow::Continue(());
        };
        let mut c = HyperplaneConstraint {
            offset: dot(&t, &bu) + eta,
            normal_u: t.clone(),
            normal_lambda: 0.0,
        };
        let up: Vec<f64> = bu.iter().zip(&t).map(|(a, d)| a + eta * d).collect();
        self.step += 1;
        self.tangent.invalidate();
        let switched = newton_core(
            self.problem,
            &mut self.tangent,
            &bu,
            bl,
            &up,
            bl,
            Some(&mut c),
            newton,
            Some(self.step),
        );
        match switched {
            Ok(o) => {
                let new = State::from_outcome(o);
                self.res.total_iterations += new.iterations;
                self.branch += 1;
                let idx = self.record(&new, eta);
                let decision = (self.observer)(&self.res.points[idx]);
                self.prev = Some((
                    new.u.iter().zip(&bu).map(|(x, y)| x - y).collect(),
                    new.lambda - bl,
                ));
                self.last = new;
                if decision == StepDecision::Stop {
                    return ControlFlow::Break(Termination::ObserverStopped);
                }
            }
            Err(e) => {
                self.tangent.invalidate();
                self.res.warnings.push(format!(
                    "branch switching at critical point {ci} failed, continuing on the \
                     original branch: {e}"
                ));
            }
        }
        ControlFlow::Continue(())
    }
}

/// Where a branch switch starts from (see the module docs, branch switching).
struct BranchStart {
    /// Unit null vector `φ/‖φ‖`, signed so that its largest-magnitude component is positive.
    direction: Vec<f64>,
    /// Amplitude `η = branch_switch_scale · ‖Δu_last‖` (`‖u_c‖`, at least 1, without a last
    /// increment).
    eta: f64,
    /// The bracket equilibrium `(u_c, λ_c)` nearest singularity.
    u_c: Vec<f64>,
    lambda_c: f64,
}

/// The start of the bifurcated branch at `cp`; None without a usable null vector or state.
fn branch_start(
    cp: &CriticalPoint,
    last_du_norm: f64,
    opts: &PathOptions,
    n: usize,
) -> Option<BranchStart> {
    let (Some(phi), Some(base)) = (cp.null_vectors.first(), cp.nearest_state()) else {
        return None;
    };
    let phin = norm(phi);
    if !(phin > 0.0 && phin.is_finite()) {
        return None;
    }
    let imax = (0..n)
        .max_by(|&i, &j| phi[i].abs().total_cmp(&phi[j].abs()))
        .unwrap_or(0);
    let sgn = if phi[imax] < 0.0 { -1.0 } else { 1.0 };
    let t: Vec<f64> = phi.iter().map(|x| sgn * x / phin).collect();
    let scale = if last_du_norm > 0.0 {
        last_du_norm
    } else {
        norm(&base.0).max(1.0)
    };
    let eta = opts.branch_switch_scale * scale;
    Some(BranchStart {
        direction: t,
        eta,
        u_c: base.0,
        lambda_c: base.1,
    })
}

/// After a failed load/custom step: cylindrical arc-length probes of growing
/// size from the last point; if one converges with a different negative count the critical
/// point is located and recorded. Returns its index.
fn probe_limit<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    last: &State,
    prev: Option<&(Vec<f64>, f64)>,
    opts: &PathOptions,
    step: usize,
    res: &mut PathResult,
) -> Option<usize> {
    let prev = prev?;
    let ds0 = norm(&prev.0);
    if ds0.is_nan() || ds0 <= 0.0 || !ds0.is_finite() {
        return None;
    }
    let idx = res.points.len() - 1;
    let mut newton = opts.newton;
    newton.compute_inertia = true;
    for k in 0..5 {
        let ds = ds0 * 2f64.powi(k);
        tangent.invalidate();
        let Ok(o) = arc_length_step(
            problem,
            tangent,
            last,
            Some(prev),
            ArcLengthKind::Cylindrical,
            ds,
            opts.initial_direction,
            &newton,
            step,
        ) else {
            continue;
        };
        let probe = State::from_outcome(o);
        res.total_iterations += probe.iterations;
        if probe.negative.is_some() && probe.negative != last.negative && last.negative.is_some() {
            let cp = analyze_critical(
                problem,
                tangent,
                last,
                &probe,
                (idx, idx),
                Detection::ProbeAfterFailure,
                opts,
                res,
            );
            tangent.invalidate();
            res.critical_points.push(cp);
            return Some(res.critical_points.len() - 1);
        }
    }
    tangent.invalidate();
    None
}

/// Quantity that must be monotone along a step of a non-arc-length control.
#[derive(Debug, Clone, Copy)]
enum Monotone {
    Lambda,
    Dof(usize),
    Nothing,
}

/// Snap-through jump check of a converged non-arc-length step (see module docs). Returns the
/// reason if the step must be rejected. Leaves the tangent factorised at the new point.
#[allow(clippy::too_many_arguments)]
fn jump_check<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    last: &State,
    o: &NewtonOutcome,
    u_pred: &[f64],
    mono: Monotone,
    opts: &PathOptions,
    step: usize,
    res: &mut PathResult,
) -> Option<String> {
    let du: Vec<f64> = o.u.iter().zip(&last.u).map(|(a, b)| a - b).collect();
    let dun = norm(&du);
    let dev: f64 =
        o.u.iter()
            .zip(u_pred)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
    if dun.is_nan() || dun <= 0.0 || dev <= 0.25 * dun {
        return None;
    }
    let mut newton = opts.newton;
    newton.compute_inertia = true;
    let mut c = ArcLengthConstraint::new(ArcLengthKind::Cylindrical, 0.5 * dun, 0.0);
    let um: Vec<f64> = last.u.iter().zip(&du).map(|(a, d)| a + 0.5 * d).collect();
    let lm = 0.5 * (last.lambda + o.lambda);
    let mid = newton_core(
        problem,
        tangent,
        &last.u,
        last.lambda,
        &um,
        lm,
        Some(&mut c),
        &newton,
        Some(step),
    );
    let n1 = o.report.inertia.map(|i| i.negative);
    let verdict = match mid {
        Err(e) => Some(format!(
            "the corrector jumped to a distant equilibrium (no equilibrium found half way: {e})"
        )),
        Ok(m) => {
            res.total_iterations += m.report.iterations;
            let nm = m.report.inertia.map(|i| i.negative);
            let in_range = |a: f64, b: f64, x: f64| {
                let tol = 0.1 * (b - a).abs() + 1e-12 * a.abs().max(b.abs()).max(1e-300);
                x >= a.min(b) - tol && x <= a.max(b) + tol
            };
            if nm != last.negative && nm != n1 {
                Some(format!(
                    "the corrector jumped to a distant equilibrium (snap-through): the equilibrium \
                     half way has {nm:?} negative eigenvalues, the end points {:?} and {n1:?}",
                    last.negative
                ))
            } else {
                let ok = match mono {
                    Monotone::Lambda => in_range(last.lambda, o.lambda, m.lambda),
                    Monotone::Dof(d) => in_range(last.u[d], o.u[d], m.u[d]),
                    Monotone::Nothing => true,
                };
                if ok {
                    None
                } else {
                    Some(
                        "the corrector jumped to a distant equilibrium (snap-through): the \
                         controlled quantity is not monotone along the step"
                            .into(),
                    )
                }
            }
        }
    };
    if verdict.is_none() && tangent.assemble(problem, &o.u, o.lambda).is_err() {
        tangent.invalidate();
    }
    verdict
}
