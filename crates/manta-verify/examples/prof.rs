use manta_solvers::Problem;
use std::time::Instant;
fn main() {
    let h: f64 = std::env::args()
        .nth(1)
        .unwrap_or("16".into())
        .parse()
        .unwrap();
    let mesh = manta_verify::meshes::rectangle(254.0, 254.0, |_| h).unwrap();
    let mesh = mesh.map(|p| {
        let phi = p[0] / 2540.0;
        [2540.0 * phi.sin(), p[1], 2540.0 * phi.cos()]
    });
    let mut spec = manta_model::ShellSpec::new(
        mesh,
        6.35,
        manta_model::Material::StVenantKirchhoff {
            youngs: 3102.75,
            poisson: 0.3,
        },
    );
    spec.fix_nodes_where(|p| p[0] > 253.0, &[0, 1, 2]);
    let t = Instant::now();
    let mut model = manta_model::ShellModel::new(spec).unwrap();
    println!(
        "build {:.3} ms, nodes {}, max element nodes {}",
        t.elapsed().as_secs_f64() * 1e3,
        model.num_nodes(),
        model.stencil_stats.max_element_nodes
    );
    let n = model.num_dofs();
    let u = vec![0.01; n];
    let (mut r, mut q) = (vec![0.0; n], vec![0.0; n]);
    let pat = model.pattern();
    let mut vals = vec![0.0; pat.nnz()];
    let mut lr = Vec::new();
    let t = Instant::now();
    for _ in 0..20 {
        model.residual(&u, 0.5, &mut r, &mut q).unwrap();
    }
    println!("residual {:.3} ms", t.elapsed().as_secs_f64() * 1e3 / 20.0);
    let t = Instant::now();
    for _ in 0..20 {
        model.tangent(&u, 0.5, &mut vals, &mut lr).unwrap();
    }
    println!(
        "tangent {:.3} ms (nnz {})",
        t.elapsed().as_secs_f64() * 1e3 / 20.0,
        pat.nnz()
    );
    let mut s = manta_linalg::LdltSolver::new(&pat).unwrap();
    for par in [true, false] {
        s.set_parallel(par);
        let t = Instant::now();
        for _ in 0..20 {
            s.factorize(&vals).unwrap();
        }
        println!(
            "factorize parallel={par} {:.3} ms supernodal {}",
            t.elapsed().as_secs_f64() * 1e3 / 20.0,
            s.is_supernodal()
        );
    }
}
