//! Deterministic parallel finite-element assembly.

use crate::partition::Part;
use crate::pattern::SparsityPattern;
use std::sync::{Arc, Mutex};

/// Per-element buffers handed to the assembly kernel.
///
/// The kernel receives zeroed `gradient` (length `ndof_e = nodes.len() * dofs_per_node`,
/// local DOF `p*dofs_per_node + c` for local node `p`) and `hessian`
/// (`ndof_e * ndof_e`, row-major, full symmetric) buffers and fills them together with
/// `energy`. When `want_hessian` is false `hessian` is empty and must stay untouched.
#[derive(Clone, Debug, Default)]
pub struct LocalContribution {
    /// Global node list of the element.
    pub nodes: Vec<usize>,
    /// Element energy `E_e`.
    pub energy: f64,
    /// Element gradient `dE_e/du_e` (local DOF order).
    pub gradient: Vec<f64>,
    /// Element Hessian `d^2E_e/du_e^2`, row-major `ndof_e x ndof_e`.
    pub hessian: Vec<f64>,
    /// Whether the Hessian is requested.
    pub want_hessian: bool,
}

impl LocalContribution {
    /// Empties the buffers for an element with `nodes`: zero energy, `nodes.len() *
    /// dofs_per_node` zero gradient entries, and the square of that in zero Hessian entries
    /// when `want_hessian` (else none).
    pub fn prepare(&mut self, nodes: &[usize], dofs_per_node: usize, want_hessian: bool) {
        let ndof = nodes.len() * dofs_per_node;
        self.nodes.clear();
        self.nodes.extend_from_slice(nodes);
        self.energy = 0.0;
        self.gradient.clear();
        self.gradient.resize(ndof, 0.0);
        self.hessian.clear();
        if want_hessian {
            self.hessian.resize(ndof * ndof, 0.0);
        }
        self.want_hessian = want_hessian;
    }
}

/// Raw pointer wrapper used for the race-free parallel scatter.
#[derive(Clone, Copy)]
struct SharedMut(*mut f64);
// SAFETY: only used to write disjoint entries (parts assembled at the same time share no node).
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}

impl SharedMut {
    /// Accessor (a method call makes closures capture the whole `Sync` wrapper).
    fn get(&self) -> *mut f64 {
        self.0
    }
}

/// Deterministic parallel finite-element assembler. Built once per mesh; refills values
/// without re-sorting.
///
/// Assembles `E = sum_e E_e`, `g = sum_e P_e^T g_e` and the upper triangle of
/// `K = sum_e P_e^T H_e P_e`.
///
/// Determinism: the elements are split once into node-disjoint parts ([`crate::partition`]):
/// the two halves of a split are assembled at the same time, then the elements that touch
/// both. Every global entry is therefore the sum of its element contributions in one fixed
/// order, independently of the number of threads or scheduling; energies are summed
/// sequentially in element order. No per-thread copies of the global arrays are needed.
///
/// Memory: for each element with `m` nodes, `m(m+1)/2` `u32` block offsets (12 nodes: 312 bytes)
/// plus the node list; plus one `u32` element index in the split and one `f64` energy slot.
pub struct Assembler {
    pattern: Arc<SparsityPattern>,
    element_nodes: Vec<Vec<usize>>,
    /// `offsets[off_ptr[e]..off_ptr[e+1]]`: node block index `k` for local node pairs `(p, q)`, `p <= q`,
    /// in row-major upper order.
    off_ptr: Vec<usize>,
    offsets: Vec<u32>,
    /// The node-disjoint nested split the parallel assembly follows.
    parts: Part,
}

