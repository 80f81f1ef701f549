//! Data model of a parsed deck: nodes, elements, sets, materials, sections, amplitudes and
//! steps, with ABAQUS ids and upper-case names kept as written in the deck.

use std::collections::BTreeMap;

use crate::lexer::Location;

/// Element families manta understands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// S3, S3R, STRI3: the shell triangle.
    Tri3,
    /// S4, S4R: split into two triangles along the shorter diagonal.
    Quad4,
    /// S6: quadratic triangle; manta uses its corner nodes.
    Tri6,
    /// C3D10: quadratic tetrahedron (ABAQUS node order).
    Tet10,
}

impl ElementKind {
    pub fn from_abaqus(name: &str) -> Option<Self> {
        Some(match name {
            "S3" | "S3R" | "STRI3" => ElementKind::Tri3,
            "S4" | "S4R" => ElementKind::Quad4,
            "S6" => ElementKind::Tri6,
            "C3D10" => ElementKind::Tet10,
            _ => return None,
        })
    }

    pub fn node_count(self) -> usize {
        match self {
            ElementKind::Tri3 => 3,
            ElementKind::Quad4 => 4,
            ElementKind::Tri6 => 6,
            ElementKind::Tet10 => 10,
        }
    }

    pub fn is_shell(self) -> bool {
        !matches!(self, ElementKind::Tet10)
    }
}

#[derive(Clone, Debug)]
pub struct Element {
    pub id: i64,
    pub kind: ElementKind,
    /// Node ids as in the deck.
    pub nodes: Vec<i64>,
    pub at: Location,
}

#[derive(Clone, Debug, Default)]
pub struct MaterialDef {
    pub name: String,
    /// `(E MPa, nu)` from *ELASTIC.
    pub elastic: Option<(f64, f64)>,
    /// tonne/mm^3 from *DENSITY.
    pub density: Option<f64>,
    /// Rayleigh coefficients `(alpha 1/s, beta s)` from `*DAMPING, ALPHA=, BETA=`.
    pub damping: Option<(f64, f64)>,
    pub at: Option<Location>,
}

#[derive(Clone, Debug)]
pub struct ShellSection {
    pub elset: String,
    pub material: String,
    pub thickness: f64,
    pub at: Location,
}

#[derive(Clone, Debug)]
pub struct SolidSection {
    pub elset: String,
    pub material: String,
    pub at: Location,
}

/// Time-value table (`*AMPLITUDE`), linear in between, constant outside.
#[derive(Clone, Debug)]
pub struct Amplitude {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// `TIME=TOTAL TIME` (otherwise step time).
    pub total_time: bool,
}

impl Amplitude {
    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        if t <= p[0].0 {
            return p[0].1;
        }
        for w in p.windows(2) {
            let ((t0, a0), (t1, a1)) = (w[0], w[1]);
            if t <= t1 {
                return if t1 > t0 {
                    a0 + (a1 - a0) * (t - t0) / (t1 - t0)
                } else {
                    a1
                };
            }
        }
        p[p.len() - 1].1
    }
}

/// A node (`Node(id)`) or a node set name.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    Node(i64),
    Set(String),
}

/// One prescribed DOF range of `*BOUNDARY`: DOFs `first..=last` (1-6) of `target` take `value`.
#[derive(Clone, Debug)]
pub struct Boundary {
    pub target: Target,
    pub first: usize,
    pub last: usize,
    pub value: f64,
    /// XSYMM/YSYMM/ZSYMM: mirror plane normal axis (0, 1, 2).
    pub symmetry: Option<usize>,
    pub amplitude: Option<String>,
    pub at: Location,
}

#[derive(Clone, Debug)]
pub struct CLoad {
    pub target: Target,
    pub dof: usize,
    pub magnitude: f64,
    pub amplitude: Option<String>,
    pub at: Location,
}

#[derive(Clone, Debug, PartialEq)]
pub enum DLoadKind {
    /// Pressure on shells (`P`) or on solid face `n` (`P1`..`P4`, `Some(n)`).
    Pressure { face: Option<usize> },
    /// `GRAV, g, nx, ny, nz`: acceleration `g n` (mm/s^2) on the element mass.
    Gravity { direction: [f64; 3] },
}

#[derive(Clone, Debug)]
pub struct DLoad {
    /// Element id or element set name.
    pub target: Target,
    pub kind: DLoadKind,
    pub magnitude: f64,
    pub amplitude: Option<String>,
    pub at: Location,
}

