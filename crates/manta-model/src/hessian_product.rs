//! The product `K v` of an assembled tangent with a sparse vector, element by element.

use manta_linalg::{Assembler, LocalContribution};
use manta_solvers::ProblemError;

/// `out += Σ_e P_eᵀ H_e P_e v` over the elements that hold a node where `v` is non-zero
/// (3 DOFs per node), in element order; `kernel(e, local)` fills element `e`'s Hessian as in
/// the assembly.
///
/// Why not an assembly: `v` is often the prescribed displacement of a few nodes (the load
/// vector `q = -K ubar`), so most elements do not contribute, and the product needs only the
/// Hessian's columns where `v` is non-zero.
pub(crate) fn add_hessian_times<K>(
    assembler: &Assembler,
    v: &[f64],
    out: &mut [f64],
    kernel: K,
) -> Result<(), ProblemError>
where
    K: Fn(usize, &mut LocalContribution) -> Result<(), ProblemError>,
{
    // the load vector's share of the residual
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Residual);
    let mut local = LocalContribution::default();
    let mut columns: Vec<(usize, f64)> = Vec::new();
    for e in 0..assembler.num_elements() {
        let nodes = assembler.element_nodes(e);
        columns.clear();
        for (p, &a) in nodes.iter().enumerate() {
            for i in 0..3 {
                if v[3 * a + i] != 0.0 {
                    columns.push((3 * p + i, v[3 * a + i]));
                }
            }
        }
        if columns.is_empty() {
            continue;
        }
        let nd = 3 * nodes.len();
        local.prepare(nodes, 3, true);
        kernel(e, &mut local)?;
        for (row, &a) in (0..nd).zip(nodes.iter().flat_map(|a| [a, a, a])) {
            let h = &local.hessian[row * nd..(row + 1) * nd];
            out[3 * a + row % 3] += columns.iter().map(|&(c, vc)| h[c] * vc).sum::<f64>();
        }
    }
    Ok(())
}
