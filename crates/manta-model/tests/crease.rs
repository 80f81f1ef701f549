//! Folds between smooth regions: derivatives against finite differences, invariance under rigid
//! motion, and a rigidly folded cantilever (an L-frame) against beam theory.

use manta_mesh::{rectangle_structured, DiagonalPattern, TriMesh};
use manta_model::{EdgeCondition, Load, Material, ShellModel, ShellSpec};
use manta_solvers::{newton_solve, NewtonOptions, Problem};

/// The strip `[-l1, l2] x [0, w]` folded along `x = 0` by `angle` (radians): `x <= 0` stays in
/// the plane `z = 0`, `x > 0` rises at `angle` above it. Regions 0 (flat leg) and 1.
fn folded_strip(
    l1: f64,
    l2: f64,
    w: f64,
    nx1: usize,
    nx2: usize,
    ny: usize,
    angle: f64,
) -> (TriMesh, Vec<usize>) {
    let dx1 = l1 / nx1 as f64;
    let dx2 = l2 / nx2 as f64;
    let mut flat = rectangle_structured(
        0.0,
        0.0,
        (nx1 + nx2) as f64,
        w,
        nx1 + nx2,
        ny,
        DiagonalPattern::Alternating,
    )
    .unwrap();
    for p in &mut flat.nodes {
        // column index -> physical arc coordinate along the strip
        let i = p[0];
        let s = if i <= nx1 as f64 {
            (i - nx1 as f64) * dx1
        } else {
            (i - nx1 as f64) * dx2
        };
        let (x, z) = if s <= 0.0 {
            (s, 0.0)
        } else {
            (s * angle.cos(), s * angle.sin())
        };
        p[0] = x;
        p[2] = z;
    }
    let region = flat
        .triangles
        .iter()
        .map(|t| {
            let cx: f64 = t.iter().map(|&n| flat.nodes[n][0]).sum::<f64>() / 3.0;
            let cz: f64 = t.iter().map(|&n| flat.nodes[n][2]).sum::<f64>() / 3.0;
            usize::from(cx > 1e-12 || cz > 1e-12)
        })
        .collect();
    (flat, region)
}

fn pseudo_random(k: usize) -> f64 {
    let x = ((k as f64 + 1.0) * 12.9898).sin() * 43758.5453;
    x - x.floor() - 0.5
}

fn model(mesh: TriMesh, region: Option<Vec<usize>>, poisson: f64) -> ShellModel {
    let mut spec = ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1000.0,
            poisson,
        },
    );
    spec.regions = region;
    let xmin = spec
        .mesh
        .nodes
        .iter()
        .map(|p| p[0])
        .fold(f64::INFINITY, f64::min);
    spec.fix_nodes_where(move |p| p[0] < xmin + 1e-9, &[0, 1, 2]);
    spec.edges_where(move |p| p[0] < xmin + 1e-9, EdgeCondition::Clamped);
    ShellModel::new(spec).unwrap()
}

