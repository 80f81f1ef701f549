//! The stable equilibrium path of a quasi-static test as its load parameter `λ` moves
//! monotonically from a start to an end value: what a displacement-controlled test machine
//! records (`λ` a prescribed displacement), or a slowly raised pressure (`λ` a pressure).
//!
//! Composition of the path strategies of this crate:
//!
//! * **Load steps** ([`crate::trace_path`] with load control, nominal step `step`, cut on
//!   failure) follow the branch while it is stable; where the smallest tangent eigenvalue
//!   says the branch ends within a step, they approach that fold instead
//!   ([`crate::fold`]).
//! * **Leaving an unstable state**: a step that lands on an equilibrium with negative pivots
//!   (the symmetric branch past a bifurcation) is left as a test machine leaves it: the state
//!   is pushed along the unit eigenvector of its most negative tangent eigenvalue (sign fixed
//!   by its largest component, so the choice is deterministic; amplitude the norm of a regular
//!   step) and relaxed by energy minimisation at the same `λ`, or a step or two on where that
//!   stalls. The unstable landing point is dropped: the jump starts at the last stable point.
//! * **End of the branch** (a limit point of `λ`: the load step fails at its smallest size):
//!   optionally the snap-back is traced by cylindrical arc-length from the last point, within a
//!   budget of steps, until `λ` has passed the failure point by a step on a stable state
//!   ([`SnapBackTracing`]); otherwise, or when the trace does not get there, the path jumps:
//!   energy minimisation at the next `λ` (retried a step or three further on where it stalls in
//!   a flat valley), the next stable state a test machine reaches.
//!
//! Every point of the result is an equilibrium; the segment into a point reached by a jump is
//! not an equilibrium path ([`Arrival::Jump`]). A path that cannot go on keeps every point it
//! found and says where and why it stopped ([`StablePathEnd::Stuck`]).

use crate::error::SolveError;
use crate::flow::{flow_to_rest, FlowOptions};
use crate::fold::FoldAnticipation;
use crate::linear::linear_response;
use crate::minimize::{minimize_energy, MinimizeOptions};
use crate::newton::NewtonOptions;
use crate::path::{trace_path, PathControl, PathOptions, StepDecision, Termination};
use crate::problem::{norm, Problem};
use crate::stability::{stability_certificate, StabilityCertificate, StabilityOptions};
use crate::ArcLengthKind;

/// Tracing of snap-backs (the branch turning back in `λ` at a limit point) by arc-length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapBackTracing {
    /// Arc-length steps a trace may take before the path jumps instead.
    pub max_steps: usize,
    /// Newton corrections per arc-length step.
    pub newton_max_iter: usize,
}

impl Default for SnapBackTracing {
    fn default() -> Self {
        SnapBackTracing {
            max_steps: 30,
            newton_max_iter: 15,
        }
    }
}

/// Options of [`follow_stable_path`].
#[derive(Debug, Clone, PartialEq)]
pub struct StablePathOptions {
    /// Final load parameter (the path stops when it gets there).
    pub end: f64,
    /// Nominal load step, signed towards `end`.
    pub step: f64,
    /// Largest number of points of the path.
    pub max_points: usize,
    /// Newton options of the load steps.
    pub newton: NewtonOptions,
    /// Halvings of a failing load step before the branch counts as ended.
    pub max_cuts: usize,
    /// Predict the end of a branch from the smallest tangent eigenvalue and approach it,
    /// instead of finding it by failed, halved load steps (see [`crate::fold`]).
    pub folds: Option<FoldAnticipation>,
    /// Snap-back tracing; `None` jumps at once where the branch ends.
    pub snap_back: Option<SnapBackTracing>,
    /// Energy minimisation of the jumps.
    pub jump: MinimizeOptions,
    /// Jumps as overdamped snaps: the gradient flow from the start of the jump comes to rest
    /// first, and the minimisation only polishes the minimum it rests at ([`crate::flow`]).
    /// `None`: the minimisation alone decides where a jump lands.
    pub flow: Option<FlowOptions>,
    /// Leave states that a load step finds unstable (see the module docs).
    pub leave_unstable: bool,
}

