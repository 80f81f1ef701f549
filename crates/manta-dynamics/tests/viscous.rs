//! Kelvin–Voigt viscosity in the time integrators: the modal damping of a clamped plate
//! (problem 11's plate, coarse mesh) against `zeta = tau omega / 2`, the energy audit of a
//! large-deflection cantilever with the viscosity on, and the same cantilever with and without
//! Broyden steps on the held factorisation (same motion, fewer Newton iterations) and, with
//! adaptive steps, with and without the settled test (same motion within the step tolerance,
//! fewer iterations).

use std::f64::consts::PI;

mod common;

use common::{clamped_plate, peaks};
use manta_dynamics::{
    integrate, natural_frequencies, AdaptiveOptions, DynamicOptions, DynamicResult, History,
    LoadFactorLoading, Mass, ModeOptions, Observation, Scheme,
};
use manta_mesh::{rectangle_structured, DiagonalPattern};
use manta_model::{EdgeCondition, Load, Material, ShellModel, ShellSpec};
use manta_solvers::Problem;

/// Damping ratio of mode 1 measured on a free vibration started in mode 1, with `steps`
/// per period; returns (measured zeta, tau omega / 2).
fn plate_mode_damping(model: &mut ShellModel, steps: f64, zeta_target: f64) -> (f64, f64) {
    let n = model.num_dofs();
    let mass = Mass::Consistent(model.consistent_mass());
    let modes =
        natural_frequencies(model, &mass, &vec![0.0; n], 0.0, 1, &ModeOptions::default()).unwrap();
    let omega = 2.0 * PI * modes[0].frequency_hz;
    let phi = &modes[0].shape;
    let peak = phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // small amplitude: 1 % of the thickness
    let u0: Vec<f64> = phi.iter().map(|v| 2e-3 * v / peak).collect();
    let tau = 2.0 * zeta_target / omega;
    let period = 2.0 * PI / omega;
    let opts = DynamicOptions {
        scheme: Scheme::GeneralizedAlpha { rho_inf: 1.0 },
        viscous_tau: tau,
        end_time: 5.2 * period,
        step: period / steps,
        ..DynamicOptions::default()
    };
    let mut mphi = vec![0.0; n];
    mass.apply(phi, &mut mphi, model.fixed_dofs());
    let mut q = Vec::new();
    let res = integrate(
        model,
        &LoadFactorLoading(History::Constant { value: 0.0 }),
        &mass,
        &u0,
        &vec![0.0; n],
        0.0,
        &opts,
        &mut |s| {
            q.push(s.u.iter().zip(&mphi).map(|(a, b)| a * b).sum::<f64>());
            Observation::Continue
        },
    )
    .unwrap();
    assert!(res.failure.is_none(), "{:?}", res.failure);
    // the viscous part is all the dissipation here
    assert!((res.viscous_dissipated - res.audit.current.dissipated).abs() < 1e-12);
    let p = peaks(&q);
    assert!(p.len() >= 5, "{} peaks", p.len());
    let k = p.len() - 1;
    let d = (p[0] / p[k]).ln() / k as f64;
    let zeta = d / (4.0 * PI * PI + d * d).sqrt();
    (zeta, tau * omega / 2.0)
}

#[test]
fn kelvin_voigt_damps_plate_mode_one_at_tau_omega_over_two() {
    let mut model = clamped_plate(2.2);
    let mut errors = Vec::new();
    for steps in [40.0, 80.0] {
        let (zeta, predicted) = plate_mode_damping(&mut model, steps, 0.02);
        let err = zeta / predicted - 1.0;
        println!(
            "{} DOFs, {steps} steps/period: zeta = {zeta:.6}, tau omega / 2 = {predicted:.6}, \
             relative error {err:+.2e}",
            model.num_dofs()
        );
        errors.push(err.abs());
    }
    assert!(errors[1] < 2e-3, "{errors:?}");
    // the remaining error is the scheme's O((omega h)^2) damping error
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
}