#[test]
fn folded_model_residual_and_tangent_match_finite_differences() {
    let (mesh, region) = folded_strip(2.0, 2.0, 1.0, 4, 4, 3, 1.1);
    let mut m = model(mesh, Some(region), 0.3);
    assert!(m.stencil_stats.crease_edges == 3, "{:?}", m.stencil_stats);
    assert_eq!(m.stencil_stats.crease_fallbacks, 0);
    let n = m.num_dofs();
    let fixed: Vec<bool> = m.fixed_dofs().unwrap().to_vec();
    // a strongly deformed state: folds, stretches and twists everywhere
    let u: Vec<f64> = (0..n)
        .map(|k| {
            if fixed[k] {
                0.0
            } else {
                0.3 * pseudo_random(k)
            }
        })
        .collect();
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    let e0 = m.residual(&u, 0.0, &mut r, &mut q).unwrap().unwrap();
    // the potential alone (no forces) is the residual's, folds included
    let alone = m.potential(&u, 0.0).unwrap();
    println!("potential {e0:.15e} with the residual, {alone:.15e} alone");
    assert!((alone - e0).abs() <= 1e-12 * e0.abs(), "{alone} vs {e0}");
    let h = 1e-6;
    let mut worst_g: f64 = 0.0;
    let gnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    for k in (0..n).filter(|&k| !fixed[k]) {
        let mut up = u.clone();
        up[k] += h;
        let mut um = u.clone();
        um[k] -= h;
        let ep = m
            .residual(&up, 0.0, &mut vec![0.0; n], &mut vec![0.0; n])
            .unwrap()
            .unwrap();
        let em = m
            .residual(&um, 0.0, &mut vec![0.0; n], &mut vec![0.0; n])
            .unwrap()
            .unwrap();
        worst_g = worst_g.max(((ep - em) / (2.0 * h) - r[k]).abs() / gnorm);
    }
    assert!(e0.is_finite());
    assert!(worst_g < 1e-7, "gradient rel. error {worst_g:e}");
    // tangent columns against central differences of the residual
    let pattern = m.pattern();
    let mut values = vec![0.0; pattern.nnz()];
    let mut low = Vec::new();
    m.tangent(&u, 0.0, &mut values, &mut low).unwrap();
    let k_dense = manta_linalg::SymmetricMatrix {
        pattern: pattern.clone(),
        values,
    }
    .to_dense();
    let mut worst_h: f64 = 0.0;
    let mut kmax: f64 = 0.0;
    for k in (0..n).filter(|&k| !fixed[k]) {
        let mut up = u.clone();
        up[k] += h;
        let mut um = u.clone();
        um[k] -= h;
        let mut rp = vec![0.0; n];
        let mut rm = vec![0.0; n];
        m.residual(&up, 0.0, &mut rp, &mut vec![0.0; n]).unwrap();
        m.residual(&um, 0.0, &mut rm, &mut vec![0.0; n]).unwrap();
        for i in (0..n).filter(|&i| !fixed[i]) {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            worst_h = worst_h.max((fd - k_dense[i * n + k]).abs());
            kmax = kmax.max(k_dense[i * n + k].abs());
        }
    }
    assert!(
        worst_h / kmax < 1e-6,
        "tangent rel. error {:e}",
        worst_h / kmax
    );
    println!(
        "folded strip FD: gradient {worst_g:.2e}, tangent {:.2e}",
        worst_h / kmax
    );
}

#[test]
fn fold_energy_is_invariant_under_rigid_motion_and_zero_at_reference() {
    let (mesh, region) = folded_strip(2.0, 2.0, 1.0, 4, 4, 3, 0.7);
    let x0 = mesh.nodes.clone();
    let mut spec = ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1000.0,
            poisson: 0.3,
        },
    );
    spec.regions = Some(region);
    let m = ShellModel::new(spec).unwrap();
    let n = m.num_dofs();
    let (em, eb) = m.strain_energy(&vec![0.0; n], 0.0).unwrap();
    assert!(em.abs() < 1e-20 && eb.abs() < 1e-20, "{em} {eb}");
    let u: Vec<f64> = (0..n).map(|k| 0.2 * pseudo_random(k)).collect();
    let (em1, eb1) = m.strain_energy(&u, 0.0).unwrap();
    // rotate the deformed configuration by a large rotation and translate it
    let (a, b) = (0.9_f64, -1.3_f64);
    let rot = |p: [f64; 3]| {
        let (ca, sa, cb, sb) = (a.cos(), a.sin(), b.cos(), b.sin());
        let p1 = [ca * p[0] - sa * p[1], sa * p[0] + ca * p[1], p[2]];
        [
            cb * p1[0] + sb * p1[2] + 3.0,
            p1[1] - 2.0,
            -sb * p1[0] + cb * p1[2] + 0.5,
        ]
    };
    let mut v = vec![0.0; n];
    for (i, p) in x0.iter().enumerate() {
        let x = [p[0] + u[3 * i], p[1] + u[3 * i + 1], p[2] + u[3 * i + 2]];
        let y = rot(x);
        for c in 0..3 {
            v[3 * i + c] = y[c] - p[c];
        }
    }
    let (em2, eb2) = m.strain_energy(&v, 0.0).unwrap();
    let total = em1 + eb1;
    assert!(
        ((em2 + eb2) - total).abs() < 1e-12 * total,
        "{total} {}",
        em2 + eb2
    );
}