impl StablePathOptions {
    /// Load steps of `step` from the start to `end`, the other settings at their defaults:
    /// the end of a branch is anticipated from the smallest tangent eigenvalue
    /// ([`FoldAnticipation::default`]: steps shortened towards the predicted fold, one
    /// deciding step past it with 2 fresh tangents); a load step with more than 12
    /// corrections or 4 fresh tangents counts as failed and is cut at most 3 times (each failed
    /// attempt costs its whole budget, and such a step is near a limit of the load; converged
    /// steps of the dome cells need at most 3), corrections
    /// reuse the held factorisation while it contracts by 0.25, the inertia of a
    /// point is that of the last tangent factorised in its corrector, snap-backs are traced
    /// within [`SnapBackTracing::default`], jumps get 600 iterations (on fine meshes the energy
    /// falls along long valleys of negative curvature).
    pub fn new(end: f64, step: f64) -> Self {
        StablePathOptions {
            end,
            step,
            max_points: 600,
            newton: NewtonOptions {
                max_iter: 12,
                max_factorizations: 4,
                tangent_reuse: Some(0.25),
                inertia_from_last_factorization: true,
                ..NewtonOptions::default()
            },
            max_cuts: 3,
            folds: Some(FoldAnticipation::default()),
            snap_back: Some(SnapBackTracing::default()),
            jump: MinimizeOptions {
                max_iter: 600,
                ..MinimizeOptions::default()
            },
            flow: None,
            leave_unstable: true,
        }
    }
}

/// How the path arrived at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Arrival {
    /// The start point.
    Start,
    /// A load step.
    LoadStep,
    /// A step of an arc-length trace of a snap-back.
    SnapBack,
    /// A jump by energy minimisation from the stable point at `from_lambda` (a snap-through
    /// past a limit point, or away from an unstable state).
    Jump {
        /// Load parameter of the last point before the jump.
        from_lambda: f64,
        /// Why the path jumped.
        cause: JumpCause,
    },
}

/// Why the path jumped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JumpCause {
    /// The branch ended (a limit point of the load) and no trace passed the snap-back.
    LimitPoint,
    /// A load step landed on an unstable equilibrium.
    UnstableState,
}

/// A point of the stable path.
#[derive(Debug, Clone, PartialEq)]
pub struct StablePoint {
    /// Displacements.
    pub u: Vec<f64>,
    /// Load parameter.
    pub lambda: f64,
    /// Negative pivots of the tangent (`None` where it could not be factorised).
    pub negative_pivots: Option<usize>,
    /// How the path got here.
    pub arrival: Arrival,
}

/// How the path ended.
#[derive(Debug, Clone, PartialEq)]
pub enum StablePathEnd {
    /// `end` was reached.
    Completed,
    /// `max_points` points were found first.
    MaxPoints,
    /// The observer asked to stop.
    Stopped,
    /// Neither a load step, nor a trace, nor a jump could go on.
    Stuck {
        /// Load parameter of the last point.
        lambda: f64,
        /// Residual norm of the last failed load step.
        residual_norm: f64,
        /// What failed, in words.
        reason: String,
    },
}

impl StablePathEnd {
    /// Whether the path reached its end.
    pub fn completed(&self) -> bool {
        matches!(self, StablePathEnd::Completed)
    }
}

impl std::fmt::Display for StablePathEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StablePathEnd::Completed => write!(f, "completed"),
            StablePathEnd::MaxPoints => write!(f, "stopped at the largest number of points"),
            StablePathEnd::Stopped => write!(f, "stopped by the caller"),
            StablePathEnd::Stuck {
                lambda,
                residual_norm,
                reason,
            } => write!(
                f,
                "stuck at load parameter {lambda:.4} (residual {residual_norm:.3e}): {reason}"
            ),
        }
    }
}

/// The stable path and how it was found.
#[derive(Debug, Clone)]
pub struct StablePath {
    /// The points, in path order (the first is the start point).
    pub points: Vec<StablePoint>,
    /// How it ended.
    pub end: StablePathEnd,
    /// Snap-backs the arc-length traced through.
    pub snap_backs_traced: usize,
    /// Remarks (a failed attempt to leave an unstable state, ...).
    pub notes: Vec<String>,
    /// Newton and minimisation iterations, failed attempts included.
    pub iterations: usize,
    /// Numeric factorisations spent on each kind of segment.
    pub factorizations: SegmentFactorizations,
}