/// Cantilever strip 40 x 4 mm, t = 0.5 mm, under a suddenly applied tip load that bends it to
/// a large rotation (P L^2 / EI = 1.8), then ringing down through the viscosity.
fn cantilever() -> (ShellModel, Mass) {
    let (nx, ny) = (10, 1);
    let mesh =
        rectangle_structured(0.0, 0.0, 40.0, 4.0, nx, ny, DiagonalPattern::Alternating).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.5,
        Material::NeoHookean {
            youngs: 26.0,
            poisson: 0.45,
        },
    );
    spec.density = 1.1e-9;
    spec.fix_nodes_where(|p| p[0] == 0.0, &[0, 1, 2]);
    spec.edges_where(|p| p[0] == 0.0, EdgeCondition::Clamped);
    for j in 0..=ny {
        spec.loads.push(Load::NodalForce {
            node: j * (nx + 1) + nx,
            force: [0.0, 0.0, 1.0e-3 / (ny + 1) as f64],
            scaled: true,
        });
    }
    let model = ShellModel::new(spec).unwrap();
    let mass = Mass::Lumped(model.lumped_mass());
    (model, mass)
}

/// The cantilever's response to its tip load stepped to 0.6 at t = 0 under `opts`: the largest
/// tip deflection (mm) and the run.
fn step_response(
    model: &mut ShellModel,
    mass: &Mass,
    opts: &DynamicOptions,
) -> (f64, DynamicResult) {
    let n = model.num_dofs();
    let tip = 3 * 10 + 2; // node 10 (x = 40, y = 0), z
    let mut max_tip = 0.0f64;
    let res = integrate(
        model,
        &LoadFactorLoading(History::Step {
            at: 0.0,
            value: 0.6,
        }),
        mass,
        &vec![0.0; n],
        &vec![0.0; n],
        0.0,
        opts,
        &mut |s| {
            max_tip = max_tip.max(s.u[tip].abs());
            Observation::Continue
        },
    )
    .unwrap();
    (max_tip, res)
}

#[test]
fn energy_audit_closes_with_kelvin_voigt_viscosity_on_a_large_deflection_cantilever() {
    let (mut model, mass) = cantilever();
    let n = model.num_dofs();
    let modes = natural_frequencies(
        &mut model,
        &mass,
        &vec![0.0; n],
        0.0,
        1,
        &ModeOptions::default(),
    )
    .unwrap();
    let f1 = modes[0].frequency_hz;
    let omega = 2.0 * PI * f1;
    let period = 1.0 / f1;
    let mut results = Vec::new();
    for scheme in [
        Scheme::EnergyConsistent,
        Scheme::GeneralizedAlpha { rho_inf: 1.0 },
    ] {
        let opts = DynamicOptions {
            scheme,
            // zeta = 5 % in mode 1 (and more above: stiffness-proportional)
            viscous_tau: 2.0 * 0.05 / omega,
            end_time: 2.5 * period,
            step: period / 100.0,
            ..DynamicOptions::default()
        };
        let (max_tip, res) = step_response(&mut model, &mass, &opts);
        assert!(res.failure.is_none(), "{scheme:?}: {:?}", res.failure);
        println!(
            "{} steps, {} cuts, {} Newton iterations",
            res.steps, res.cuts, res.newton_iterations
        );
        let e = res.audit.current;
        println!(
            "{}: tip {max_tip:.2} mm, work {:.4e} mJ, dissipated {:.4e} mJ (viscous {:.4e}), \
             T + U {:.4e} mJ, balance error {:.2e}",
            scheme.name(),
            e.external_work,
            e.dissipated,
            res.viscous_dissipated,
            e.kinetic + e.strain,
            res.audit.max_relative_error()
        );
        assert!(max_tip > 10.0, "not a large deflection: {max_tip}");
        // the viscosity dissipates a real share of the work: leaving it out would break the
        // balance by that share
        assert!(res.viscous_dissipated > 0.1 * e.external_work);
        results.push(res.audit.max_relative_error());
    }
    assert!(
        results[0] < 1e-8,
        "energy-consistent balance {:e}",
        results[0]
    );
    assert!(results[1] < 1e-2, "trapezoidal balance {:e}", results[1]);
}

