use thiserror::Error;

/// Errors reported by mesh construction and analysis. Every variant names the
/// offending field, entity or value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// A scalar/integer parameter is out of its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter (e.g. `"nx"`, `"radius"`).
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What is required.
        reason: String,
    },
    /// A polygon/polyline of a [`crate::PlanarDomain`] is invalid.
    #[error("invalid geometry in `{field}`: {reason}")]
    InvalidGeometry {
        /// Field path, e.g. `"outer"`, `"holes[1]"`, `"constraints[0][3]"`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The element-size function returned a non-positive or non-finite value.
    #[error("size function h({x}, {y}) = {value}: must be finite and > 0")]
    InvalidSize {
        /// x where h was evaluated.
        x: f64,
        /// y where h was evaluated.
        y: f64,
        /// Returned value.
        value: f64,
    },
    /// A triangle references a node index that does not exist.
    #[error("triangle {triangle} references node {node}, but the mesh has {num_nodes} nodes")]
    NodeIndexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// Offending node index.
        node: usize,
        /// Number of nodes in the mesh.
        num_nodes: usize,
    },
    /// A triangle has repeated nodes or (numerically) zero area.
    #[error("degenerate triangle {triangle} with nodes {nodes:?} (area {area:e})")]
    DegenerateTriangle {
        /// Triangle index.
        triangle: usize,
        /// Its node indices.
        nodes: [usize; 3],
        /// Its area.
        area: f64,
    },
    /// An edge is shared by more than two triangles.
    #[error("non-manifold edge ({a}, {b}) shared by {count} triangles {triangles:?}")]
    NonManifoldEdge {
        /// Smaller node index.
        a: usize,
        /// Larger node index.
        b: usize,
        /// Number of incident triangles.
        count: usize,
        /// The incident triangles.
        triangles: Vec<usize>,
    },
    /// Two neighbouring triangles traverse their shared edge in the same direction.
    #[error("inconsistent orientation: triangles {t1} and {t2} traverse edge ({a}, {b}) in the same direction")]
    InconsistentOrientation {
        /// Smaller node index of the edge.
        a: usize,
        /// Larger node index of the edge.
        b: usize,
        /// First triangle.
        t1: usize,
        /// Second triangle.
        t2: usize,
    },
    /// The node budget (`max_nodes`) would be exceeded.
    #[error("node budget exceeded: `max_nodes` = {max_nodes}, but {needed} nodes are needed (stage: {stage})")]
    NodeBudgetExceeded {
        /// The budget given by the caller.
        max_nodes: usize,
        /// Number of nodes needed (or reached) when the budget was hit.
        needed: usize,
        /// Stage of meshing at which the budget was hit.
        stage: &'static str,
    },
    /// The underlying triangulation library reported a failure.
    #[error("triangulation failed: {0}")]
    Triangulation(String),
}
