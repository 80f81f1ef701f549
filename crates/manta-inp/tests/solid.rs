//! C3D10 decks: a cantilever block deck against the solid model built directly (same numbers),
//! face pressures P1..P4 on the right faces, and the errors for an inverted tetrahedron and for
//! rotational DOFs on solid nodes.

use std::collections::HashMap;

use manta_inp::{parse_str, run::run_deck};
use manta_model::solid::{tet10::orientation, SolidModel, SolidSpec};
use manta_model::{Load, Material};
use manta_solvers::{linear_response, trace_path, PathControl, PathOptions, StepDecision};

const E: f64 = 1000.0;
const NU: f64 = 0.3;

/// Block `[0, l] x [0, w] x [-h, 0]` split into `n` boxes per direction, each into 6 Kuhn
/// tetrahedra (positively oriented), with mid-edge nodes: (nodes, tets).
fn block(l: f64, w: f64, h: f64, n: [usize; 3]) -> (Vec<[f64; 3]>, Vec<[usize; 10]>) {
    let id = |i: usize, j: usize, k: usize| i + (n[0] + 1) * (j + (n[1] + 1) * k);
    let mut nodes = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                nodes.push([
                    l * i as f64 / n[0] as f64,
                    w * j as f64 / n[1] as f64,
                    -h + h * k as f64 / n[2] as f64,
                ]);
            }
        }
    }
    let mut mid: HashMap<[usize; 2], usize> = HashMap::new();
    let mut tets = Vec::new();
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                for p in perms {
                    let mut c = [i, j, k];
                    let mut corners = vec![id(c[0], c[1], c[2])];
                    for axis in p {
                        c[axis] += 1;
                        corners.push(id(c[0], c[1], c[2]));
                    }
                    let x: Vec<[f64; 3]> = corners.iter().map(|&a| nodes[a]).collect();
                    if orientation(&x) < 0.0 {
                        corners.swap(2, 3);
                    }
                    let mut t = [0usize; 10];
                    t[..4].copy_from_slice(&corners);
                    for (m, (a, b)) in [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
                        .into_iter()
                        .enumerate()
                    {
                        let (a, b) = (corners[a], corners[b]);
                        t[4 + m] = *mid.entry([a.min(b), a.max(b)]).or_insert_with(|| {
                            let (p, q) = (nodes[a], nodes[b]);
                            nodes.push(std::array::from_fn(|c| 0.5 * (p[c] + q[c])));
                            nodes.len() - 1
                        });
                    }
                    tets.push(t);
                }
            }
        }
    }
    (nodes, tets)
}

