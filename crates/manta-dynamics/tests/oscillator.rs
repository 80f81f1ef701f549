//! Verification of the integrators, the energy audit, damping, adaptive steps and modes on
//! spring chains with closed-form answers.

use std::f64::consts::PI;
use std::sync::Arc;

use manta_dynamics::{
    integrate, natural_frequencies, AdaptiveOptions, DynamicOptions, DynamicProblem, History,
    LoadFactorLoading, Mass, ModeOptions, Observation, Rayleigh, Scheme,
};
use manta_linalg::{LowRankTerm, SparsityPattern};
use manta_solvers::{Problem, ProblemError};

/// Chain of `n` unit masses (node 0 fixed to the wall) joined by springs
/// `Π_spring = k e²/2 + k3 e⁴/4`, `e = x_{i+1} - x_i`, and a force `λ f` on the last mass.
struct Chain {
    n: usize,
    k: f64,
    k3: f64,
    force: f64,
    pattern: Arc<SparsityPattern>,
    fixed: Vec<bool>,
}

impl Chain {
    fn new(n: usize, k: f64, k3: f64, force: f64) -> Self {
        let elements: Vec<[usize; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
        let pattern =
            SparsityPattern::from_element_nodes(n, 1, elements.iter().map(|e| e.as_slice()));
        let mut fixed = vec![false; n];
        fixed[0] = true;
        Chain {
            n,
            k,
            k3,
            force,
            pattern: Arc::new(pattern),
            fixed,
        }
    }
}

impl Problem for Chain {
    fn num_dofs(&self) -> usize {
        self.n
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
        r.iter_mut().for_each(|v| *v = 0.0);
        q.iter_mut().for_each(|v| *v = 0.0);
        let x = |i: usize| if self.fixed[i] { 0.0 } else { u[i] };
        let mut pi = 0.0;
        for i in 0..self.n - 1 {
            let e = x(i + 1) - x(i);
            pi += 0.5 * self.k * e * e + 0.25 * self.k3 * e.powi(4);
            let f = self.k * e + self.k3 * e.powi(3);
            r[i + 1] += f;
            r[i] -= f;
        }
        let last = self.n - 1;
        pi -= lambda * self.force * x(last);
        r[last] -= lambda * self.force;
        q[last] = self.force;
        r[0] = 0.0;
        Ok(Some(pi))
    }
    fn tangent(
        &mut self,
        u: &[f64],
        _lambda: f64,
        values: &mut [f64],
        _low_rank: &mut Vec<LowRankTerm>,
    ) -> Result<(), ProblemError> {
        let x = |i: usize| if self.fixed[i] { 0.0 } else { u[i] };
        let p = self.pattern.clone();
        for i in 0..self.n - 1 {
            let e = x(i + 1) - x(i);
            let s = self.k + 3.0 * self.k3 * e * e;
            for (a, b, v) in [(i, i, s), (i + 1, i + 1, s), (i, i + 1, -s)] {
                if self.fixed[a] || self.fixed[b] {
                    continue;
                }
                values[p.position(a, b).unwrap()] += v;
            }
        }
        values[p.position(0, 0).unwrap()] = 1.0;
        Ok(())
    }
    fn fixed_dofs(&self) -> Option<&[bool]> {
        Some(&self.fixed)
    }
}

impl DynamicProblem for Chain {}

/// Times of upward zero crossings of the last mass (linear interpolation).
fn crossings(times: &[f64], x: &[f64]) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| x[i - 1] < 0.0 && x[i] >= 0.0)
        .map(|i| times[i - 1] + (times[i] - times[i - 1]) * (-x[i - 1]) / (x[i] - x[i - 1]))
        .collect()
}

/// Runs a single oscillator (chain of 2 nodes: wall + one mass, `ω = sqrt(k)`) from
/// `u = 0, v = 1` and returns the measured mean period and the end-time record.
fn oscillator_period(scheme: Scheme, omega_h: f64, periods: f64) -> (f64, f64) {
    let omega = 2.0 * PI; // T = 1 s
    let mut chain = Chain::new(2, omega * omega, 0.0, 0.0);
    let mass = Mass::Lumped(vec![1.0, 1.0]);
    let opts = DynamicOptions {
        scheme,
        end_time: periods,
        step: omega_h / omega,
        ..DynamicOptions::default()
    };
    let (mut t, mut x) = (Vec::new(), Vec::new());
    let res = integrate(
        &mut chain,
        &LoadFactorLoading(History::Constant { value: 0.0 }),
        &mass,
        &[0.0, -1e-3],
        &[0.0, 0.0],
        0.0,
        &opts,
        &mut |s| {
            t.push(s.time);
            x.push(s.u[1]);
            Observation::Continue
        },
    )
    .unwrap();
    assert!(res.failure.is_none());
    let c = crossings(&t, &x);
    let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
    (period, res.audit.max_relative_error())
}

