//! Mesh study of the initial indentation stiffness of the dome cell, shell against solid
//! (equilibrium at a 1 um indentation, Newton from the linear response). Not a regression test: run with
//! `cargo test --release -p manta-studies --test solid_initial_stiffness -- --ignored --nocapture`.

use manta_solvers::{linear_response, newton_solve, NewtonOptions};
use manta_studies::dome::indentable::Indentable;
use manta_studies::dome::solid::SolidCell;
use manta_studies::dome::DomeCell;

fn stiffness<M: Indentable>(model: &mut M, patch: &[usize], d: f64) -> f64 {
    let mut u = linear_response(model, d).unwrap();
    let mut lambda = d;
    newton_solve(model, &mut u, &mut lambda, None, &NewtonOptions::default()).unwrap();
    let r = model.full_residual(&u, d).unwrap();
    patch.iter().map(|&k| -r[3 * k + 2]).sum::<f64>() / d
}

#[test]
#[ignore]
fn initial_indentation_stiffness_shell_vs_solid() {
    for h in [3.2, 6.5] {
        for ms in [1.6, 0.8] {
            let cell = DomeCell {
                height: h,
                mesh_size: ms,
                ..DomeCell::default()
            };
            let (mut shell, _, patch) = cell.indentation_model().unwrap();
            let ks = stiffness(&mut shell, &patch, 1e-3);
            print!(
                "h {h} mesh {ms}: shell {ks:.4} N/mm ({} nodes)",
                shell.num_nodes()
            );
            for layers in [2, 3] {
                let s = SolidCell::new(&cell, layers).unwrap();
                let mut m = s.indentation_model().unwrap();
                let k = stiffness(&mut m, &s.patch, 1e-3);
                print!(
                    " | solid L{layers} {k:.4} N/mm ({} nodes, {:+.1} %)",
                    m.model.num_nodes(),
                    100.0 * (k - ks) / ks
                );
            }
            println!();
        }
    }
}