/// Generalized-alpha with the viscosity on, for the cantilever's step response.
fn cantilever_options() -> DynamicOptions {
    DynamicOptions {
        scheme: Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        viscous_tau: 1e-4,
        end_time: 0.05,
        step: 5e-4,
        ..DynamicOptions::default()
    }
}

/// Largest tip deflection (mm), final state, Newton iterations, factorisations and accepted
/// steps of the cantilever's step response under `opts`.
fn cantilever_run(opts: &DynamicOptions) -> (f64, Vec<f64>, usize, usize, usize) {
    let (mut model, mass) = cantilever();
    let (max_tip, res) = step_response(&mut model, &mass, opts);
    assert!(res.failure.is_none(), "{:?}", res.failure);
    (
        max_tip,
        res.u,
        res.newton_iterations,
        res.factorizations,
        res.steps,
    )
}

/// [`cantilever_run`] with `broyden_memory` Broyden steps on the held factorisation: tip,
/// final state, iterations and factorisations.
fn cantilever_response(broyden_memory: usize) -> (f64, Vec<f64>, usize, usize) {
    let (tip, u, iterations, factorizations, _) = cantilever_run(&DynamicOptions {
        broyden_memory,
        ..cantilever_options()
    });
    (tip, u, iterations, factorizations)
}

#[test]
fn broyden_steps_save_newton_iterations_and_keep_the_motion() {
    let (tip0, u0, it0, f0) = cantilever_response(0);
    let (tip8, u8, it8, f8) = cantilever_response(8);
    println!(
        "modified Newton: {it0} iterations, {f0} factorisations; with Broyden: {it8} \
         iterations, {f8} factorisations; tip {tip0:.6} / {tip8:.6} mm"
    );
    let scale = u0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = u0
        .iter()
        .zip(&u8)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "final state apart by {:.2e} of its largest displacement",
        worst / scale
    );
    assert!(tip0 > 10.0, "not a large deflection: {tip0}");
    assert!((tip0 - tip8).abs() <= 1e-6 * tip0, "tip {tip0} vs {tip8}");
    assert!(worst <= 1e-6 * scale, "final states differ by {worst:e}");
    assert!(
        it8 + f8 < it0 + f0,
        "no saving: {it8} + {f8} vs {it0} + {f0}"
    );
}

/// [`cantilever_run`] with adaptive steps (tolerance [`TOLERANCE`]) and the settled test at
/// `settle` of that tolerance: tip, final state, iterations and accepted steps.
fn adaptive_cantilever_response(settle: f64) -> (f64, Vec<f64>, usize, usize) {
    let (tip, u, iterations, _, steps) = cantilever_run(&DynamicOptions {
        adaptive: Some(AdaptiveOptions {
            tolerance: TOLERANCE,
            ..AdaptiveOptions::default()
        }),
        newton_settle: settle,
        ..cantilever_options()
    });
    (tip, u, iterations, steps)
}

/// Local displacement error allowed per step in [`adaptive_cantilever_response`] (mm).
const TOLERANCE: f64 = 1e-3;

#[test]
fn settled_iterations_stop_early_and_keep_the_motion_within_the_step_tolerance() {
    let (tip0, u0, it0, steps0) = adaptive_cantilever_response(0.0);
    let (tip1, u1, it1, steps1) = adaptive_cantilever_response(0.01);
    let worst = u0
        .iter()
        .zip(&u1)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "force test only: {it0} iterations in {steps0} steps; settled at 1 % of the \
         tolerance: {it1} iterations in {steps1} steps; tip {tip0:.6} / {tip1:.6} mm; final \
         states apart by {worst:.2e} mm (tolerance {TOLERANCE:e} mm per step)"
    );
    assert!(tip0 > 10.0, "not a large deflection: {tip0}");
    // the iteration error is 1 % of what each step may err by: over the run's steps the two
    // motions stay within one step's tolerance
    assert!((tip0 - tip1).abs() <= TOLERANCE, "tip {tip0} vs {tip1}");
    assert!(worst <= TOLERANCE, "final states differ by {worst:e} mm");
    assert!(
        (it1 as f64) < 0.8 * it0 as f64,
        "no saving: {it1} against {it0} iterations"
    );
}