impl Assembler {
    /// Builds the pattern, block offsets and the node-disjoint split of the elements.
    ///
    /// `element_nodes[e]` is the global node list of element `e` (any length, nodes distinct).
    ///
    /// # Panics
    /// On structural errors: node index out of range, repeated node inside one element,
    /// more than `u32::MAX` elements.
    pub fn new(num_nodes: usize, dofs_per_node: usize, element_nodes: Vec<Vec<usize>>) -> Self {
        assert!(element_nodes.len() < u32::MAX as usize, "too many elements");
        let pattern = SparsityPattern::from_element_nodes(
            num_nodes,
            dofs_per_node,
            element_nodes.iter().map(|v| v.as_slice()),
        );
        let mut off_ptr = Vec::with_capacity(element_nodes.len() + 1);
        off_ptr.push(0usize);
        let mut total = 0usize;
        for nodes in &element_nodes {
            total += nodes.len() * (nodes.len() + 1) / 2;
            off_ptr.push(total);
        }
        let mut offsets = Vec::with_capacity(total);
        for (e, nodes) in element_nodes.iter().enumerate() {
            for p in 0..nodes.len() {
                for q in p..nodes.len() {
                    let (a, b) = (nodes[p], nodes[q]);
                    assert!(p == q || a != b, "element {e} repeats node {a}");
                    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
                    let k = pattern
                        .node_block_offset(lo, hi)
                        .expect("pattern contains all element node pairs");
                    offsets.push(k as u32);
                }
            }
        }

        let parts = Part::build(num_nodes, &element_nodes);
        Self {
            pattern: Arc::new(pattern),
            element_nodes,
            off_ptr,
            offsets,
            parts,
        }
    }

    /// The (shared) sparsity pattern.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }

    /// Number of elements.
    pub fn num_elements(&self) -> usize {
        self.element_nodes.len()
    }

    /// Global node list of element `e`.
    pub fn element_nodes(&self, e: usize) -> &[usize] {
        &self.element_nodes[e]
    }

    /// Loops over all elements in parallel (rayon, part by part) and assembles
    /// `E = sum_e E_e` (returned), `gradient = sum_e P_e^T g_e` (zeroed first) and, when
    /// `values` is `Some`, the upper triangle of `K = sum_e P_e^T H_e P_e` into the
    /// pattern's value array (zeroed first; only `H_e` entries that map to `row <= col`
    /// are read, i.e. the kernel must supply a symmetric `H_e`).
    ///
    /// The result is bit-for-bit deterministic independent of thread count. Kernel errors:
    /// the error of the lowest element index is returned (all elements are still evaluated).
    ///
    /// # Panics
    /// If `gradient.len() != n` or `values.len() != nnz`, or if the kernel resizes its buffers.
    pub fn assemble<F, E>(
        &self,
        gradient: &mut [f64],
        values: Option<&mut [f64]>,
        kernel: F,
    ) -> Result<f64, E>
    where
        F: Fn(usize, &mut LocalContribution) -> Result<(), E> + Sync,
        E: Send,
    {
        let pat = &*self.pattern;
        let d = pat.dofs_per_node();
        assert_eq!(gradient.len(), pat.n(), "gradient length must equal n");
        let _phase = crate::phases::enter(if values.is_some() {
            crate::Phase::Tangent
        } else {
            crate::Phase::Residual
        });
        gradient.fill(0.0);
        let want_hessian = values.is_some();
        let vals_ptr = match values {
            Some(v) => {
                assert_eq!(v.len(), pat.nnz(), "values length must equal nnz");
                v.fill(0.0);
                SharedMut(v.as_mut_ptr())
            }
            None => SharedMut(std::ptr::null_mut()),
        };
        let grad_ptr = SharedMut(gradient.as_mut_ptr());
        let mut energies = vec![0.0f64; self.num_elements()];
        let energy_ptr = SharedMut(energies.as_mut_ptr());
        let first_error: Mutex<Option<(usize, E)>> = Mutex::new(None);
        let col_ptr = pat.col_ptr();

        let body = |local: &mut LocalContribution, &e: &u32| {
            let e = e as usize;
            let nodes = &self.element_nodes[e];
            let ndof = nodes.len() * d;
            local.prepare(nodes, d, want_hessian);
            if let Err(err) = kernel(e, local) {
                let mut guard = first_error.lock().unwrap_or_else(|p| p.into_inner());
                if guard.as_ref().is_none_or(|(e0, _)| e < *e0) {
                    *guard = Some((e, err));
                }
                return;
            }
            assert!(
                local.gradient.len() == ndof
                    && local.hessian.len() == if want_hessian { ndof * ndof } else { 0 },
                "kernel must not resize the local buffers"
            );
            // SAFETY: parts assembled at the same time share no node, so the gradient
            // entries, energy slot and (node-pair block) value entries written here are
            // disjoint from those written by any concurrently processed element; all
            // indices are in bounds by construction of the pattern and offsets.
            unsafe {
                *energy_ptr.get().add(e) = local.energy;
                for (p, &a) in nodes.iter().enumerate() {
                    for i in 0..d {
                        *grad_ptr.get().add(a * d + i) += local.gradient[p * d + i];
                    }
                }
                if want_hessian {
                    let offs = &self.offsets[self.off_ptr[e]..self.off_ptr[e + 1]];
                    let h = &local.hessian;
                    let mut t = 0usize;
                    for p in 0..nodes.len() {
                        for q in p..nodes.len() {
                            let k = offs[t] as usize;
                            t += 1;
                            let (a, b) = (nodes[p], nodes[q]);
                            // global block (row node, col node) with row node <= col node,
                            // and the matching local node indices (lr, lc).
                            let (cn, lr, lc) = if a <= b { (b, p, q) } else { (a, q, p) };
                            for j in 0..d {
                                let base = col_ptr[cn * d + j] + k * d;
                                let imax = if p == q { j + 1 } else { d };
                                for i in 0..imax {
                                    *vals_ptr.get().add(base + i) +=
                                        h[(lr * d + i) * ndof + lc * d + j];
                                }
                            }
                        }
                    }
                }
            }
        };
        walk(&self.parts, &body, forks_for(assembly_threads()));
        if let Some((_, err)) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(err);
        }
        Ok(energies.iter().sum())
    }
}

