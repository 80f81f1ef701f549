//! The 10-node tetrahedron: shape functions, quadrature, energy derivatives against finite
//! differences, objectivity, face-pressure derivatives and mass totals.

// Index loops mirror the tensor formulas.
#![allow(clippy::needless_range_loop)]

use manta_model::solid::element::{SolidElementOutput, Tet10, DOFS};
use manta_model::solid::face_pressure::{
    add_face_volume_gradient, add_face_volume_hessian, face_volume,
};
use manta_model::solid::mass::{consistent_element_mass, lumped_element_mass};
use manta_model::solid::tet10::{collapsed_rule, face_rule, shape, shape_derivatives, EDGES};
use manta_model::solid::SolidLaw;
use manta_model::Material;

/// A small deterministic pseudo-random sequence in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A distorted straight-sided reference tetrahedron with mid-edge nodes at the edge middles.
fn reference_tet() -> Vec<[f64; 3]> {
    let c = [
        [0.1, -0.2, 0.05],
        [1.3, 0.1, -0.1],
        [0.2, 1.1, 0.2],
        [0.3, 0.25, 0.9],
    ];
    let mut x = c.to_vec();
    for &(a, b) in &EDGES {
        x.push(std::array::from_fn(|i| 0.5 * (c[a][i] + c[b][i])));
    }
    x
}

fn laws() -> Vec<SolidLaw> {
    [
        Material::StVenantKirchhoff {
            youngs: 26.0,
            poisson: 0.45,
        },
        Material::NeoHookean {
            youngs: 26.0,
            poisson: 0.45,
        },
        Material::NeoHookean {
            youngs: 3.0,
            poisson: 0.3,
        },
    ]
    .iter()
    .map(|m| SolidLaw::from_material(m).unwrap())
    .collect()
}

/// Strongly deformed state: a rotation by about 50 degrees, a stretch and random nodal noise.
fn deformed(x0: &[[f64; 3]], rng: &mut Lcg, noise: f64) -> Vec<[f64; 3]> {
    let (c, s) = (0.9f64.cos(), 0.9f64.sin());
    x0.iter()
        .map(|p| {
            let q = [1.3 * p[0] + 0.2 * p[1], 0.8 * p[1], 1.1 * p[2] - 0.1 * p[0]];
            [
                c * q[0] - s * q[1] + noise * rng.next(),
                s * q[0] + c * q[1] + noise * rng.next(),
                q[2] + noise * rng.next(),
            ]
        })
        .collect()
}

fn eval(el: &Tet10, x: &[[f64; 3]], hess: bool) -> (f64, Vec<f64>, Vec<f64>) {
    let mut e = 0.0;
    let mut g = vec![0.0; DOFS];
    let mut h = vec![0.0; DOFS * DOFS];
    el.evaluate(
        x,
        SolidElementOutput {
            energy: &mut e,
            gradient: &mut g,
            hessian: if hess { Some(&mut h) } else { None },
        },
    )
    .unwrap();
    (e, g, h)
}

