//! Indentation test of a dome cell: the nodes of a small patch at the apex are pushed down
//! together (vertical displacement `d = lambda` prescribed, in-plane free) from 0 to `2.2 h`,
//! traced by arc-length in `(u, lambda)` so that snap-backs in `d` are followed too.
//! Curve: apex displacement (mm), indenter force (N), strain energy (mJ), negative pivots.
//! A displacement step that lands on an equilibrium with negative pivots (the symmetric path
//! past a bifurcation) is left as a test machine leaves it: the state is pushed along its most
//! unstable mode and relaxed by energy minimisation at the same displacement (or a step or two
//! on, where a stalled minimisation is retried), and the path goes on from that stable state (a
//! jump in the curve from the last stable point; the unstable landing point is dropped). So
//! every mesh follows the stable branch after a bifurcation, not whichever branch its
//! round-off picks.
//! Then the inverted zero-force state is released (patch free) and certified.

use std::time::Instant;

use manta_geometry::DesignMesh;
use manta_solvers::{
    linear_response, minimize_energy, newton_solve, stability_certificate, trace_path,
    ArcLengthKind, MinimizeOptions, NewtonOptions, PathControl, PathOptions, Problem, SolveError,
    StabilityOptions, StepDecision, Termination,
};
use serde::Serialize;

use super::cell::DomeCell;
use super::classify::{classify, curve_features, Classification, CurveFeatures};
use super::indentable::Indentable;
use crate::StudyError;

/// One converged point of the indentation path.
#[derive(Clone, Debug, Serialize)]
pub struct CurvePoint {
    pub displacement_mm: f64,
    pub force_n: f64,
    pub energy_mj: f64,
    pub negative_pivots: Option<usize>,
}

/// The released inverted equilibrium.
#[derive(Clone, Debug, Serialize)]
pub struct InvertedState {
    pub apex_displacement_mm: f64,
    pub energy_mj: f64,
    pub negative_pivots: usize,
    pub smallest_eigenvalues: Vec<f64>,
    pub stable: bool,
}

/// Options of the indentation test.
#[derive(Clone, Debug)]
pub struct IndentationOptions {
    /// Final displacement as a multiple of the dome height.
    pub depth_factor: f64,
    /// Arc-length steps per dome height (initial step size control).
    pub steps_per_height: f64,
    pub max_steps: usize,
}

impl Default for IndentationOptions {
    fn default() -> Self {
        IndentationOptions {
            depth_factor: 2.2,
            steps_per_height: 40.0,
            max_steps: 600,
        }
    }
}