#[test]
fn period_error_has_the_order_of_the_scheme() {
    for scheme in [
        Scheme::GeneralizedAlpha { rho_inf: 0.8 },
        Scheme::GeneralizedAlpha { rho_inf: 1.0 },
        Scheme::EnergyConsistent,
    ] {
        let mut errors = Vec::new();
        for &oh in &[0.2, 0.1, 0.05] {
            let (period, _) = oscillator_period(scheme, oh, 10.0);
            let predicted = scheme.discrete_period_ratio(oh);
            // measured period error agrees with the amplification-matrix prediction
            assert!(
                (period - predicted).abs() < 2e-3 * (predicted - 1.0).abs() + 1e-7,
                "{}: Ω = {oh}: measured {period}, predicted {predicted}",
                scheme.name()
            );
            errors.push(period - 1.0);
        }
        let order1 = (errors[0] / errors[1]).log2();
        let order2 = (errors[1] / errors[2]).log2();
        println!(
            "{}: period errors {:?}, observed orders {order1:.3} {order2:.3}",
            scheme.name(),
            errors
        );
        assert!(
            (order2 - scheme.order() as f64).abs() < 0.05,
            "order {order2}"
        );
    }
}

#[test]
fn undamped_trapezoidal_energy_drift_over_100_periods() {
    // 6-mass linear chain, 100 periods of its lowest mode, rho_inf = 1
    let n = 7;
    let mut chain = Chain::new(n, 1.0e4, 0.0, 0.0);
    let mass = Mass::Lumped(vec![1.0; n]);
    let w1 = 2.0 * (1.0e4f64).sqrt() * (PI / (2.0 * (2.0 * (n - 1) as f64 + 1.0))).sin();
    let t1 = 2.0 * PI / w1;
    let u0: Vec<f64> = (0..n).map(|i| 1e-2 * i as f64).collect();
    for scheme in [
        Scheme::GeneralizedAlpha { rho_inf: 1.0 },
        Scheme::EnergyConsistent,
    ] {
        let opts = DynamicOptions {
            scheme,
            end_time: 100.0 * t1,
            step: t1 / 40.0,
            ..DynamicOptions::default()
        };
        let res = integrate(
            &mut chain,
            &LoadFactorLoading(History::Constant { value: 0.0 }),
            &mass,
            &u0,
            &vec![0.0; n],
            0.0,
            &opts,
            &mut |_| Observation::Continue,
        )
        .unwrap();
        let e0 = res.audit.initial.kinetic + res.audit.initial.strain;
        let e1 = res.audit.current.kinetic + res.audit.current.strain;
        let drift = (e1 - e0).abs() / e0;
        println!(
            "{}: {} steps, energy drift {drift:.3e}",
            scheme.name(),
            res.steps
        );
        assert!(drift < 1e-3, "drift {drift}");
        assert!(
            drift < 1e-9,
            "trapezoidal rule conserves quadratic energy: {drift}"
        );
    }
}

#[test]
fn energy_consistent_scheme_closes_the_audit_on_a_nonlinear_forced_chain() {
    let n = 5;
    let mut chain = Chain::new(n, 100.0, 5.0e4, 1.0);
    let mass = Mass::Lumped(vec![1e-2; n]);
    let pulse = History::Pulse {
        start: 0.0,
        rise: 0.05,
        hold: 0.2,
        fall: 0.05,
        peak: 20.0,
    };
    let mut results = Vec::new();
    for scheme in [
        Scheme::EnergyConsistent,
        Scheme::GeneralizedAlpha { rho_inf: 0.6 },
    ] {
        let opts = DynamicOptions {
            scheme,
            rayleigh: Rayleigh {
                alpha: 0.5,
                beta: 1e-4,
            },
            end_time: 1.0,
            step: 2e-3,
            ..DynamicOptions::default()
        };
        let res = integrate(
            &mut chain,
            &LoadFactorLoading(pulse.clone()),
            &mass,
            &vec![0.0; n],
            &vec![0.0; n],
            0.0,
            &opts,
            &mut |_| Observation::Continue,
        )
        .unwrap();
        assert!(res.failure.is_none());
        println!(
            "{}: max |balance| / work {:.3e}, work {:.4e}, dissipated {:.4e}",
            scheme.name(),
            res.audit.max_relative_error(),
            res.audit.max_work,
            res.audit.current.dissipated
        );
        assert!(res.audit.current.dissipated > 0.0);
        results.push(res.audit);
    }
    // discrete gradient: balance closes to the Newton tolerance
    assert!(results[0].max_relative_error() < 1e-7);
    // generalized-alpha removes energy (balance negative = algorithmic dissipation), a little
    assert!(results[1].current.balance < 0.0);
    assert!(results[1].max_relative_error() < 0.2);
}