/// Numeric factorisations of a stable path, by kind of segment.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SegmentFactorizations {
    /// Load steps (correctors, converged points' inertia, failed attempts).
    pub load_steps: u64,
    /// Arc-length traces of snap-backs.
    pub snap_backs: u64,
    /// Jumps past limit points and away from unstable states (eigen estimates included).
    pub jumps: u64,
}

impl StablePath {
    /// Indices of the points reached by a jump.
    pub fn jump_ends(&self) -> Vec<usize> {
        (0..self.points.len())
            .filter(|&k| matches!(self.points[k].arrival, Arrival::Jump { .. }))
            .collect()
    }

    /// Load parameters the path jumped from.
    pub fn jump_starts(&self) -> Vec<f64> {
        self.points
            .iter()
            .filter_map(|p| match p.arrival {
                Arrival::Jump { from_lambda, .. } => Some(from_lambda),
                _ => None,
            })
            .collect()
    }
}

fn factorizations_so_far() -> u64 {
    manta_linalg::phases::snapshot().factorizations
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The unit eigenvector of the most negative tangent eigenvalue at an unstable equilibrium
/// (among the estimates nearest zero; all of them are asked for if none of the first few is
/// negative), with the sign of its largest component positive.
fn most_unstable_mode<P: Problem + ?Sized>(
    problem: &mut P,
    u: &[f64],
    lambda: f64,
) -> Result<Vec<f64>, String> {
    let certify = |problem: &mut P, count: usize| {
        let opts = StabilityOptions {
            eigen_count: count,
            ..StabilityOptions::default()
        };
        stability_certificate(problem, u, lambda, &opts).map_err(|e| e.to_string())
    };
    let most_negative = |cert: &StabilityCertificate| {
        cert.eigenvectors
            .iter()
            .zip(&cert.eigenvalues)
            .filter(|(_, mu)| **mu < 0.0)
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(phi, _)| phi.clone())
    };
    let mut cert = certify(problem, 4)?;
    if most_negative(&cert).is_none() && cert.negative > 0 {
        cert = certify(problem, cert.negative + 4)?;
    }
    let phi = most_negative(&cert).ok_or_else(|| {
        format!(
            "no negative eigenvalue estimate ({:?}{}) for {} negative pivots",
            cert.eigenvalues,
            cert.eigen_error
                .as_deref()
                .map_or(String::new(), |e| format!(", {e}")),
            cert.negative
        )
    })?;
    let n = norm(&phi);
    if n <= 0.0 || !n.is_finite() {
        return Err("zero eigenvector estimate".into());
    }
    let largest = phi
        .iter()
        .copied()
        .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m });
    Ok(phi.iter().map(|p| p * largest.signum() / n).collect())
}

/// The overdamped snap from `u` at `lambda` (where `flow` is given): `u` moves to where the
/// flow comes to rest, or, where it fails, to its last state (the minimisation goes on from
/// there, with a warning). Returns the Newton corrections spent (its accepted and rejected
/// steps where it failed).
fn flow_first<P: Problem + ?Sized>(
    problem: &mut P,
    u: &mut [f64],
    lambda: f64,
    flow: Option<&FlowOptions>,
) -> usize {
    let Some(flow) = flow else {
        return 0;
    };
    match flow_to_rest(problem, u, lambda, flow) {
        Ok(report) => {
            log::debug!(
                "stable path: overdamped snap at {lambda:.5} came to rest after {} steps \
                 ({} rejected, {} factorisations), {:.4} travelled",
                report.steps,
                report.rejected,
                report.factorizations,
                report.travel
            );
            report.iterations
        }
        Err(e) => {
            // the run's summary says the flow landed the snaps: this one it did not
            log::warn!("stable path: {e}; the minimisation goes on from its last state");
            match e {
                SolveError::NotConverged { iteration, .. } => iteration,
                _ => 0,
            }
        }
    }
}