/// Incrementation of a `*STATIC` step.
#[derive(Clone, Debug, PartialEq)]
pub enum StaticKind {
    /// Fixed increments `dt` (`DIRECT`).
    Direct { dt: f64 },
    /// Automatic: initial, minimum and maximum increment.
    Automatic { dt0: f64, dt_min: f64, dt_max: f64 },
    /// Riks arc length: initial and maximum arc length increment, stop at load proportionality
    /// factor `max_lpf` (or after the step's INC increments).
    Riks {
        initial: f64,
        period: f64,
        min: f64,
        max: f64,
        max_lpf: Option<f64>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Procedure {
    Static {
        kind: StaticKind,
        period: f64,
    },
    /// Implicit dynamics: initial increment, time period, minimum and maximum increment
    /// (0: not given), fixed increments (`DIRECT`), the HHT parameter `ALPHA` (-1/3..0) and
    /// whether `APPLICATION=QUASI-STATIC` asked for strong numerical dissipation.
    Dynamic {
        dt0: f64,
        period: f64,
        dt_min: f64,
        dt_max: f64,
        direct: bool,
        alpha: f64,
        quasi_static: bool,
    },
    Frequency {
        count: usize,
        shift: Option<f64>,
    },
}

/// Output request of `*NODE PRINT` / `*NODE FILE`.
#[derive(Clone, Debug)]
pub struct NodeOutput {
    pub nset: Option<String>,
    pub u: bool,
    pub rf: bool,
    /// Print every `frequency` increments (0: never; the last increment is always printed).
    pub frequency: usize,
    pub totals: bool,
    pub to_file: bool,
}

#[derive(Clone, Debug)]
pub struct Step {
    pub name: String,
    pub nlgeom: bool,
    /// `*STEP, AMPLITUDE=STEP` (`Some(true)`) or `RAMP` (`Some(false)`); `None`: the
    /// procedure's default (ramp in `*STATIC`, step in `*DYNAMIC`, as CalculiX does).
    pub step_amplitude: Option<bool>,
    pub max_increments: usize,
    pub procedure: Option<Procedure>,
    pub boundaries: Vec<Boundary>,
    /// `*BOUNDARY, OP=NEW` seen: earlier boundaries are removed before this step's.
    pub boundary_reset: bool,
    pub cloads: Vec<CLoad>,
    pub cload_reset: bool,
    pub dloads: Vec<DLoad>,
    pub dload_reset: bool,
    pub node_outputs: Vec<NodeOutput>,
    /// Element output requests (variables) that manta does not write.
    pub element_outputs: Vec<(String, Location)>,
    pub at: Location,
}

/// A parsed deck.
#[derive(Clone, Debug, Default)]
pub struct Deck {
    pub heading: Vec<String>,
    /// Node id -> coordinates (mm), in id order.
    pub nodes: BTreeMap<i64, [f64; 3]>,
    pub elements: Vec<Element>,
    pub nsets: BTreeMap<String, Vec<i64>>,
    pub elsets: BTreeMap<String, Vec<i64>>,
    pub materials: BTreeMap<String, MaterialDef>,
    pub shell_sections: Vec<ShellSection>,
    pub solid_sections: Vec<SolidSection>,
    pub amplitudes: BTreeMap<String, Amplitude>,
    /// `*SURFACE, TYPE=ELEMENT`: name -> (element or element set, face label `S1`..`S4`,
    /// `SPOS` or `SNEG`).
    pub surfaces: BTreeMap<String, Vec<(Target, String)>>,
    /// Model-level `*BOUNDARY` (before the first step): in force in every step.
    pub initial_boundaries: Vec<Boundary>,
    pub steps: Vec<Step>,
    /// Harmless keywords skipped and other notes, with locations.
    pub warnings: Vec<String>,
}

impl Deck {
    /// Node ids of a target (a node or a node set).
    pub fn nodes_of(&self, target: &Target) -> Option<Vec<i64>> {
        match target {
            Target::Node(id) => Some(vec![*id]),
            Target::Set(name) => self.nsets.get(name).cloned(),
        }
    }

    /// Element ids of a target (an element or an element set).
    pub fn elements_of(&self, target: &Target) -> Option<Vec<i64>> {
        match target {
            Target::Node(id) => Some(vec![*id]),
            Target::Set(name) => self.elsets.get(name).cloned(),
        }
    }

    pub fn has_solids(&self) -> bool {
        self.elements.iter().any(|e| e.kind == ElementKind::Tet10)
    }

    pub fn has_shells(&self) -> bool {
        self.elements.iter().any(|e| e.kind.is_shell())
    }
}
