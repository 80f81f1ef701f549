//! Energy minimisation: reaches minima, never saddles, where plain Newton stops at the nearest
//! equilibrium whatever its stability.

mod common;

use common::{Dense, Toy};
use manta_solvers::{
    minimize_energy, newton_solve, MinimizeOptions, MinimizeReport, NewtonOptions, ProblemError,
};

/// `Π = (x² - 1)² / 4 + y² / 2 + ε x y² `: minima near `x = ±1`, a saddle at the origin
/// (negative curvature in `x`), coupled so the path is not one-dimensional.
struct DoubleWell {
    eps: f64,
    /// Constant added to the potential (no physical effect).
    offset: f64,
}

impl Toy for DoubleWell {
    fn n(&self) -> usize {
        2
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (x, y) = (u[0], u[1]);
        let e = (x * x - 1.0).powi(2) / 4.0 + y * y / 2.0 + self.eps * x * y * y + self.offset;
        let r = vec![
            x * (x * x - 1.0) + self.eps * y * y,
            y + 2.0 * self.eps * x * y,
        ];
        Ok((r, vec![0.0; 2], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        let (x, y) = (u[0], u[1]);
        vec![
            vec![3.0 * x * x - 1.0, 2.0 * self.eps * y],
            vec![2.0 * self.eps * y, 1.0 + 2.0 * self.eps * x],
        ]
    }
}

#[test]
fn newton_lands_on_the_saddle_minimisation_on_the_minimum() {
    let start = [0.05, 0.3];
    let mut p = Dense::new(DoubleWell {
        eps: 0.2,
        offset: 0.0,
    });
    let mut u = start.to_vec();
    let mut lambda = 0.0;
    newton_solve(&mut p, &mut u, &mut lambda, None, &NewtonOptions::default()).unwrap();
    assert!(u[0].abs() < 1e-8 && u[1].abs() < 1e-8, "Newton: {u:?}");

    let mut u = start.to_vec();
    let report = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
    assert!(
        (u[0] - 1.0).abs() < 1e-8 && u[1].abs() < 1e-8,
        "minimum: {u:?}"
    );
    assert!(report.energy.abs() < 1e-14 && report.max_relative_shift > 0.0);
    println!("minimisation: {report:?}");
}

#[test]
fn starting_at_the_saddle_it_leaves_along_the_unstable_mode() {
    // The residual test holds at the saddle; only the negative-curvature search moves on.
    for offset in [0.0, 1.0, 1e3] {
        let mut p = Dense::new(DoubleWell { eps: 0.2, offset });
        let mut u = vec![0.0, 0.0];
        let report = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
        assert!(
            (u[0].abs() - 1.0).abs() < 1e-8 && u[1].abs() < 1e-8,
            "offset {offset}: {u:?}"
        );
        assert!(
            (report.energy - offset).abs() < 1e-12 * offset.max(1.0),
            "{report:?}"
        );
        assert!(report.negative_curvature_steps >= 1, "{report:?}");
    }
    // Without the search the saddle is reported, not accepted.
    let mut p = Dense::new(DoubleWell {
        eps: 0.2,
        offset: 0.0,
    });
    let mut u = vec![0.0, 0.0];
    let opts = MinimizeOptions {
        negative_curvature: false,
        ..MinimizeOptions::default()
    };
    let err = minimize_energy(&mut p, &mut u, 0.0, &opts).unwrap_err();
    assert!(err.to_string().contains("not a minimum"), "{err}");
}

/// Orthonormal modes of R³: `(1,1,1)/√3`, `(1,-1,0)/√2`, `(1,1,-2)/√6`.
const MODES: [[f64; 3]; 3] = [
    [
        0.577_350_269_189_625_8,
        0.577_350_269_189_625_8,
        0.577_350_269_189_625_8,
    ],
    [
        std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
        0.0,
    ],
    [
        0.408_248_290_463_863,
        0.408_248_290_463_863,
        -0.816_496_580_927_726,
    ],
];

/// `Π = ε (a⁴/4 - a²/2) + κ b²/2 + c²/2` in modal coordinates `a = m_i·u`, `b = m_j·u`,
/// `c = m_k·u` (`MODES`, `(i, j, k)` = `order`): a saddle at the origin with the negative
/// curvature `-ε`, a soft stable mode `κ` and a stiff one. Every diagonal entry of `K` is
/// about 1/3, so the smallest tried shift, `μ0 = 1e-4` relative to them, dwarfs a tiny `ε`:
/// a shifted step multiplies `a` by only `1 + ε/(μ0/3 - ε)`. The unstable mode of a dome is
/// spread over many stiff DOFs in the same way. With `low_rank_term` the stiff mode has a
/// further stiffness 1/2 given as a low-rank tangent term, as a cavity's is.
struct ModalQuartic {
    eps: f64,
    soft: f64,
    order: [usize; 3],
    low_rank_term: bool,
}

impl ModalQuartic {
    fn modal(&self, u: &[f64]) -> [f64; 3] {
        self.order
            .map(|m| (0..3).map(|i| MODES[m][i] * u[i]).sum::<f64>())
    }
    fn state(&self, abc: [f64; 3]) -> Vec<f64> {
        (0..3)
            .map(|i| (0..3).map(|k| abc[k] * MODES[self.order[k]][i]).sum())
            .collect()
    }
}

impl Toy for ModalQuartic {
    fn n(&self) -> usize {
        3
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let [a, b, c] = self.modal(u);
        let stiff = if self.low_rank_term { 1.5 } else { 1.0 };
        let e = self.eps * (a.powi(4) / 4.0 - a * a / 2.0)
            + self.soft * b * b / 2.0
            + stiff * c * c / 2.0;
        let r = self.state([self.eps * (a.powi(3) - a), self.soft * b, stiff * c]);
        Ok((r, vec![0.0; 3], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        let [a, _, _] = self.modal(u);
        let curvatures = [self.eps * (3.0 * a * a - 1.0), self.soft, 1.0];
        (0..3)
            .map(|i| {
                (0..3)
                    .map(|j| {
                        (0..3)
                            .map(|k| {
                                let m = MODES[self.order[k]];
                                curvatures[k] * m[i] * m[j]
                            })
                            .sum()
                    })
                    .collect()
            })
            .collect()
    }
    fn low_rank(&self, _u: &[f64], _lambda: f64) -> Vec<(f64, Vec<f64>)> {
        if self.low_rank_term {
            vec![(0.5, MODES[self.order[2]].to_vec())]
        } else {
            Vec::new()
        }
    }
}

/// Minimises `toy` from the modal start `abc` with the search on and off; returns the final
/// modal coordinates and reports.
fn on_and_off(
    toy: ModalQuartic,
    abc: [f64; 3],
) -> ([f64; 3], MinimizeReport, Result<MinimizeReport, String>) {
    let start = toy.state(abc);
    let mut p = Dense::new(toy);
    let mut u = start.clone();
    let on = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
    let end = p.toy.modal(&u);
    let mut u_off = start;
    let opts = MinimizeOptions {
        negative_curvature: false,
        ..MinimizeOptions::default()
    };
    let off = minimize_energy(&mut p, &mut u_off, 0.0, &opts).map_err(|e| e.to_string());
    (end, on, off)
}

#[test]
fn a_shallow_saddle_is_left_in_a_few_iterations_not_crawled_from() {
    // From a = 0.04 the shifted steps alone grow a by about 1 % per iteration and do not reach
    // the well at a = 1 within the default budget of 200 iterations.
    for low_rank_term in [false, true] {
        let toy = ModalQuartic {
            eps: 5e-7,
            soft: 1.0,
            order: [0, 1, 2],
            low_rank_term,
        };
        let ([a, b, c], on, off) = on_and_off(toy, [0.04, 0.3, 0.5]);
        println!("shallow saddle (low rank {low_rank_term}): {on:?}; off: {off:?}");
        // The residual test leaves the soft mode a loose (its stiffness is 2ε at the well).
        assert!(
            (a - 1.0).abs() < 1e-2 && b.abs() < 1e-8 && c.abs() < 1e-8,
            "{a} {b} {c}"
        );
        assert!(on.energy < -0.25 * 5e-7 * (1.0 - 1e-4), "{on:?}");
        assert!(
            on.iterations <= 6 && on.negative_curvature_steps >= 1,
            "{on:?}"
        );
        assert!(off.is_err(), "the plain iteration converged: {off:?}");
    }
}

#[test]
fn a_saddle_orthogonal_to_simple_seeds_and_a_cluster_of_soft_modes_are_left() {
    // Unstable mode along (1,-1,0) (orthogonal to a constant seed), at the saddle itself.
    let toy = ModalQuartic {
        eps: 0.2,
        soft: 1.0,
        order: [1, 0, 2],
        low_rank_term: false,
    };
    let ([a, b, c], on, off) = on_and_off(toy, [0.0, 0.0, 0.0]);
    assert!(
        (a.abs() - 1.0).abs() < 1e-8 && b.abs() < 1e-8 && c.abs() < 1e-8,
        "{on:?}"
    );
    assert!(off.is_err_and(|e| e.contains("not a minimum")));
    // A soft stable mode as soft as the unstable one is negative, carrying more residual.
    let toy = ModalQuartic {
        eps: 1e-6,
        soft: 1e-6,
        order: [0, 1, 2],
        low_rank_term: false,
    };
    // The shift's coupling of the modes (D is not a multiple of the identity) carries the
    // first shifted step across the saddle, so either well is right.
    let ([a, _, _], on, off) = on_and_off(toy, [0.01, 0.2, 0.5]);
    println!("cluster: {on:?}; off: {off:?}");
    assert!((a.abs() - 1.0).abs() < 1e-2, "{a}: {on:?}");
    let off = off.unwrap();
    assert!(4 * on.iterations <= off.iterations, "{on:?}\n{off:?}");
}

#[test]
fn positive_definite_iterations_are_unchanged_by_the_search() {
    // From x = 2.5 the tangent stays positive definite all the way to the well at x = 1.
    let run = |negative_curvature: bool| {
        let mut p = Dense::new(DoubleWell {
            eps: 0.0,
            offset: 0.0,
        });
        let mut u = vec![2.5, 1.5];
        let opts = MinimizeOptions {
            negative_curvature,
            ..MinimizeOptions::default()
        };
        let report = minimize_energy(&mut p, &mut u, 0.0, &opts).unwrap();
        (u, report, p.residual_calls)
    };
    let (u_on, on, calls_on) = run(true);
    let (u_off, off, calls_off) = run(false);
    assert_eq!(u_on, u_off);
    assert_eq!(
        (on.iterations, on.factorizations),
        (off.iterations, off.factorizations)
    );
    assert_eq!((calls_on, on.negative_curvature_steps), (calls_off, 0));
}

#[test]
fn from_far_away_it_descends_to_the_nearest_well() {
    let mut p = Dense::new(DoubleWell {
        eps: 0.0,
        offset: 0.0,
    });
    for (x0, target) in [(-3.0, -1.0), (2.5, 1.0), (-0.2, -1.0)] {
        let mut u = vec![x0, 1.5];
        minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
        assert!(
            (u[0] - target).abs() < 1e-8 && u[1].abs() < 1e-8,
            "{x0}: {u:?}"
        );
    }
}

/// Two stiff springs pulling against each other, `Π = k/2 (x - 0.1)² + 3k/2 (x - 1.3)²`
/// (`k = 1e10`): at the minimum `x = 1` their forces of `9e9` cancel, and no double near it
/// gives a computed residual below `1.9e-6` (their round-off), above `rtol · force_scale =
/// 1e-8`. The minimisation ends there, at the minimum, instead of spending its budget (before
/// the round-off test it ran out of its 200 iterations).
struct OpposedSprings;

impl Toy for OpposedSprings {
    fn n(&self) -> usize {
        1
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let (k, x) = (1e10, u[0]);
        let e = 0.5 * k * (x - 0.1).powi(2) + 1.5 * k * (x - 1.3).powi(2);
        Ok((vec![k * (x - 0.1) + 3.0 * k * (x - 1.3)], vec![0.0], e))
    }
    fn hessian(&self, _u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        vec![vec![4e10]]
    }
}

#[test]
fn a_minimum_at_the_round_off_floor_of_its_residual_is_reached() {
    let mut p = Dense::new(OpposedSprings);
    let mut u = vec![0.0];
    let rep = minimize_energy(&mut p, &mut u, 0.0, &MinimizeOptions::default()).unwrap();
    println!(
        "x = {:.17}, residual {:.3e}, {} iterations",
        u[0], rep.residual_norm, rep.iterations
    );
    assert!((u[0] - 1.0).abs() < 1e-12, "{}", u[0]);
    assert!(rep.iterations <= 5, "{} iterations", rep.iterations);
}

/// A chain of unit springs from a wall, each node on a hardening (quartic) spring to ground,
/// the free end pulled by `f`: `Π = Σ ½ (xᵢ − xᵢ₋₁)² + ¼ c Σ xᵢ⁴ − f xₙ₋₁` (`x₋₁ = 0`), convex
/// with one minimum, whose tangent changes a lot on the way to it from rest.
struct HardeningChain {
    n: usize,
    c: f64,
    f: f64,
}

impl Toy for HardeningChain {
    fn n(&self) -> usize {
        self.n
    }
    fn eval(&self, u: &[f64], _lambda: f64) -> Result<(Vec<f64>, Vec<f64>, f64), ProblemError> {
        let mut r = vec![0.0; self.n];
        let mut e = 0.0;
        for i in 0..self.n {
            let left = if i == 0 { 0.0 } else { u[i - 1] };
            let d = u[i] - left;
            e += 0.5 * d * d + 0.25 * self.c * u[i].powi(4);
            r[i] += d + self.c * u[i].powi(3);
            if i > 0 {
                r[i - 1] -= d;
            }
        }
        e -= self.f * u[self.n - 1];
        r[self.n - 1] -= self.f;
        Ok((r, vec![0.0; self.n], e))
    }
    fn hessian(&self, u: &[f64], _lambda: f64) -> Vec<Vec<f64>> {
        let mut h = vec![vec![0.0; self.n]; self.n];
        for i in 0..self.n {
            h[i][i] += 1.0 + 3.0 * self.c * u[i] * u[i];
            if i > 0 {
                h[i - 1][i - 1] += 1.0;
                h[i][i - 1] -= 1.0;
                h[i - 1][i] -= 1.0;
            }
        }
        h
    }
}

#[test]
fn limited_memory_corrections_of_a_held_tangent_save_factorisations() {
    let run = |memory: usize| {
        let mut p = Dense::new(HardeningChain {
            n: 30,
            c: 0.2,
            f: 30.0,
        });
        let mut u = vec![0.0; 30];
        let opts = MinimizeOptions {
            memory,
            ..MinimizeOptions::default()
        };
        let report = minimize_energy(&mut p, &mut u, 0.0, &opts).unwrap();
        (u, report)
    };
    let (u_plain, plain) = run(0);
    let (u_lbfgs, lbfgs) = run(8);
    println!("plain {plain:?}\nl-bfgs {lbfgs:?}");
    let gap = u_plain
        .iter()
        .zip(&u_lbfgs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-7, "the minima differ by {gap}");
    assert!(
        lbfgs.factorizations < plain.factorizations,
        "l-bfgs {} vs plain {} factorisations",
        lbfgs.factorizations,
        plain.factorizations
    );
}