/// Energy minimisation (after the overdamped snap, where `flow` is given) from `start` at the
/// first load of `targets` where it converges. Returns the state, its load and the iterations
/// spent; the error says why, with the iterations spent.
fn minimize_at_first<P: Problem + ?Sized>(
    problem: &mut P,
    start: &[f64],
    targets: &[f64],
    opts: &MinimizeOptions,
    flow: Option<&FlowOptions>,
) -> Result<(Vec<f64>, f64, usize), (String, usize)> {
    let mut iterations = 0;
    let mut last_error = String::from("no target load");
    for &target in targets {
        let mut v = start.to_vec();
        iterations += flow_first(problem, &mut v, target, flow);
        match minimize_energy(problem, &mut v, target, opts) {
            Ok(report) => return Ok((v, target, iterations + report.iterations)),
            Err(e) => {
                if let SolveError::NotConverged { iteration, .. } = &e {
                    iterations += iteration;
                }
                last_error = format!("at {target:.4}: {e}");
            }
        }
    }
    Err((last_error, iterations))
}

/// The stable state reached from the unstable equilibrium `(u, λ)` pushed by `eta` along its
/// most unstable mode and relaxed by energy minimisation at the first load of `targets` where
/// that converges.
pub(crate) fn leave_unstable_state<P: Problem + ?Sized>(
    problem: &mut P,
    u: &[f64],
    lambda: f64,
    eta: f64,
    targets: &[f64],
    opts: &MinimizeOptions,
    flow: Option<&FlowOptions>,
) -> Result<(Vec<f64>, f64, usize), (String, usize)> {
    let phi = most_unstable_mode(problem, u, lambda).map_err(|e| (e, 0))?;
    let start: Vec<f64> = u.iter().zip(&phi).map(|(a, p)| a + eta * p).collect();
    minimize_at_first(problem, &start, targets, opts, flow)
}

/// The next loads `λ + k step` (`k` in `multiples`), not beyond `end`, without repeats.
fn targets_from(lambda: f64, step: f64, end: f64, multiples: &[f64]) -> Vec<f64> {
    let mut t: Vec<f64> = multiples
        .iter()
        .map(|k| {
            let x = lambda + k * step;
            if step > 0.0 {
                x.min(end)
            } else {
                x.max(end)
            }
        })
        .collect();
    t.dedup();
    t
}

/// The state the path follows and what it has found so far.
struct Walker<'o> {
    opts: &'o StablePathOptions,
    path: StablePath,
    /// Step norm of a regular load step (the scale of pushes and arc-length steps).
    regular_step_norm: Option<f64>,
    leave_unstable: bool,
    /// Load parameter of the start point.
    start_lambda: f64,
    /// Index of the point the current run of load steps started from.
    segment_start: usize,
}

/// Outcome of one segment of the path.
enum Segment {
    /// Go on from the last point.
    Continue,
    /// The path ends.
    End(StablePathEnd),
}