/// Tip displacement of a folded cantilever frame (rigid corner, leg 2 rising at `angle` from
/// the direction of leg 1), clamped at the end of leg 1, tip force `F` at the free end of leg 2,
/// perpendicular to leg 2 in the bending plane. Unit-load method (bending only):
/// `delta = F / EI [L2^3 / 3 + L2^2 L1 + L2 L1^2 cos(angle) + L1^3 cos^2(angle) / 3]`.
fn frame_tip(region: bool, nx: usize, angle: f64) -> Result<(f64, f64), String> {
    let (l1, l2, w, t, e) = (10.0, 10.0, 2.0, 0.1, 1000.0);
    let (mesh, reg) = folded_strip(l1, l2, w, nx, nx, 4, angle);
    let mut spec = ShellSpec::new(
        mesh,
        t,
        Material::StVenantKirchhoff {
            youngs: e,
            poisson: 0.0,
        },
    );
    if region {
        spec.regions = Some(reg);
    }
    spec.fix_nodes_where(|p| p[0] < -l1 + 1e-9, &[0, 1, 2]);
    spec.edges_where(move |p| p[0] < -l1 + 1e-9, EdgeCondition::Clamped);
    let tz = l2 * angle.sin();
    let tip: Vec<usize> = spec.mesh.nodes_where(|p| p[2] > tz - 1e-9);
    let ei = e * w * t.powi(3) / 12.0;
    let f_total = 1e-4 * ei / (l2 * l2); // small: linear regime
    let dir = [angle.sin(), 0.0, -angle.cos()];
    for &n in &tip {
        let f = f_total / tip.len() as f64;
        spec.loads.push(Load::NodalForce {
            node: n,
            force: dir.map(|d| f * d),
            scaled: true,
        });
    }
    let mut m = ShellModel::new(spec).map_err(|e| e.to_string())?;
    let mut u = vec![0.0; m.num_dofs()];
    let mut lambda = 1.0;
    newton_solve(&mut m, &mut u, &mut lambda, None, &NewtonOptions::default())
        .map_err(|e| e.to_string())?;
    let delta = tip
        .iter()
        .map(|&n| (0..3).map(|c| u[3 * n + c] * dir[c]).sum::<f64>())
        .sum::<f64>()
        / tip.len() as f64;
    let c = angle.cos();
    let exact = f_total / ei
        * (l2.powi(3) / 3.0 + l2 * l2 * l1 + l2 * l1 * l1 * c + l1.powi(3) * c * c / 3.0);
    Ok((delta, exact))
}

#[test]
fn rigid_fold_frames_match_beam_theory_and_the_smooth_fit_does_not() {
    for angle_deg in [90.0_f64, 60.0] {
        let angle = angle_deg.to_radians();
        let mut last = (0.0, 0.0);
        for nx in [10, 20, 40] {
            let (d, exact) = frame_tip(true, nx, angle).unwrap();
            let err = (d - exact) / exact;
            let smooth = match frame_tip(false, nx, angle) {
                Ok((ds, _)) => format!("{:+.3e}", (ds - exact) / exact),
                Err(e) => format!("fails ({})", &e[..e.len().min(60)]),
            };
            println!(
                "fold {angle_deg} deg, nx = {nx}: fold rel. error {err:+.3e}, smooth fit {smooth}"
            );
            last = (err, exact);
        }
        assert!(last.0.abs() < 2e-3, "fold {angle_deg}: {}", last.0);
    }
    // a 60-degree fold through the smooth fit is an elastic hinge: clearly too soft
    let (ds, exact) = frame_tip(false, 20, 60f64.to_radians()).unwrap();
    let (df, _) = frame_tip(true, 20, 60f64.to_radians()).unwrap();
    assert!(
        (ds - exact) / exact > 10.0 * ((df - exact) / exact).abs(),
        "{ds} {df} {exact}"
    );
}

#[test]
fn folds_detected_by_feature_angle_match_the_designed_regions() {
    let (mesh, region) = folded_strip(2.0, 2.0, 1.0, 4, 4, 3, 0.7);
    let mut spec = ShellSpec::new(
        mesh.clone(),
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1000.0,
            poisson: 0.3,
        },
    );
    assert_eq!(spec.detect_folds(20.0), 2);
    assert_eq!(spec.regions.as_ref().unwrap(), &region);
    // a 0.7 rad (40 degree) fold is smooth for a 50 degree feature angle
    assert_eq!(spec.detect_folds(50.0), 1);
    let flat = folded_strip(2.0, 2.0, 1.0, 4, 4, 3, 0.0).0;
    let mut spec = ShellSpec::new(
        flat,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1000.0,
            poisson: 0.3,
        },
    );
    assert_eq!(spec.detect_folds(1.0), 1);
}