/// Everything the indentation test computed.
pub struct IndentationResult {
    pub curve: Vec<CurvePoint>,
    /// Full displacement vectors of the curve points (for VTU output).
    pub states: Vec<Vec<f64>>,
    pub features: CurveFeatures,
    pub classification: Classification,
    pub inverted: Option<InvertedState>,
    /// Strain energy of the unstable zero-force state (the top of the barrier between ground
    /// and inverted states); an upper bound (highest traced energy before the inverted state)
    /// when the path jumped over that state.
    pub energy_barrier_mj: Option<f64>,
    pub nodes: usize,
    pub dofs: usize,
    pub newton_iterations: usize,
    pub wall_s: f64,
    /// Why the path ended ("completed" when the final depth was reached).
    pub termination: String,
    /// Curve indices reached by a jump (a snap-through at fixed displacement): the segment
    /// `k - 1 -> k` is not an equilibrium path.
    pub jump_ends: Vec<usize>,
    pub mesh: DesignMesh,
    pub min_angle_deg: f64,
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn interpolate(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

/// Energy minimisation of a jump to the next stable state. The budget is above the default
/// 200: on fine meshes the energy falls along a long valley of negative curvature (h = 6.5 at
/// mesh 0.28, the jump past 10.44 mm: 2 negative pivots at the start, still 1 after 200
/// iterations of the plain shifted iteration, residual 0.056 N).
const JUMP_MINIMIZATION: MinimizeOptions = MinimizeOptions {
    max_iter: 600,
    rtol: 1e-8,
    initial_shift: 1e-4,
    armijo: 1e-4,
    max_backtracks: 8,
    negative_curvature: true,
};

/// The stable state reached from the unstable equilibrium `(u, lambda)`: `u + eta phi`, with
/// `phi` the unit eigenvector of the most negative of the tangent eigenvalues nearest zero
/// (just past a bifurcation the unstable ones are; sign fixed by its largest component, so the
/// choice is deterministic), relaxed by energy minimisation at the first load of `targets`
/// where the minimisation converges (a stall in a flat valley at `lambda` is retried a step or
/// two on, where the valley is steeper). Returns the state, its load and the iterations spent;
/// the error says why, with the iterations spent.
fn leave_unstable_state<P: Problem + ?Sized>(
    model: &mut P,
    u: &[f64],
    lambda: f64,
    eta: f64,
    targets: &[f64],
) -> Result<(Vec<f64>, f64, usize), (String, usize)> {
    let certify = |model: &mut P, count: usize| {
        let opts = StabilityOptions {
            eigen_count: count,
            ..StabilityOptions::default()
        };
        stability_certificate(model, u, lambda, &opts).map_err(|e| (e.to_string(), 0))
    };
    let most_negative = |cert: &manta_solvers::StabilityCertificate| {
        cert.eigenvectors
            .iter()
            .zip(&cert.eigenvalues)
            .filter(|(_, mu)| **mu < 0.0)
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(phi, _)| phi.clone())
    };
    let mut cert = certify(model, 4)?;
    if most_negative(&cert).is_none() && cert.negative > 0 {
        // More negative eigenvalues than the estimates reached: ask for all of them.
        cert = certify(model, cert.negative + 4)?;
    }
    let phi = most_negative(&cert).ok_or_else(|| {
        (
            format!(
                "no negative eigenvalue estimate ({:?}{}) for {} negative pivots",
                cert.eigenvalues,
                cert.eigen_error
                    .as_deref()
                    .map_or(String::new(), |e| format!(", {e}")),
                cert.negative
            ),
            0,
        )
    })?;
    let norm = phi.iter().map(|v| v * v).sum::<f64>().sqrt();
    let largest = phi
        .iter()
        .copied()
        .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m });
    if norm <= 0.0 || !norm.is_finite() {
        return Err(("zero eigenvector estimate".into(), 0));
    }
    let scale = eta * largest.signum() / norm;
    let start: Vec<f64> = u.iter().zip(&phi).map(|(a, p)| a + scale * p).collect();
    let mut iterations = 0;
    let mut last_error = String::from("no target load");
    for &target in targets {
        let mut v = start.clone();
        match minimize_energy(model, &mut v, target, &JUMP_MINIMIZATION) {
            Ok(report) => return Ok((v, target, iterations + report.iterations)),
            Err(e) => {
                if let SolveError::NotConverged { iteration, .. } = &e {
                    iterations += iteration;
                }
                last_error = format!("at {target:.4} mm: {e}");
            }
        }
    }
    Err((last_error, iterations))
}

/// Runs the indentation test.
pub fn run(cell: &DomeCell, opts: &IndentationOptions) -> Result<IndentationResult, StudyError> {
    let start = Instant::now();
    let (model, mesh, patch) = cell.indentation_model()?;
    run_model(cell, opts, start, model, mesh, &patch, |m| {
        cell.released_model(m)
    })
}