impl Walker<'_> {
    fn last(&self) -> &StablePoint {
        self.path.points.last().expect("the start point")
    }

    fn passed(&self, lambda: f64) -> bool {
        (lambda - self.opts.end) * self.opts.step.signum() >= 0.0
    }

    /// Load steps from the last point until the end, an unstable landing, or a failure.
    fn load_steps<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        observer: &mut dyn FnMut(&StablePoint) -> StepDecision,
    ) -> (Termination, bool) {
        let opts = self.opts;
        let popts = PathOptions {
            max_steps: opts.max_points,
            max_cuts: opts.max_cuts,
            newton: opts.newton,
            locate_critical: false,
            probe_limit_points: false,
            anticipate_folds: opts.folds,
            ..PathOptions::default()
        };
        let start = self.last().clone();
        self.segment_start = self.path.points.len() - 1;
        let leave_unstable = self.leave_unstable;
        let mut stopped_by_observer = false;
        let mut seg: Vec<StablePoint> = Vec::new();
        let result = trace_path(
            problem,
            &start.u,
            start.lambda,
            PathControl::Load { step: opts.step },
            &popts,
            &mut |p| {
                if p.step == 0 {
                    return StepDecision::Continue;
                }
                let point = StablePoint {
                    u: p.u.clone(),
                    lambda: p.lambda,
                    negative_pivots: p.negative_pivots,
                    arrival: Arrival::LoadStep,
                };
                let unstable = leave_unstable && p.negative_pivots.is_some_and(|k| k > 0);
                let decision = if unstable {
                    StepDecision::Continue
                } else {
                    observer(&point)
                };
                seg.push(point);
                stopped_by_observer = decision == StepDecision::Stop;
                if stopped_by_observer || unstable {
                    return StepDecision::Stop;
                }
                let at_end = (p.lambda - opts.end) * opts.step.signum() >= 0.0;
                if at_end {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            },
        );
        self.path.iterations += result.total_iterations;
        if self.regular_step_norm.is_none() && seg.len() >= 2 {
            self.regular_step_norm = Some(distance(&seg[0].u, &seg[1].u));
        }
        self.path.points.extend(seg);
        (result.termination, stopped_by_observer)
    }

    /// Leaves the unstable last point (see the module docs).
    fn leave_unstable_last<P: Problem + ?Sized>(&mut self, problem: &mut P) {
        let opts = self.opts;
        let unstable = self.path.points.pop().expect("the unstable landing point");
        let before = self.last().clone();
        let eta = self
            .regular_step_norm
            .unwrap_or_else(|| distance(&unstable.u, &self.path.points[self.segment_start].u));
        let targets = targets_from(unstable.lambda, opts.step, opts.end, &[0.0, 1.0, 2.0]);
        match leave_unstable_state(
            problem,
            &unstable.u,
            unstable.lambda,
            eta,
            &targets,
            &opts.jump,
            opts.flow.as_ref(),
        ) {
            Ok((u, lambda, iterations)) => {
                log::debug!(
                    "stable path: left the unstable state at {:.5} for {lambda:.5} ({iterations} \
                     iterations)",
                    unstable.lambda
                );
                self.path.iterations += iterations;
                self.path.points.push(StablePoint {
                    u,
                    lambda,
                    negative_pivots: Some(0),
                    arrival: Arrival::Jump {
                        from_lambda: before.lambda,
                        cause: JumpCause::UnstableState,
                    },
                });
            }
            Err((e, iterations)) => {
                // Follow the unstable branch instead (its points are marked unstable).
                self.path.iterations += iterations;
                self.path.notes.push(format!(
                    "leaving the unstable state at {:.4} failed ({e}), the unstable branch was \
                     followed",
                    unstable.lambda
                ));
                self.path.points.push(unstable);
                self.leave_unstable = false;
            }
        }
    }

    /// Arc-length trace of a snap-back from the last point; whether it passed.
    fn trace_snap_back<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        tracing: SnapBackTracing,
    ) -> Result<bool, SolveError> {
        let opts = self.opts;
        let last = self.last().clone();
        let failed_at = last.lambda;
        let last_step = match self.path.points.len() {
            n if n >= 2 => distance(&last.u, &self.path.points[n - 2].u).max(1e-9),
            _ => norm(&linear_response(problem, opts.step)?).max(1e-9),
        };
        // Start with half the (cut) last step, grow up to twice a regular load step: the
        // unstable branch of a snap-back is long compared with the cut steps near its limit.
        let ds_max = self
            .regular_step_norm
            .map_or(last_step, |r| (2.0 * r).max(last_step));
        let control = PathControl::ArcLength {
            initial_step: 0.5 * last_step,
            min_step: 1e-4 * last_step,
            max_step: ds_max,
            kind: ArcLengthKind::Cylindrical,
        };
        let popts = PathOptions {
            max_steps: tracing.max_steps,
            newton: NewtonOptions {
                max_iter: tracing.newton_max_iter,
                ..opts.newton
            },
            locate_critical: false,
            probe_limit_points: false,
            ..PathOptions::default()
        };
        let sign = opts.step.signum();
        let (end, start, span) = (opts.end, self.start_lambda, opts.end - self.start_lambda);
        let mut seg: Vec<StablePoint> = Vec::new();
        let result = trace_path(problem, &last.u, last.lambda, control, &popts, &mut |p| {
            if p.step == 0 {
                return StepDecision::Continue;
            }
            seg.push(StablePoint {
                u: p.u.clone(),
                lambda: p.lambda,
                negative_pivots: p.negative_pivots,
                arrival: Arrival::SnapBack,
            });
            let passed =
                (p.lambda - failed_at - opts.step) * sign >= 0.0 && p.negative_pivots == Some(0);
            let at_end = (p.lambda - end) * sign >= 0.0;
            // far behind the start of the path: the trace went the wrong way
            let lost = (p.lambda - start) * sign < -0.5 * span.abs();
            if passed || at_end || lost {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        });
        self.path.iterations += result.total_iterations;
        let progressed = seg
            .last()
            .is_some_and(|p| (p.lambda - failed_at) * sign > 0.0);
        let passed = progressed && matches!(result.termination, Termination::ObserverStopped);
        log::debug!(
            "stable path: snap-back trace from {failed_at:.5} {} after {} steps ({} iterations)",
            if passed { "passed" } else { "did not pass" },
            seg.len(),
            result.total_iterations
        );
        if passed {
            self.path.snap_backs_traced += 1;
            self.path.points.extend(seg);
        }
        Ok(passed)
    }

    /// The jump past the end of a branch: energy minimisation at the next load (a step or
    /// three further on where that stalls).
    fn jump_past_limit<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Result<(), String> {
        let opts = self.opts;
        let last = self.last().clone();
        let targets = targets_from(last.lambda, opts.step, opts.end, &[1.0, 2.0, 4.0]);
        match minimize_at_first(problem, &last.u, &targets, &opts.jump, opts.flow.as_ref()) {
            Ok((u, lambda, iterations)) => {
                log::debug!(
                    "stable path: jump from {:.5} to {lambda:.5} ({iterations} iterations)",
                    last.lambda
                );
                self.path.iterations += iterations;
                self.path.points.push(StablePoint {
                    u,
                    lambda,
                    negative_pivots: Some(0),
                    arrival: Arrival::Jump {
                        from_lambda: last.lambda,
                        cause: JumpCause::LimitPoint,
                    },
                });
                Ok(())
            }
            Err((e, iterations)) => {
                self.path.iterations += iterations;
                Err(e)
            }
        }
    }

    /// One segment: load steps, then whatever ends them.
    fn segment<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        observer: &mut dyn FnMut(&StablePoint) -> StepDecision,
    ) -> Segment {
        let before = factorizations_so_far();
        let (termination, stopped) = self.load_steps(problem, observer);
        self.path.factorizations.load_steps += factorizations_so_far() - before;
        if stopped {
            return Segment::End(StablePathEnd::Stopped);
        }
        let last = self.last().clone();
        if self.passed(last.lambda) {
            return Segment::End(StablePathEnd::Completed);
        }
        if self.path.points.len() >= self.opts.max_points {
            return Segment::End(StablePathEnd::MaxPoints);
        }
        if self.leave_unstable
            && last.negative_pivots.is_some_and(|k| k > 0)
            && matches!(termination, Termination::ObserverStopped)
        {
            let before = factorizations_so_far();
            self.leave_unstable_last(problem);
            self.path.factorizations.jumps += factorizations_so_far() - before;
            return self.after_jump(observer);
        }
        let Termination::NotConverged {
            residual_norm,
            reason,
            ..
        } = termination
        else {
            return Segment::End(StablePathEnd::MaxPoints);
        };
        if let Some(tracing) = self.opts.snap_back {
            let before = factorizations_so_far();
            let traced = self.trace_snap_back(problem, tracing);
            self.path.factorizations.snap_backs += factorizations_so_far() - before;
            match traced {
                Ok(true) => return self.after_points_added(last.lambda, observer),
                Ok(false) => {}
                Err(e) => self.path.notes.push(format!("snap-back trace failed: {e}")),
            }
        }
        let before = factorizations_so_far();
        let jumped = self.jump_past_limit(problem);
        self.path.factorizations.jumps += factorizations_so_far() - before;
        match jumped {
            Ok(()) => self.after_jump(observer),
            Err(e) => Segment::End(StablePathEnd::Stuck {
                lambda: last.lambda,
                residual_norm,
                reason: format!(
                    "the load step failed ({reason}); neither an arc-length trace nor a jump \
                     passed the limit: {e}"
                ),
            }),
        }
    }

    /// Shows the point a jump reached to the observer.
    fn after_jump(&mut self, observer: &mut dyn FnMut(&StablePoint) -> StepDecision) -> Segment {
        if observer(self.last()) == StepDecision::Stop {
            return Segment::End(StablePathEnd::Stopped);
        }
        self.check_end()
    }

    /// Shows the points a trace added after `lambda` to the observer.
    fn after_points_added(
        &mut self,
        from: f64,
        observer: &mut dyn FnMut(&StablePoint) -> StepDecision,
    ) -> Segment {
        let first_new = self
            .path
            .points
            .iter()
            .rposition(|p| p.lambda == from && !matches!(p.arrival, Arrival::SnapBack))
            .map_or(0, |k| k + 1);
        for k in first_new..self.path.points.len() {
            if observer(&self.path.points[k]) == StepDecision::Stop {
                return Segment::End(StablePathEnd::Stopped);
            }
        }
        self.check_end()
    }

    fn check_end(&self) -> Segment {
        if self.passed(self.last().lambda) {
            Segment::End(StablePathEnd::Completed)
        } else if self.path.points.len() >= self.opts.max_points {
            Segment::End(StablePathEnd::MaxPoints)
        } else {
            Segment::Continue
        }
    }
}