fn ids(list: &[usize]) -> String {
    list.chunks(16)
        .map(|c| {
            c.iter()
                .map(|i| (i + 1).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Deck text of the block: NALL, EALL, ROOT (x = 0), TIP (x = l), material and section; the
/// caller adds boundaries and steps.
fn deck_text(nodes: &[[f64; 3]], tets: &[[usize; 10]], l: f64) -> String {
    let mut s = String::from("*HEADING\nC3D10 block\n*NODE, NSET=NALL\n");
    for (k, p) in nodes.iter().enumerate() {
        s.push_str(&format!("{}, {:?}, {:?}, {:?}\n", k + 1, p[0], p[1], p[2]));
    }
    s.push_str("*ELEMENT, TYPE=C3D10, ELSET=EALL\n");
    for (k, t) in tets.iter().enumerate() {
        s.push_str(&format!("{}, {}\n", k + 1, ids(t)));
    }
    let root: Vec<usize> = (0..nodes.len()).filter(|&k| nodes[k][0] == 0.0).collect();
    let tip: Vec<usize> = (0..nodes.len())
        .filter(|&k| (nodes[k][0] - l).abs() < 1e-12)
        .collect();
    s.push_str(&format!(
        "*NSET, NSET=ROOT\n{}\n*NSET, NSET=TIP\n{}\n",
        ids(&root),
        ids(&tip)
    ));
    s.push_str(&format!(
        "*MATERIAL, NAME=M\n*ELASTIC\n{E:?}, {NU:?}\n*DENSITY\n1e-9\n*SOLID SECTION, ELSET=EALL, MATERIAL=M\n"
    ));
    s
}

fn material() -> Material {
    Material::StVenantKirchhoff {
        youngs: E,
        poisson: NU,
    }
}

/// NLGEOM cantilever under a tip shear, 4 DIRECT increments: the deck's tip displacements and
/// root reactions equal those of the solid model built directly (same increments), and the
/// small-load linear tip deflection is within 3 % of Timoshenko beam theory.
#[test]
fn cantilever_deck_matches_direct_solid_model() {
    let (l, w, h) = (10.0, 1.0, 1.0);
    let (nodes, tets) = block(l, w, h, [8, 1, 2]);
    let tip: Vec<usize> = (0..nodes.len())
        .filter(|&k| (nodes[k][0] - l).abs() < 1e-12)
        .collect();
    let total = -0.05; // N: tip deflection about h / 5
    let per_node = total / tip.len() as f64;
    let mut text = deck_text(&nodes, &tets, l);
    text.push_str(&format!(
        "*BOUNDARY\nROOT, PINNED\n*STEP, NLGEOM, INC=20\n*STATIC, DIRECT\n0.25, 1.\n*CLOAD\nTIP, 3, {per_node:?}\n*NODE PRINT, NSET=TIP\nU\n*NODE PRINT, NSET=ROOT, TOTALS=YES\nRF\n*END STEP\n"
    ));
    let deck = parse_str(&text, "cantilever.inp").unwrap();
    let res = run_deck(&deck).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    assert_eq!(res.steps[0].increments, 4);
    assert!(!res.triangles.is_empty(), "boundary surface for VTU");

    let mut spec = SolidSpec::new(nodes.clone(), tets.clone(), material());
    spec.density = 1e-9;
    spec.fix_nodes_where(|p| p[0] == 0.0, &[0, 1, 2]);
    for &k in &tip {
        spec.loads.push(Load::NodalForce {
            node: k,
            force: [0.0, 0.0, per_node],
            scaled: true,
        });
    }
    let mut model = SolidModel::new(spec).unwrap();
    let n = 3 * nodes.len();
    let opts = PathOptions {
        lambda_max: 1.0,
        adaptive: false,
        locate_critical: false,
        probe_limit_points: false,
        check_jumps: false,
        ..PathOptions::default()
    };
    let mut native = Vec::new();
    trace_path(
        &mut model,
        &vec![0.0; n],
        0.0,
        PathControl::Load { step: 0.25 },
        &opts,
        &mut |p| {
            native.push((p.lambda, p.u.clone()));
            StepDecision::Continue
        },
    );
    assert_eq!(native.len(), 5);
    let mut worst: f64 = 0.0;
    for (inc, (lambda, u)) in native.iter().enumerate().skip(1) {
        let r = model.full_residual(u, *lambda).unwrap();
        let root_rf: f64 = (0..nodes.len())
            .filter(|&k| nodes[k][0] == 0.0)
            .map(|k| r[3 * k + 2])
            .sum();
        let deck_rf: f64 = res
            .rows
            .iter()
            .filter(|row| row.increment == inc && row.set == "ROOT")
            .map(|row| row.rf.unwrap()[2])
            .sum();
        // the supports carry the applied load
        assert!((root_rf + lambda * total).abs() < 1e-6, "{root_rf}");
        assert!((root_rf - deck_rf).abs() <= 1e-9, "{root_rf} vs {deck_rf}");
        for row in res
            .rows
            .iter()
            .filter(|row| row.increment == inc && row.set == "TIP")
        {
            let k = (row.node - 1) as usize;
            let d = row.u.unwrap();
            for c in 0..3 {
                worst = worst.max((d[c] - u[3 * k + c]).abs());
            }
        }
    }
    println!("largest tip displacement difference deck vs direct: {worst:.3e} mm");
    assert!(worst <= 1e-9, "{worst}");

    // linear check against Timoshenko: w = P L^3 / 3EI + P L / (kappa G A)
    let u_lin = linear_response(&mut model, 1.0).unwrap();
    let w_tip: f64 = tip.iter().map(|&k| u_lin[3 * k + 2]).sum::<f64>() / tip.len() as f64;
    let inertia = w * h.powi(3) / 12.0;
    let g = E / (2.0 * (1.0 + NU));
    let kappa = 10.0 * (1.0 + NU) / (12.0 + 11.0 * NU);
    let beam = total * l.powi(3) / (3.0 * E * inertia) + total * l / (kappa * g * w * h);
    let nonlinear_tip: f64 = res.last_per_set()["TIP"]
        .u
        .iter()
        .map(|r| r[3])
        .sum::<f64>()
        / tip.len() as f64;
    println!(
        "tip deflection: linear {w_tip:.6} mm, Timoshenko {beam:.6} mm ({:+.3} %), NLGEOM {nonlinear_tip:.6} mm",
        100.0 * (w_tip - beam) / beam.abs()
    );
    assert!((w_tip - beam).abs() < 0.03 * beam.abs());
    assert!((nonlinear_tip - w_tip).abs() < 0.02 * w_tip.abs());
}

/// `*DLOAD Pn` on every boundary face (labelled S1..S4 by each element's local face) of a block
/// on rollers (XSYMM x = 0, YSYMM y = 0, ZSYMM z = -h): uniform hydrostatic compression,
/// `u_i = eps (x_i - x0_i)` with `eps = -p (1 - 2 nu) / E`, which C3D10 represents exactly.
/// Without NLGEOM (consistent reference-face loads) to round-off, with NLGEOM (follower
/// pressure on the closed face set) to the order of `eps`.
#[test]
fn face_pressure_labels_give_hydrostatic_compression() {
    let (l, w, h) = (3.0, 2.0, 1.0);
    let (nodes, tets) = block(l, w, h, [3, 2, 1]);
    let faces = manta_model::solid::boundary_faces(&tets);
    assert_eq!(faces.len(), 2 * 2 * (3 * 2 + 3 + 2));
    let p = 0.01;
    let eps = -p * (1.0 - 2.0 * NU) / E;
    for nlgeom in [false, true] {
        let mut text = deck_text(&nodes, &tets, l);
        let plane = |name: &str, c: usize, v: f64| {
            let list: Vec<usize> = (0..nodes.len())
                .filter(|&k| (nodes[k][c] - v).abs() < 1e-12)
                .collect();
            format!("*NSET, NSET={name}\n{}\n", ids(&list))
        };
        text.push_str(&plane("X0", 0, 0.0));
        text.push_str(&plane("Y0", 1, 0.0));
        text.push_str(&plane("Z0", 2, -h));
        text.push_str(&format!(
            "*BOUNDARY\nX0, XSYMM\nY0, YSYMM\nZ0, ZSYMM\n*STEP, NLGEOM={}\n*STATIC\n0.5, 1.\n*DLOAD\n",
            if nlgeom { "YES" } else { "NO" }
        ));
        for &(e, f) in &faces {
            text.push_str(&format!("{}, P{}, {p:?}\n", e + 1, f + 1));
        }
        text.push_str("*NODE PRINT, NSET=NALL\nU\n*END STEP\n");
        let deck = parse_str(&text, "pressure.inp").unwrap();
        let res = run_deck(&deck).unwrap();
        assert!(res.completed(), "{:?}", res.steps);
        let mut worst: f64 = 0.0;
        for r in &res.last_per_set()["NALL"].u {
            let x = nodes[r[0] as usize - 1];
            let exact = [eps * x[0], eps * x[1], eps * (x[2] + h)];
            for c in 0..3 {
                worst = worst.max((r[1 + c] - exact[c]).abs());
            }
        }
        let scale = eps.abs() * l;
        println!(
            "hydrostatic block, NLGEOM={nlgeom}: max |u - u_exact| = {worst:.3e} mm ({:.3e} of eps L)",
            worst / scale
        );
        let tol = if nlgeom { 1e-4 } else { 1e-9 };
        assert!(worst <= tol * scale, "{worst}");
    }
}

#[test]
fn inverted_tet_and_rotations_on_solid_nodes_are_errors() {
    let (nodes, mut tets) = block(2.0, 1.0, 1.0, [2, 1, 1]);
    let good = deck_text(&nodes, &tets, 2.0);
    let step = "*STEP\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -0.1\n*END STEP\n";

    // ENCASTRE and explicit DOFs 4-6 on solid nodes
    for support in ["ROOT, ENCASTRE", "ROOT, 1, 6", "3, 4, 4"] {
        let text = format!("{good}*BOUNDARY\nROOT, 1, 3\n{support}\n{step}");
        let err = run_deck(&parse_str(&text, "rot.inp").unwrap())
            .err()
            .expect("rotations on solid nodes must be refused")
            .to_string();
        assert!(
            err.contains("rotations 4-6 do not exist") && err.contains("rot.inp:"),
            "{err}"
        );
    }
    // a pressure without face label on a solid
    let text = format!(
        "{good}*BOUNDARY\nROOT, 1, 3\n*STEP\n*STATIC\n1., 1.\n*DLOAD\n1, P, 0.1\n*END STEP\n"
    );
    let err = run_deck(&parse_str(&text, "p.inp").unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("P1..P4"), "{err}");
    // and the good deck runs
    let text = format!("{good}*BOUNDARY\nROOT, 1, 3\n{step}");
    assert!(run_deck(&parse_str(&text, "ok.inp").unwrap())
        .unwrap()
        .completed());

    // element 5 with two corners (and their mid-edge nodes) swapped: negative orientation
    let t = &mut tets[4];
    t.swap(1, 2);
    // edges 1-2, 2-3, 3-1 become 1-3, 3-2, 2-1; 1-4, 2-4, 3-4 become 1-4, 3-4, 2-4
    let (m12, m23, m31, m24, m34) = (t[4], t[5], t[6], t[8], t[9]);
    t[4] = m31;
    t[5] = m23;
    t[6] = m12;
    t[8] = m34;
    t[9] = m24;
    let text = format!(
        "{}*BOUNDARY\nROOT, 1, 3\n{step}",
        deck_text(&nodes, &tets, 2.0)
    );
    let err = run_deck(&parse_str(&text, "bad.inp").unwrap())
        .err()
        .unwrap()
        .to_string();
    let line = 3 + nodes.len() + 5 + 1; // heading 2 lines, *NODE, nodes, *ELEMENT, 4 elements
    assert!(
        err.contains("element 5 has corner orientation") && err.contains(&format!(":{line}")),
        "{err}"
    );
}

/// `*DLOAD GRAV` on a solid: the supports carry the weight `rho g V`, in two NLGEOM steps
/// (gravity, then doubled) the second starting from the first.
#[test]
fn gravity_on_solid_is_carried_by_the_supports() {
    let (l, w, h) = (2.0, 1.0, 1.0);
    let (nodes, tets) = block(l, w, h, [2, 1, 1]);
    // 1000 g: with 1 g the weight (2e-5 N) is below the Newton tolerance's reach (the
    // residual round-off of the internal forces is ~1e-12 N)
    let g = 9.81e6;
    let mut text = deck_text(&nodes, &tets, l);
    text.push_str(&format!(
        "*BOUNDARY\nROOT, 1, 3\n*STEP, NLGEOM\n*STATIC\n0.5, 1.\n*DLOAD\nEALL, GRAV, {g:?}, 0., 0., -1.\n*NODE PRINT, NSET=ROOT, TOTALS=YES\nRF\n*END STEP\n*STEP, NLGEOM\n*STATIC\n0.5, 1.\n*DLOAD\nEALL, GRAV, {:?}, 0., 0., -1.\n*NODE PRINT, NSET=ROOT, TOTALS=YES\nRF\n*END STEP\n",
        2.0 * g
    ));
    let res = run_deck(&parse_str(&text, "grav.inp").unwrap()).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    let weight = 1e-9 * g * l * w * h;
    for (step, factor) in [(1, 1.0), (2, 2.0)] {
        let rf: f64 = res
            .rows
            .iter()
            .filter(|r| r.step == step && r.increment == 2 && r.set == "ROOT")
            .map(|r| r.rf.unwrap()[2])
            .sum();
        println!(
            "step {step}: root RF_z {rf:.6e} N, weight {:.6e} N",
            factor * weight
        );
        assert!((rf - factor * weight).abs() < 1e-9 * weight, "{rf}");
    }
}

/// `*FREQUENCY` on the C3D10 cantilever: the two lowest (bending, degenerate on the square
/// section) frequencies against Timoshenko beam theory within 3 %.
#[test]
fn cantilever_frequencies_match_beam_theory() {
    let (l, w, h) = (10.0, 1.0, 1.0);
    let (nodes, tets) = block(l, w, h, [8, 1, 1]);
    let mut text = deck_text(&nodes, &tets, l);
    text.push_str("*BOUNDARY\nROOT, 1, 3\n*STEP\n*FREQUENCY\n2\n*END STEP\n");
    let res = run_deck(&parse_str(&text, "modes.inp").unwrap()).unwrap();
    let f = res.steps[0].frequencies_hz.clone().unwrap();
    // Euler-Bernoulli f1 = (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)); shear and rotary
    // inertia lower it by about 0.6 % at L/h = 10 (Timoshenko, first order)
    let (rho, area, inertia) = (1e-9, w * h, w * h.powi(3) / 12.0);
    let euler = 1.8751f64.powi(2) / (2.0 * std::f64::consts::PI)
        * (E * inertia / (rho * area * l.powi(4))).sqrt();
    let g = E / (2.0 * (1.0 + NU));
    let kappa = 10.0 * (1.0 + NU) / (12.0 + 11.0 * NU);
    // first-order Timoshenko correction: f / f_EB = 1 - (beta^2 / 2)(r/L)^2 (1 + E / (kappa G))
    let r2 = inertia / area;
    let timoshenko =
        euler * (1.0 - 0.5 * 1.8751f64.powi(2) * r2 / (l * l) * (1.0 + E / (kappa * g)));
    println!(
        "cantilever: {f:?} Hz, Euler-Bernoulli {euler:.2} Hz, Timoshenko {timoshenko:.2} Hz ({:+.2} %)",
        100.0 * (f[0] - timoshenko) / timoshenko
    );
    assert!(
        (f[1] - f[0]).abs() < 0.01 * f[0],
        "square section: a degenerate pair"
    );
    assert!((f[0] - timoshenko).abs() < 0.03 * timoshenko);
}

/// Mean `u3` of the TIP set at every printed increment of step `step`: `(t, w)`.
fn tip_history(res: &manta_inp::run::RunResult, step: usize) -> Vec<(f64, f64)> {
    let mut by_inc: std::collections::BTreeMap<usize, (f64, f64, usize)> = Default::default();
    for r in res.rows.iter().filter(|r| r.step == step && r.set == "TIP") {
        let e = by_inc.entry(r.increment).or_insert((r.time, 0.0, 0));
        e.1 += r.u.unwrap()[2];
        e.2 += 1;
    }
    by_inc
        .values()
        .map(|&(t, s, n)| (t, s / n as f64))
        .collect()
}

/// Times where `w - level` changes sign from below to above (linear interpolation).
fn upward_crossings(h: &[(f64, f64)], level: f64) -> Vec<f64> {
    h.windows(2)
        .filter(|w| w[0].1 < level && w[1].1 >= level)
        .map(|w| w[0].0 + (level - w[0].1) / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect()
}

/// `*DYNAMIC` on the C3D10 cantilever under a tip load applied at once (CalculiX's default in
/// a dynamic step): the tip oscillates about the static deflection with the period of the
/// deck's `*FREQUENCY` step and an amplitude close to the static deflection (a step load on a
/// single dominant mode doubles the deflection), and with ALPHA = 0 (no numerical
/// dissipation) the energy audit closes.
#[test]
fn cantilever_step_load_vibrates_with_the_first_period() {
    let (l, w, h) = (10.0, 1.0, 1.0);
    let (nodes, tets) = block(l, w, h, [8, 1, 1]);
    let tip_nodes = (0..nodes.len())
        .filter(|&k| (nodes[k][0] - l).abs() < 1e-12)
        .count();
    let per_node = -0.01 / tip_nodes as f64;
    let base = deck_text(&nodes, &tets, l) + "*BOUNDARY\nROOT, 1, 3\n";
    let freq = run_deck(
        &parse_str(
            &(base.clone() + "*STEP\n*FREQUENCY\n1\n*END STEP\n"),
            "f.inp",
        )
        .unwrap(),
    )
    .unwrap();
    let f1 = freq.steps[0].frequencies_hz.as_ref().unwrap()[0];
    let stat = run_deck(&parse_str(&(base.clone() + &format!("*STEP, NLGEOM\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, {per_node:?}\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n")), "s.inp").unwrap()).unwrap();
    let u_static = tip_history(&stat, 1).last().unwrap().1;
    let period = 1.0 / f1;
    let text = base
        + &format!(
            "*STEP, NLGEOM, INC=2000\n*DYNAMIC, ALPHA={}\n{:?}, {:?}\n*CLOAD\nTIP, 3, {per_node:?}\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n",
            "0.",
            period / 50.0,
            3.0 * period
        );
    let res = run_deck(&parse_str(&text, "dyn.inp").unwrap()).unwrap();
    let s = &res.steps[0];
    assert!(s.completed, "{s:?}");
    let hist = tip_history(&res, 1);
    // the deflection grows away from 0: crossings of the static level upward are 1 period apart
    let ups = upward_crossings(
        &hist.iter().map(|&(t, w)| (t, -w)).collect::<Vec<_>>(),
        -u_static,
    );
    let measured = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let peak = hist.iter().map(|p| -p.1).fold(0.0f64, f64::max);
    let energy = s.energy_balance_error.unwrap();
    println!(
        "C3D10 cantilever step load: f1 {f1:.3} Hz, period {:.5e} s, measured {measured:.5e} s ({:+.3} %), peak/static {:.4}, energy balance {energy:.2e}, {} increments, {}",
        period,
        100.0 * (measured - period) / period,
        peak / -u_static,
        s.increments,
        s.integration.as_deref().unwrap()
    );
    assert!(ups.len() >= 3, "{ups:?}");
    assert!((measured - period).abs() < 0.01 * period);
    assert!((peak / -u_static - 2.0).abs() < 0.1, "{peak} vs {u_static}");
    assert!(energy < 1e-3, "{energy}");
}

/// `*DSLOAD` on an element-face `*SURFACE` (element sets per face label S1..S4, and one face
/// named by its element number) gives exactly the result of the equivalent `*DLOAD Pn` deck
/// (follower pressure, NLGEOM).
#[test]
fn dsload_on_face_surface_equals_dload() {
    let (l, w, h) = (3.0, 2.0, 1.0);
    let (nodes, tets) = block(l, w, h, [3, 2, 1]);
    let faces = manta_model::solid::boundary_faces(&tets);
    let p = 0.01;
    let mut base = deck_text(&nodes, &tets, l);
    let plane = |name: &str, c: usize, v: f64| {
        let list: Vec<usize> = (0..nodes.len())
            .filter(|&k| (nodes[k][c] - v).abs() < 1e-12)
            .collect();
        format!("*NSET, NSET={name}\n{}\n", ids(&list))
    };
    base.push_str(&plane("X0", 0, 0.0));
    base.push_str(&plane("Y0", 1, 0.0));
    base.push_str(&plane("Z0", 2, -h));
    let mut dload = base.clone();
    let mut dsload = base;
    let (first, rest) = faces.split_first().unwrap();
    for f in 0..4 {
        let list: Vec<usize> = rest.iter().filter(|x| x.1 == f).map(|x| x.0).collect();
        if !list.is_empty() {
            dsload.push_str(&format!("*ELSET, ELSET=F{}\n{}\n", f + 1, ids(&list)));
        }
    }
    dsload.push_str(&format!(
        "*SURFACE, NAME=OUTER, TYPE=ELEMENT\n{}, S{}\n",
        first.0 + 1,
        first.1 + 1
    ));
    for f in 0..4 {
        if rest.iter().any(|x| x.1 == f) {
            dsload.push_str(&format!("F{0}, S{0}\n", f + 1));
        }
    }
    let head = "*BOUNDARY\nX0, XSYMM\nY0, YSYMM\nZ0, ZSYMM\n*STEP, NLGEOM\n*STATIC\n0.5, 1.\n";
    let tail = "*NODE PRINT, NSET=NALL\nU\n*END STEP\n";
    dload.push_str(head);
    dload.push_str("*DLOAD\n");
    for &(e, f) in &faces {
        dload.push_str(&format!("{}, P{}, {p:?}\n", e + 1, f + 1));
    }
    dload.push_str(tail);
    dsload.push_str(head);
    dsload.push_str(&format!("*DSLOAD\nOUTER, P, {p:?}\n{tail}"));
    let a = run_deck(&parse_str(&dload, "dload.inp").unwrap()).unwrap();
    let b = run_deck(&parse_str(&dsload, "dsload.inp").unwrap()).unwrap();
    assert!(a.completed() && b.completed());
    let (ua, ub) = (&a.last_per_set()["NALL"].u, &b.last_per_set()["NALL"].u);
    let diff = ua
        .iter()
        .zip(ub)
        .flat_map(|(x, y)| (1..4).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0f64, f64::max);
    let size = ua.iter().map(|x| x[1].abs()).fold(0.0f64, f64::max);
    println!("*DSLOAD vs *DLOAD on C3D10 faces: max |du| {diff:.3e} mm of {size:.3e} mm");
    assert!(size > 0.0 && diff <= 1e-12 * size, "{diff}");
    // a surface that is not defined, and a label the surface does not take
    let e = parse_str(&dsload.replace("OUTER, P,", "INNER, P,"), "x.inp")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("*DSLOAD") && e.contains("INNER"), "{e}");
    let e = parse_str(&dsload.replace("F1, S1\n", "F1, S7\n"), "x.inp")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("*SURFACE") && e.contains("S7"), "{e}");
}