/// The indentation test on any model of the cell (shell or solid): `patch` in the model's
/// node numbering, `release` builds the model with the patch free.
pub fn run_model<M: Indentable>(
    cell: &DomeCell,
    opts: &IndentationOptions,
    start: Instant,
    mut model: M,
    mesh: DesignMesh,
    patch: &[usize],
    release: impl Fn(&DesignMesh) -> Result<M, StudyError>,
) -> Result<IndentationResult, StudyError> {
    let debug = std::env::var_os("MANTA_DEBUG").is_some();
    let n = model.num_dofs();
    let depth = opts.depth_factor * cell.height;
    let step = cell.height / opts.steps_per_height;
    let mut popts = PathOptions {
        max_steps: opts.max_steps,
        locate_critical: false,
        probe_limit_points: false,
        ..PathOptions::default()
    };
    // A displacement step that needs more than 12 corrections is near a limit of the
    // displacement: cut it at most 3 times, then let the arc-length take over (each failed
    // attempt costs its full iteration budget).
    popts.newton.max_iter = 12;
    popts.max_cuts = 3;
    // Step norm of a regular displacement step, the scale of the arc-length steps.
    let mut regular_step_norm: Option<f64> = None;
    // Displacement control; where it finds no nearby equilibrium (a snap-back in the
    // displacement) the snap-back is traced by arc-length until the displacement has passed
    // the failure point on a stable branch, then displacement control resumes.
    let mut raw: Vec<(Vec<f64>, f64, Option<usize>)> = vec![(vec![0.0; n], 0.0, Some(0))];
    let mut total_iterations = 0;
    let mut termination = String::from("completed");
    // Snap-backs the arc-length followed through.
    let mut snap_backs_traced = 0usize;
    let mut jumps: Vec<f64> = Vec::new();
    let mut jump_ends: Vec<usize> = Vec::new();
    // Leave states that displacement control finds unstable (see below); switched off for the
    // rest of the run if that ever fails.
    let mut leave_unstable = true;
    // Remarks appended to the termination line.
    let mut notes: Vec<String> = Vec::new();
    loop {
        let (u0, l0, _) = raw.last().cloned().expect("start point");
        if l0 >= depth || raw.len() > opts.max_steps {
            break;
        }
        let mut seg: Vec<(Vec<f64>, f64, Option<usize>)> = Vec::new();
        let result = trace_path(
            &mut model,
            &u0,
            l0,
            PathControl::Load { step },
            &popts,
            &mut |p| {
                if debug {
                    eprintln!(
                        "disp  step {:4} lambda {:9.5} it {:3} ds {:.3e} neg {:?}",
                        p.step, p.lambda, p.iterations, p.arc_length_step, p.negative_pivots
                    );
                }
                seg.push((p.u.clone(), p.lambda, p.negative_pivots));
                let unstable = leave_unstable && p.negative_pivots.is_some_and(|k| k > 0);
                if p.lambda >= depth || unstable {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            },
        );
        total_iterations += result.total_iterations;
        if regular_step_norm.is_none() && seg.len() >= 3 {
            regular_step_norm = Some(distance(&seg[1].0, &seg[2].0));
        }
        raw.extend(seg.into_iter().skip(1));
        let (u_end, l_end, pivots_end) = raw.last().cloned().expect("converged point");
        if leave_unstable
            && pivots_end.is_some_and(|k| k > 0)
            && matches!(result.termination, Termination::ObserverStopped)
            && l_end < depth
        {
            // A displacement step landed on an equilibrium that is unstable under displacement
            // control (a bifurcation of the symmetric path): the test machine leaves it. The
            // next stable state at this displacement is the energy minimum reached from the
            // unstable state pushed along its most unstable mode.
            let amplitude = regular_step_norm.unwrap_or_else(|| distance(&u_end, &u0));
            let mut targets: Vec<f64> = [0.0, 1.0, 2.0]
                .iter()
                .map(|k| (l_end + k * step).min(depth))
                .collect();
            targets.dedup();
            match leave_unstable_state(&mut model, &u_end, l_end, amplitude, &targets) {
                Ok((u_stable, target, iterations)) => {
                    total_iterations += iterations;
                    if debug {
                        eprintln!(
                            "left the unstable state at {l_end:.5} for {target:.5} ({iterations} its)"
                        );
                    }
                    // The unstable landing point is not part of the traced path: the jump
                    // starts at the last stable point, as the snap-back jumps below do.
                    raw.pop();
                    let (_, l_stable, _) = raw.last().expect("start point");
                    jumps.push(*l_stable);
                    jump_ends.push(raw.len());
                    raw.push((u_stable, target, Some(0)));
                }
                Err((e, iterations)) => {
                    // Follow the unstable branch instead (the curve marks it unstable).
                    total_iterations += iterations;
                    notes.push(format!(
                        "leaving the unstable state at {l_end:.4} mm failed ({e}), the unstable \
                         branch was followed"
                    ));
                    leave_unstable = false;
                }
            }
            continue;
        }
        let Termination::NotConverged {
            step: k,
            lambda,
            residual_norm,
            reason,
        } = &result.termination
        else {
            break;
        };
        // snap-back: arc-length from the last converged point
        let (u1, l1, _) = raw.last().cloned().expect("converged point");
        let failed_at = l1;
        let last_step = if raw.len() >= 2 {
            distance(&u1, &raw[raw.len() - 2].0).max(1e-9)
        } else {
            let u_lin = linear_response(&mut model, step)
                .map_err(|e| StudyError::solve("indentation (linear response)", e.to_string()))?;
            u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9)
        };
        // Start with the (cut) last step, grow up to twice a regular displacement step: the
        // unstable branch of a snap-back is long compared with the cut steps near its limit.
        let ds = last_step;
        let ds_max = regular_step_norm.map_or(ds, |r| (2.0 * r).max(ds));
        let control = PathControl::ArcLength {
            initial_step: 0.5 * ds,
            min_step: 1e-4 * ds,
            max_step: ds_max,
            kind: ArcLengthKind::Cylindrical,
        };
        let mut seg: Vec<(Vec<f64>, f64, Option<usize>)> = Vec::new();
        let arc_opts = PathOptions {
            max_steps: 30,
            newton: NewtonOptions {
                max_iter: 15,
                ..popts.newton
            },
            ..popts
        };
        let result = trace_path(&mut model, &u1, l1, control, &arc_opts, &mut |p| {
            if debug {
                eprintln!(
                    "arc   step {:4} lambda {:9.5} it {:3} ds {:.3e} neg {:?}",
                    p.step, p.lambda, p.iterations, p.arc_length_step, p.negative_pivots
                );
            }
            seg.push((p.u.clone(), p.lambda, p.negative_pivots));
            let passed = p.lambda >= failed_at + step && p.negative_pivots == Some(0);
            if passed || p.lambda >= depth || p.lambda < -0.5 * depth {
                StepDecision::Stop
            } else {
                StepDecision::Continue
            }
        });
        total_iterations += result.total_iterations;
        let progressed = seg.last().is_some_and(|(_, l, _)| *l > failed_at);
        if progressed && matches!(result.termination, Termination::ObserverStopped) {
            snap_backs_traced += 1;
            raw.extend(seg.into_iter().skip(1));
            continue;
        }
        // The arc-length could not follow the snap-back (branches too close or a long chain
        // of loops): jump to the next stable state at the next displacement, as a
        // displacement-controlled test machine does, by minimising the energy there (Newton
        // alone would land on the nearest equilibrium, stable or not), and say so.
        // A minimisation that stalls in a flat valley of the energy at the next displacement
        // is retried a step or three further on, where the valley of the next stable state is
        // steeper (the test machine jumps there anyway).
        let mut u_jump = u1.clone();
        let mut target = (l1 + step).min(depth);
        let mut jump = minimize_energy(&mut model, &mut u_jump, target, &JUMP_MINIMIZATION);
        for advance in [2.0, 4.0] {
            if debug {
                eprintln!("jump from {l1:.5} to {target:.5}: {jump:?}");
            }
            let Err(SolveError::NotConverged { iteration, .. }) = &jump else {
                break;
            };
            if target >= depth {
                break;
            }
            total_iterations += iteration;
            u_jump.clone_from(&u1);
            target = (l1 + advance * step).min(depth);
            jump = minimize_energy(&mut model, &mut u_jump, target, &JUMP_MINIMIZATION);
        }
        if let Ok(report) = &jump {
            total_iterations += report.iterations;
            jumps.push(l1);
            jump_ends.push(raw.len());
            raw.push((u_jump, target, Some(0)));
            continue;
        }
        let result = jump.map(|_| ()).unwrap_err();
        termination = format!(
            "displacement control stopped at step {k}, displacement {lambda:.4} mm, residual {residual_norm:.3e} N ({reason}); neither arc-length nor a jump passed the snap-back: {result}"
        );
        break;
    }
    let mut curve = Vec::with_capacity(raw.len());
    let mut states = Vec::with_capacity(raw.len());
    for (u, lambda, negative_pivots) in &raw {
        let r = model
            .reactions(u, *lambda)
            .map_err(|e| StudyError::solve("indentation (reaction)", e.to_string()))?;
        let energy = model.strain_energy_mj(u, *lambda)?;
        let force: f64 = patch.iter().map(|&k| -r[3 * k + 2]).sum();
        curve.push(CurvePoint {
            displacement_mm: *lambda,
            force_n: force,
            energy_mj: energy,
            negative_pivots: *negative_pivots,
        });
        states.push(model.surface_displacement(u, *lambda));
    }
    if termination == "completed" && (snap_backs_traced > 0 || !jumps.is_empty()) {
        termination = format!(
            "completed ({} snap-back(s) traced by arc-length, jumps at displacement {:?} mm)",
            snap_backs_traced, jumps
        );
    }
    for note in &notes {
        termination = format!("{termination}; {note}");
    }
    let d: Vec<f64> = curve.iter().map(|c| c.displacement_mm).collect();
    let f: Vec<f64> = curve.iter().map(|c| c.force_n).collect();
    let features = curve_features(&d, &f, 1e-3, &jump_ends);

    // release the inverted zero-force state and certify it
    let mut inverted: Option<InvertedState> = None;
    // Release each zero-force candidate on the inverted side until one is a stable inverted state.
    for &(k, s) in &features.rising_crossings {
        let full = |(u, l, _): &(Vec<f64>, f64, Option<usize>)| model.full_displacement_of(u, *l);
        let guess = interpolate(&full(&raw[k]), &full(&raw[k + 1]), s);
        let mut released = release(&mesh)?;
        let mut u = guess;
        let mut lambda = 0.0;
        let nopts = NewtonOptions {
            max_iter: 40,
            ..NewtonOptions::default()
        };
        if newton_solve(&mut released, &mut u, &mut lambda, None, &nopts).is_err() {
            continue;
        }
        let cert = stability_certificate(&mut released, &u, 0.0, &StabilityOptions::default())
            .map_err(|e| StudyError::solve("stability certificate", e.to_string()))?;
        let apex = mesh.apex_nodes[0];
        let apex_d = -released.surface_displacement(&u, 0.0)[3 * apex + 2];
        let state = InvertedState {
            apex_displacement_mm: apex_d,
            energy_mj: released.strain_energy_mj(&u, 0.0)?,
            negative_pivots: cert.negative,
            smallest_eigenvalues: cert.eigenvalues.clone(),
            stable: cert.stable && apex_d > cell.height,
        };
        let stable = state.stable;
        if inverted.is_none() || stable {
            inverted = Some(state);
        }
        if stable {
            break;
        }
    }
    let classification = classify(
        &features,
        inverted.as_ref().map(|s| s.stable),
        termination.starts_with("completed"),
    );
    // The unstable zero-force state tops the barrier; where the path jumped over it, the
    // highest strain energy of the traced states before the inverted state bounds it above.
    let energy_barrier_mj = features
        .barrier_crossing
        .map(|(k, s)| curve[k].energy_mj + s * (curve[k + 1].energy_mj - curve[k].energy_mj))
        .or_else(|| {
            features.inverted_crossing.map(|(k, _)| {
                curve[..=k]
                    .iter()
                    .map(|c| c.energy_mj)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
        });
    Ok(IndentationResult {
        nodes: model.node_count(),
        dofs: n,
        newton_iterations: total_iterations,
        jump_ends,
        wall_s: start.elapsed().as_secs_f64(),
        termination,
        min_angle_deg: mesh.min_angle_deg,
        curve,
        states,
        features,
        classification,
        inverted,
        energy_barrier_mj,
        mesh,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use manta_linalg::{LowRankTerm, SparsityPattern};
    use manta_solvers::{Problem, ProblemError};

    use super::leave_unstable_state;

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
                leave_unstable_state(&mut problem, &[0.0; 3], 0.0, 0.1, &[0.0]).expect("a minimum");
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
        let (u, target, iterations) =
            leave_unstable_state(&mut problem, &[0.0; 3], 0.0, 0.1, &[1.0, 0.0])
                .expect("a minimum at the second target");
        assert_eq!(target, 0.0);
        assert!((u[0] - 1.0).abs() < 1e-6, "{u:?}");
        assert!(iterations > 0);
        let (message, _) = leave_unstable_state(&mut problem, &[0.0; 3], 0.0, 0.1, &[1.0])
            .expect_err("no minimum at λ = 1");
        assert!(message.starts_with("at 1.0000 mm"), "{message}");
        let (message, _) =
            leave_unstable_state(&mut problem, &[0.0; 3], 0.0, 0.1, &[]).unwrap_err();
        assert_eq!(message, "no target load");
    }

    #[test]
    fn a_stable_equilibrium_has_no_unstable_mode_to_leave_along() {
        let mut problem = DoubleWell::new(1.0, 0.0);
        let err =
            leave_unstable_state(&mut problem, &[1.0, 0.0, 0.0], 0.0, 0.1, &[0.0]).unwrap_err();
        assert!(err.0.contains("no negative eigenvalue"), "{err:?}");
    }
}
