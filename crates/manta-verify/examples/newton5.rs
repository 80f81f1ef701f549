use manta_model::{EdgeCondition, Load, Material, ShellModel, ShellSpec};
use manta_solvers::{newton_solve, NewtonOptions, Problem};
fn main() {
    let h: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let mesh = manta_verify::meshes::rectangle(10.0, 1.0, |_| h).unwrap();
    let mut spec = ShellSpec::new(
        mesh,
        0.1,
        Material::StVenantKirchhoff {
            youngs: 1.2e6,
            poisson: 0.0,
        },
    );
    spec.fix_nodes_where(|p| p[0].abs() < 1e-9, &[0, 1, 2]);
    spec.edges_where(|p| p[0].abs() < 1e-9, EdgeCondition::Clamped);
    let tip = spec.mesh.nodes_where(|p| (p[0] - 10.0).abs() < 1e-9);
    for &n in &tip {
        spec.loads.push(Load::NodalForce {
            node: n,
            force: [0.0, 0.0, 4.0 / tip.len() as f64],
            scaled: true,
        });
    }
    let mut model = ShellModel::new(spec).unwrap();
    println!("force scale {}", model.force_scale());
    manual(&mut model, 0.05);
    let mut u = vec![0.0; model.num_dofs()];
    let mut lambda = 0.05;
    let mut opts = NewtonOptions::default();
    opts.max_iter = 12;
    if std::env::args().nth(2).is_some() {
        opts.line_search.enabled = false;
    }
    match newton_solve(&mut model, &mut u, &mut lambda, None, &opts) {
        Ok(r) => println!("ok {} its: {:?}", r.iterations, r.residual_history),
        Err(e) => println!("err {e}"),
    }
}
#[allow(dead_code)]
fn manual(model: &mut ShellModel, lambda: f64) {
    let n = model.num_dofs();
    let mut u = vec![0.0; n];
    let pat = model.pattern();
    let mut solver = manta_linalg::LdltSolver::new(&pat).unwrap();
    solver.set_parallel(false);
    let mut vals = vec![0.0; pat.nnz()];
    for it in 0..10 {
        let (mut r, mut q) = (vec![0.0; n], vec![0.0; n]);
        let e = model.residual(&u, lambda, &mut r, &mut q).unwrap();
        let rn = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        model
            .tangent(&u, lambda, &mut vals, &mut Vec::new())
            .unwrap();
        let inertia = solver.factorize(&vals).unwrap();
        let mut du: Vec<f64> = r.iter().map(|x| -x).collect();
        solver.solve_in_place(&mut du).unwrap();
        // check linear solve residual
        let m = manta_linalg::SymmetricMatrix {
            pattern: pat.clone(),
            values: vals.clone(),
        };
        let mut kx = vec![0.0; n];
        m.mul_vec(&du, &mut kx);
        let lin = kx
            .iter()
            .zip(&r)
            .map(|(a, b)| (a + b).powi(2))
            .sum::<f64>()
            .sqrt();
        println!("it {it}: |r| {rn:.3e} energy {e:?} inertia {inertia:?} lin-solve residual {lin:.2e} |du| {:.3e}", du.iter().map(|x| x*x).sum::<f64>().sqrt());
        for (a, b) in u.iter_mut().zip(&du) {
            *a += b;
        }
    }
}