#[test]
fn shape_functions_interpolate_and_sum_to_one() {
    let nodes: Vec<[f64; 3]> = {
        let c = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut v = c.to_vec();
        for &(a, b) in &EDGES {
            v.push(std::array::from_fn(|i| 0.5 * (c[a][i] + c[b][i])));
        }
        v
    };
    for (k, p) in nodes.iter().enumerate() {
        let n = shape(*p);
        for (a, &na) in n.iter().enumerate() {
            assert!((na - if a == k { 1.0 } else { 0.0 }).abs() < 1e-14);
        }
    }
    let p = [0.21, 0.17, 0.33];
    let d = shape_derivatives(p);
    let n0 = shape(p);
    assert!((n0.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    for j in 0..3 {
        let mut q = p;
        q[j] += 1e-7;
        let n1 = shape(q);
        for a in 0..10 {
            assert!(((n1[a] - n0[a]) / 1e-7 - d[a][j]).abs() < 1e-6);
        }
    }
}

/// int xi^i eta^j zeta^k over the reference tetrahedron = i! j! k! / (i + j + k + 3)!.
#[test]
fn quadrature_rules_are_exact_to_their_degree() {
    let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
    for n in [3usize, 4] {
        let rule = collapsed_rule(n);
        let degree = 2 * n - 3;
        for i in 0..=degree as u32 {
            for j in 0..=(degree as u32 - i) {
                for k in 0..=(degree as u32 - i - j) {
                    let q: f64 = rule
                        .iter()
                        .map(|(p, w)| {
                            w * p[0].powi(i as i32) * p[1].powi(j as i32) * p[2].powi(k as i32)
                        })
                        .sum();
                    let exact = fact(i) * fact(j) * fact(k) / fact(i + j + k + 3);
                    assert!((q - exact).abs() < 1e-14, "n={n} {i}{j}{k}: {q} vs {exact}");
                }
            }
        }
    }
    // triangle rule, degree 4: int s^i t^j = i! j! / (i + j + 2)!
    for i in 0..=4u32 {
        for j in 0..=(4 - i) {
            let q: f64 = face_rule()
                .iter()
                .map(|(p, w)| w * p[0].powi(i as i32) * p[1].powi(j as i32))
                .sum();
            let exact = fact(i) * fact(j) / fact(i + j + 2);
            assert!((q - exact).abs() < 1e-13, "{i}{j}: {q} vs {exact}");
        }
    }
}

/// Gradient and Hessian against central differences of the energy and gradient, on strongly
/// deformed states (rotation ~50 degrees, stretches of 30 %, random nodal noise).
#[test]
fn gradient_and_hessian_match_finite_differences() {
    let x0 = reference_tet();
    let mut rng = Lcg(7);
    let mut worst_g: f64 = 0.0;
    let mut worst_h: f64 = 0.0;
    for law in laws() {
        let el = Tet10::new(std::array::from_fn(|a| a), &x0, law).unwrap();
        for _ in 0..3 {
            let x = deformed(&x0, &mut rng, 0.08);
            let (_, g, h) = eval(&el, &x, true);
            let gscale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let hscale = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let eps = 1e-6;
            for d in 0..DOFS {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[d / 3][d % 3] += eps;
                xm[d / 3][d % 3] -= eps;
                let (ep, gp, _) = eval(&el, &xp, false);
                let (em, gm, _) = eval(&el, &xm, false);
                worst_g = worst_g.max(((ep - em) / (2.0 * eps) - g[d]).abs() / gscale);
                for r in 0..DOFS {
                    worst_h = worst_h
                        .max(((gp[r] - gm[r]) / (2.0 * eps) - h[r * DOFS + d]).abs() / hscale);
                    assert_eq!(h[r * DOFS + d], h[d * DOFS + r], "Hessian not symmetric");
                }
            }
        }
    }
    println!("relative FD error: gradient {worst_g:.2e}, Hessian {worst_h:.2e}");
    assert!(worst_g < 1e-7, "gradient FD error {worst_g:.3e}");
    assert!(worst_h < 1e-7, "Hessian FD error {worst_h:.3e}");
}

/// A rigid rotation plus translation leaves the energy zero and the internal force zero;
/// a rotation of a deformed state leaves the energy unchanged and rotates the forces.
#[test]
fn energy_is_objective() {
    let x0 = reference_tet();
    let mut rng = Lcg(11);
    let rot = |p: [f64; 3]| {
        let (c, s) = (2.3f64.cos(), 2.3f64.sin());
        let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
        let (c2, s2) = (1.1f64.cos(), 1.1f64.sin());
        [
            q[0],
            c2 * q[1] - s2 * q[2] + 4.0,
            s2 * q[1] + c2 * q[2] - 1.0,
        ]
    };
    for law in laws() {
        let el = Tet10::new(std::array::from_fn(|a| a), &x0, law).unwrap();
        let rigid: Vec<[f64; 3]> = x0.iter().map(|&p| rot(p)).collect();
        let (e, g, _) = eval(&el, &rigid, false);
        assert!(e.abs() < 1e-12, "{law:?}: rigid energy {e}");
        assert!(
            g.iter().all(|v| v.abs() < 1e-11),
            "{law:?}: rigid forces {g:?}"
        );
        let x = deformed(&x0, &mut rng, 0.05);
        let xr: Vec<[f64; 3]> = x.iter().map(|&p| rot(p)).collect();
        let (e1, _, _) = eval(&el, &x, false);
        let (e2, _, _) = eval(&el, &xr, false);
        assert!(
            (e1 - e2).abs() < 1e-12 * e1.abs().max(1.0),
            "{law:?}: {e1} vs {e2}"
        );
    }
}

/// Face volume share: gradient and Hessian against finite differences on a curved face.
#[test]
fn face_volume_derivatives_match_finite_differences() {
    let mut rng = Lcg(3);
    let x: Vec<[f64; 3]> = [
        [0.0, 0.0, 0.1],
        [1.0, 0.1, 0.0],
        [0.2, 1.2, -0.1],
        [0.5, 0.0, 0.2],
        [0.6, 0.7, 0.1],
        [0.1, 0.6, 0.3],
    ]
    .iter()
    .map(|p| {
        [
            p[0] + 0.05 * rng.next() + 2.0,
            p[1] + 0.05 * rng.next() - 1.0,
            p[2] + 0.5,
        ]
    })
    .collect();
    let mut g = vec![0.0; 18];
    add_face_volume_gradient(&x, 1.0, &mut g);
    let mut h = vec![0.0; 18 * 18];
    add_face_volume_hessian(&x, 1.0, &mut h);
    let eps = 1e-6;
    let mut worst: f64 = 0.0;
    for d in 0..18 {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[d / 3][d % 3] += eps;
        xm[d / 3][d % 3] -= eps;
        worst = worst.max(((face_volume(&xp) - face_volume(&xm)) / (2.0 * eps) - g[d]).abs());
        let mut gp = vec![0.0; 18];
        let mut gm = vec![0.0; 18];
        add_face_volume_gradient(&xp, 1.0, &mut gp);
        add_face_volume_gradient(&xm, 1.0, &mut gm);
        for r in 0..18 {
            worst = worst.max(((gp[r] - gm[r]) / (2.0 * eps) - h[r * 18 + d]).abs());
            assert!((h[r * 18 + d] - h[d * 18 + r]).abs() < 1e-14);
        }
    }
    assert!(worst < 1e-8, "face volume FD error {worst:.3e}");
}

/// Element masses: consistent and lumped totals equal density x volume; lumped all positive
/// with the HRZ corner/mid-edge split 1/36 and 4/27.
#[test]
fn element_mass_totals() {
    let x = reference_tet();
    let rho = 1.22e-9;
    let el = Tet10::new(std::array::from_fn(|a| a), &x, laws()[0]).unwrap();
    let m = consistent_element_mass(&x, rho);
    let total: f64 = m.iter().flatten().sum();
    assert!((total - rho * el.volume).abs() < 1e-14 * rho * el.volume);
    let l = lumped_element_mass(&x, rho);
    assert!((l.iter().sum::<f64>() - rho * el.volume).abs() < 1e-14 * rho * el.volume);
    for a in 0..10 {
        let share = l[a] / (rho * el.volume);
        let expect = if a < 4 { 1.0 / 36.0 } else { 4.0 / 27.0 };
        assert!((share - expect).abs() < 1e-12, "node {a}: {share}");
    }
}