/// Follows the stable path of `problem` from the equilibrium `(u0, lambda0)` to
/// `opts.end` (see the module docs). The observer sees every new point (not the start point)
/// and may stop the path. Never panics on numerical trouble; the start point must be an
/// equilibrium (it is corrected by the first load step's solver).
pub fn follow_stable_path<P: Problem + ?Sized>(
    problem: &mut P,
    u0: &[f64],
    lambda0: f64,
    opts: &StablePathOptions,
    observer: &mut dyn FnMut(&StablePoint) -> StepDecision,
) -> StablePath {
    let mut walker = Walker {
        opts,
        path: StablePath {
            points: vec![StablePoint {
                u: u0.to_vec(),
                lambda: lambda0,
                negative_pivots: Some(0),
                arrival: Arrival::Start,
            }],
            end: StablePathEnd::Completed,
            snap_backs_traced: 0,
            notes: Vec::new(),
            iterations: 0,
            factorizations: SegmentFactorizations::default(),
        },
        regular_step_norm: None,
        leave_unstable: opts.leave_unstable,
        start_lambda: lambda0,
        segment_start: 0,
    };
    if !(opts.step.is_finite() && opts.step != 0.0 && opts.end.is_finite()) {
        walker.path.end = StablePathEnd::Stuck {
            lambda: lambda0,
            residual_norm: f64::NAN,
            reason: format!(
                "the load step {} must be finite and non-zero and the end {} finite",
                opts.step, opts.end
            ),
        };
        return walker.path;
    }
    if walker.passed(lambda0) {
        return walker.path;
    }
    walker.path.end = loop {
        match walker.segment(problem, observer) {
            Segment::Continue => continue,
            Segment::End(end) => break end,
        }
    };
    walker.path
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use manta_linalg::{LowRankTerm, SparsityPattern};

    use super::{leave_unstable_state, targets_from};
    use crate::{MinimizeOptions, Problem, ProblemError};

    fn leave(
        problem: &mut DoubleWell,
        u: &[f64],
        eta: f64,
        targets: &[f64],
    ) -> Result<(Vec<f64>, f64, usize), (String, usize)> {
        leave_unstable_state(
            problem,
            u,
            0.0,
            eta,
            targets,
            &MinimizeOptions::default(),
            None,
        )
    }

    #[test]
    fn targets_stop_at_the_end_in_either_direction() {
        assert_eq!(
            targets_from(1.0, 0.5, 2.2, &[1.0, 2.0, 4.0]),
            vec![1.5, 2.0, 2.2]
        );
        assert_eq!(targets_from(2.0, 0.5, 2.2, &[1.0, 2.0, 4.0]), vec![2.2]);
        assert_eq!(
            targets_from(0.0, -1.0, -1.5, &[0.0, 1.0, 2.0]),
            vec![0.0, -1.0, -1.5]
        );
    }

    /// `Π = a (x² - 1)² / 4 + y² / 2 + z² + c x y - λ x⁶`: at `λ = 0` a saddle at the origin
    /// (unstable along `x`) and minima near `x = ±1`; for `λ > 0` (with `a = 1`) no minimum.
    struct DoubleWell {
        a: f64,
        c: f64,
        pattern: Arc<SparsityPattern>,
    }

    impl DoubleWell {
        fn new(a: f64, c: f64) -> Self {
            let element = [0usize, 1, 2];
            let pattern = SparsityPattern::from_element_nodes(3, 1, [element.as_slice()]);
            DoubleWell {
                a,
                c,
                pattern: Arc::new(pattern),
            }
        }
    }

    impl Problem for DoubleWell {
        fn num_dofs(&self) -> usize {
            3
        }
        fn pattern(&self) -> Arc<SparsityPattern> {
            self.pattern.clone()
        }
        fn residual(
            &mut self,
            u: &[f64],
            lambda: f64,
            r: &mut [f64],
            q: &mut [f64],
        ) -> Result<Option<f64>, ProblemError> {
            let (x, y, z) = (u[0], u[1], u[2]);
            r[0] = self.a * x * (x * x - 1.0) + self.c * y - 6.0 * lambda * x.powi(5);
            r[1] = y + self.c * x;
            r[2] = 2.0 * z;
            q.iter_mut().for_each(|v| *v = 0.0);
            q[0] = 6.0 * x.powi(5);
            let pi = 0.25 * self.a * (x * x - 1.0).powi(2) + 0.5 * y * y + z * z + self.c * x * y
                - lambda * x.powi(6);
            Ok(Some(pi))
        }
        fn tangent(
            &mut self,
            u: &[f64],
            lambda: f64,
            values: &mut [f64],
            _low_rank: &mut Vec<LowRankTerm>,
        ) -> Result<(), ProblemError> {
            let x = u[0];
            let p = self.pattern.clone();
            for (i, j, v) in [
                (
                    0,
                    0,
                    self.a * (3.0 * x * x - 1.0) - 30.0 * lambda * x.powi(4),
                ),
                (0, 1, self.c),
                (1, 1, 1.0),
                (2, 2, 2.0),
            ] {
                values[p.position(i, j).expect("entry in the pattern")] += v;
            }
            Ok(())
        }
    }

    #[test]
    fn an_unstable_equilibrium_is_left_for_a_minimum_along_its_unstable_mode() {
        for (a, c) in [(1.0, 0.0), (0.5, 0.3)] {
            let mut problem = DoubleWell::new(a, c);
            let (u, _, iterations) =
                leave(&mut problem, &[0.0; 3], 0.1, &[0.0]).expect("a minimum");
            // The minimum of the coupled well: a x (x² - 1) = c² x, y = -c x.
            let x_min = (1.0 + c * c / a).sqrt();
            assert!(
                (u[0].abs() - x_min).abs() < 1e-6,
                "a {a} c {c}: x = {} (expected ±{x_min}), {iterations} iterations",
                u[0]
            );
            assert!((u[1] + c * u[0]).abs() < 1e-6 && u[2].abs() < 1e-9, "{u:?}");
            // The sign rule: the mode's largest component (x) is pushed positive.
            assert!(u[0] > 0.0, "a {a} c {c}: went to x = {}", u[0]);
        }
    }

    #[test]
    fn a_failed_minimisation_is_retried_at_the_next_target() {
        let mut problem = DoubleWell::new(1.0, 0.0);
        // No minimum at λ = 1 (the energy falls without bound along x); one at λ = 0.
        let (u, target, iterations) = leave(&mut problem, &[0.0; 3], 0.1, &[1.0, 0.0])
            .expect("a minimum at the second target");
        assert_eq!(target, 0.0);
        assert!((u[0] - 1.0).abs() < 1e-6, "{u:?}");
        assert!(iterations > 0);
        let (message, _) =
            leave(&mut problem, &[0.0; 3], 0.1, &[1.0]).expect_err("no minimum at λ = 1");
        assert!(message.starts_with("at 1.0000:"), "{message}");
        let (message, _) = leave(&mut problem, &[0.0; 3], 0.1, &[]).unwrap_err();
        assert_eq!(message, "no target load");
    }

    #[test]
    fn a_stable_equilibrium_has_no_unstable_mode_to_leave_along() {
        let mut problem = DoubleWell::new(1.0, 0.0);
        let err = leave(&mut problem, &[1.0, 0.0, 0.0], 0.1, &[0.0]).unwrap_err();
        assert!(err.0.contains("no negative eigenvalue"), "{err:?}");
    }
}