/// Runs `body` over the elements of `part`: the halves of a split at the same time (they
/// share no node, `rayon::join`), then its separator; each leaf in order on one thread.
/// Splits deeper than `forks` run on the calling thread.
fn walk<B>(part: &Part, body: &B, forks: u32)
where
    B: Fn(&mut LocalContribution, &u32) + Sync,
{
    match part {
        Part::Leaf(list) => {
            let mut local = LocalContribution::default();
            list.iter().for_each(|e| body(&mut local, e));
        }
        Part::Split {
            left,
            right,
            separator,
        } => {
            if forks > 0 {
                rayon::join(
                    || walk(left, body, forks - 1),
                    || walk(right, body, forks - 1),
                );
            } else {
                walk(left, body, 0);
                walk(right, body, 0);
            }
            walk(separator, body, forks);
        }
    }
}

/// Nesting depth of forks that keeps `threads` threads busy: `ceil(log2 threads)`.
fn forks_for(threads: usize) -> u32 {
    threads.max(1).next_power_of_two().trailing_zeros()
}

thread_local! {
    /// This thread's limit on assembly threads, where [`with_assembly_threads`] set one.
    static ASSEMBLY_THREADS: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// Runs `f` with the assemblies it makes on this thread limited to `threads` threads (at
/// least one): for a thread that is one of several running independent jobs, so that the
/// jobs do not share the cores with each other's assembly helpers. Results do not depend on
/// it (see [`Assembler`]).
pub fn with_assembly_threads<R>(threads: usize, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<usize>);
    impl Drop for Restore {
        fn drop(&mut self) {
            ASSEMBLY_THREADS.set(self.0);
        }
    }
    let _restore = Restore(ASSEMBLY_THREADS.replace(Some(threads.max(1))));
    f()
}

/// Threads an assembly on this thread may use: the limit set by [`with_assembly_threads`],
/// else the size of the rayon pool the caller is in (`RAYON_NUM_THREADS`, or one per core).
fn assembly_threads() -> usize {
    ASSEMBLY_THREADS
        .get()
        .unwrap_or_else(rayon::current_num_threads)
}