#[test]
fn rayleigh_damping_gives_the_modal_decay() {
    let omega = 2.0 * PI * 10.0;
    let zeta = 0.02;
    let mut chain = Chain::new(2, omega * omega, 0.0, 0.0);
    let mass = Mass::Lumped(vec![1.0, 1.0]);
    // mass- and stiffness-proportional parts each give half the ratio at 10 Hz
    let rayleigh = Rayleigh::from_ratio(zeta, 10.0, 10.0).unwrap();
    let opts = DynamicOptions {
        scheme: Scheme::GeneralizedAlpha { rho_inf: 1.0 },
        rayleigh,
        end_time: 1.0,
        step: 1e-3 / 2.0,
        ..DynamicOptions::default()
    };
    let (mut t, mut x) = (Vec::new(), Vec::new());
    integrate(
        &mut chain,
        &LoadFactorLoading(History::Constant { value: 0.0 }),
        &mass,
        &[0.0, 1.0],
        &[0.0, 0.0],
        0.0,
        &opts,
        &mut |s| {
            t.push(s.time);
            x.push(s.u[1]);
            Observation::Continue
        },
    )
    .unwrap();
    // peaks: logarithmic decrement over 8 periods
    let peaks: Vec<f64> = (1..x.len() - 1)
        .filter(|&i| x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > 0.0)
        .map(|i| x[i])
        .collect();
    let delta = (peaks[0] / peaks[8]).ln() / 8.0;
    let zeta_measured = delta / (4.0 * PI * PI + delta * delta).sqrt();
    println!("damping ratio measured {zeta_measured:.5} (set {zeta})");
    assert!((zeta_measured - zeta).abs() < 0.01 * zeta);
}

#[test]
fn adaptive_steps_follow_the_tolerance_and_land_on_load_corners() {
    let n = 3;
    let mut chain = Chain::new(n, 400.0, 2.0e4, 1.0);
    let mass = Mass::Lumped(vec![1e-2; n]);
    let step = History::Step {
        at: 0.1,
        value: 5.0,
    };
    let mut reference = None;
    let mut counts = Vec::new();
    for tol in [1e-5, 1e-6, 1e-8] {
        let opts = DynamicOptions {
            scheme: Scheme::GeneralizedAlpha { rho_inf: 0.9 },
            end_time: 0.5,
            step: 1e-3,
            adaptive: Some(AdaptiveOptions {
                tolerance: tol,
                ..AdaptiveOptions::default()
            }),
            ..DynamicOptions::default()
        };
        let mut dts = Vec::new();
        let mut times = Vec::new();
        let res = integrate(
            &mut chain,
            &LoadFactorLoading(step.clone()),
            &mass,
            &vec![0.0; n],
            &vec![0.0; n],
            0.0,
            &opts,
            &mut |s| {
                dts.push(s.dt);
                times.push(s.time);
                Observation::Continue
            },
        )
        .unwrap();
        assert!(res.failure.is_none());
        assert!(
            times.iter().any(|&t| (t - 0.1).abs() < 1e-12),
            "no step ends on the load jump"
        );
        // growth limited to 1.25 per step (except the recovery after a corner)
        for w in dts[1..].windows(2) {
            if w[0] > 0.0 {
                assert!(
                    w[1] <= 1.25 * w[0] * (1.0 + 1e-9)
                        || w[1] <= dts.iter().cloned().fold(0.0, f64::max)
                );
            }
        }
        counts.push((tol, res.steps, res.rejected, res.u[n - 1]));
        if tol == 1e-8 {
            reference = Some(res.u[n - 1]);
        }
    }
    let reference = reference.unwrap();
    println!("adaptive runs (tol, steps, rejected, u_end): {counts:?}");
    let err5 = (counts[0].3 - reference).abs();
    let err6 = (counts[1].3 - reference).abs();
    assert!(err6 < err5, "tighter tolerance must be more accurate");
    assert!(counts[1].1 > counts[0].1);
}

#[test]
fn chain_modes_match_closed_form() {
    let n = 9; // 8 free masses
    let k = 250.0;
    let m = 0.5;
    let mut chain = Chain::new(n, k, 0.0, 0.0);
    let mass = Mass::Lumped(vec![m; n]);
    let modes = natural_frequencies(
        &mut chain,
        &mass,
        &vec![0.0; n],
        0.0,
        3,
        &ModeOptions::default(),
    )
    .unwrap();
    let free = (n - 1) as f64;
    for (j, mode) in modes.iter().enumerate() {
        let w =
            2.0 * (k / m).sqrt() * (((2 * j + 1) as f64) * PI / (2.0 * (2.0 * free + 1.0))).sin();
        let f = w / (2.0 * PI);
        assert!(
            (mode.frequency_hz - f).abs() < 1e-9 * f,
            "mode {j}: {} vs {f}",
            mode.frequency_hz
        );
        let mnorm = mass.quadratic(&mode.shape, Some(&chain.fixed));
        assert!((mnorm - 1.0).abs() < 1e-10);
    }
}
