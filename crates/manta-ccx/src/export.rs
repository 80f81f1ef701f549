//! The dome cell indentation test as an ABAQUS/CalculiX deck that both run unchanged (and
//! `manta solve` reads back): the same nodes, elements, supports, indenter patch and
//! material as the study's own model ([`DomeCell::indentation_model`],
//! [`SolidCell::indentation_model`]), the patch pushed down by 2.2 h in fixed increments.
//!
//! Shells: S3 on the study's mesh, or S6 on its corner nodes (mid-side nodes on the sphere
//! of the cap for dome edges, on the chord elsewhere). Solids: the C3D10 mesh of
//! `manta dome --element solid`.

use manta_inp::writer::{
    midside_nodes_of, quadratic_triangles, ExportBoundary, ExportDeck, ExportElements,
};
use manta_studies::dome::solid::{SolidCell, DEFAULT_LAYERS};
use manta_studies::dome::{DomeCell, EdgeSupport, MaterialLaw};

use crate::CcxError;

/// Increments of the indentation step by default: 40 per dome height over the depth 2.2 h.
pub const DEFAULT_INCREMENTS: usize = 88;

/// Element family of a dome deck.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DeckElement {
    /// Shell triangles (S3, or S6 with `quadratic`).
    #[default]
    Shell,
    /// 10-node tetrahedra through the thickness (C3D10).
    Solid,
}

/// How the dome cell becomes a deck.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DomeDeckOptions {
    pub element: DeckElement,
    /// S6 instead of S3 (shells only).
    pub quadratic: bool,
    /// Solid elements through the thickness (2..=16; solids only).
    pub layers: usize,
    /// Fixed increments of the indentation step (>= 1).
    pub increments: usize,
}

impl Default for DomeDeckOptions {
    fn default() -> Self {
        DomeDeckOptions {
            element: DeckElement::Shell,
            quadratic: false,
            layers: DEFAULT_LAYERS,
            increments: DEFAULT_INCREMENTS,
        }
    }
}

/// What an exported dome deck contains.
pub struct DomeDeck {
    pub deck: ExportDeck,
    /// Indenter travel 2.2 h (mm).
    pub depth_mm: f64,
    pub corner_nodes: usize,
    pub patch_nodes: usize,
}

fn heading(cell: &DomeCell, what: &str) -> String {
    format!(
        "manta dome cell indentation{what}: h={} t={} R={} UC={} E={} nu={} patch={} mesh={} ({:?} edges, St.Venant-Kirchhoff)",
        cell.height, cell.thickness, cell.radius, cell.cell, cell.youngs, cell.poisson, cell.patch_radius, cell.mesh_size, cell.edge
    )
}

/// The indentation test as a deck: `edge` nodes supported in DOFs `1..=support_last`, the
/// `patch` nodes pushed down to 2.2 h in `increments` fixed increments (NLGEOM), the patch's
/// reaction printed.
fn indentation_deck(
    cell: &DomeCell,
    heading: String,
    (nodes, elements): (Vec<[f64; 3]>, ExportElements),
    (edge, patch): (Vec<usize>, Vec<usize>),
    support_last: usize,
    increments: usize,
) -> ExportDeck {
    ExportDeck {
        heading: vec![heading],
        nodes,
        elements,
        thickness: cell.thickness,
        youngs: cell.youngs,
        poisson: cell.poisson,
        density: cell.density,
        nsets: vec![("EDGE".into(), edge), ("PATCH".into(), patch)],
        supports: vec![ExportBoundary {
            nset: "EDGE".into(),
            first: 1,
            last: support_last,
            value: 0.0,
        }],
        step_boundaries: vec![ExportBoundary {
            nset: "PATCH".into(),
            first: 3,
            last: 3,
            value: -2.2 * cell.height,
        }],
        step_cloads: vec![],
        nlgeom: true,
        increment: 1.0 / increments as f64,
        min_increment: None,
        max_increments: increments + 10,
        print_sets: vec!["PATCH".into()],
    }
}

/// The solid (C3D10) dome cell of `manta dome --element solid --layers N` as a deck: the same
/// nodes, tetrahedra, side-face supports (DOFs 1-3) and top-surface indenter nodes.
pub fn solid_dome_deck(
    cell: &DomeCell,
    layers: usize,
    increments: usize,
) -> Result<DomeDeck, CcxError> {
    if increments == 0 {
        return Err(CcxError::invalid("invalid --increments 0: expected >= 1"));
    }
    // the study error's message alone
    let setup = SolidCell::new(cell, layers).map_err(|e| CcxError::Invalid(e.to_string()))?;
    let depth = 2.2 * cell.height;
    let mut edge: Vec<usize> = setup.spec.constraints.iter().map(|c| c.0).collect();
    edge.sort_unstable();
    edge.dedup();
    let deck = indentation_deck(
        cell,
        heading(cell, &format!(", C3D10 with {layers} layers")),
        (
            setup.spec.nodes.clone(),
            ExportElements::C3D10(setup.spec.tets.clone()),
        ),
        (edge, setup.patch.clone()),
        3,
        increments,
    );
    Ok(DomeDeck {
        deck,
        depth_mm: depth,
        corner_nodes: {
            let mut c: Vec<usize> = setup
                .spec
                .tets
                .iter()
                .flat_map(|t| t[..4].to_vec())
                .collect();
            c.sort_unstable();
            c.dedup();
            c.len()
        },
        patch_nodes: setup.patch.len(),
    })
}

/// The dome cell indentation model as a deck.
pub fn dome_deck(cell: &DomeCell, opts: &DomeDeckOptions) -> Result<DomeDeck, CcxError> {
    let DomeDeckOptions {
        element,
        quadratic,
        layers,
        increments,
    } = *opts;
    if increments == 0 {
        return Err(CcxError::invalid("invalid --increments 0: expected >= 1"));
    }
    if cell.material != MaterialLaw::Svk {
        return Err(CcxError::Invalid(format!("invalid --material {:?} for a deck: the decks carry *ELASTIC, i.e. St. Venant-Kirchhoff (svk) under NLGEOM", cell.material)));
    }
    if element == DeckElement::Solid {
        if quadratic {
            return Err(CcxError::invalid(
                "invalid --quadratic with --element solid: C3D10 is already quadratic",
            ));
        }
        return solid_dome_deck(cell, layers, increments);
    }
    let mesh = cell.mesh(false)?;
    let patch = cell.patch_nodes(&mesh);
    let depth = 2.2 * cell.height;
    let nodes = &mesh.mesh.nodes;
    let corner_nodes = nodes.len();
    let outline = mesh.outline_nodes.clone();
    let (all_nodes, elements, edge_set, patch_set) = if quadratic {
        // sphere of the cap: radius rho = (R^2 + h^2) / 2h, centre (0, 0, h - rho)
        let (r, h) = (cell.radius, cell.height);
        let rho = (r * r + h * h) / (2.0 * h);
        let on_cap = |p: [f64; 3]| p[0].hypot(p[1]) <= r * (1.0 + 1e-9);
        let (all, t6, mid) = quadratic_triangles(nodes, &mesh.mesh.triangles, |a, b| {
            let (p, q) = (nodes[a], nodes[b]);
            let m = [
                0.5 * (p[0] + q[0]),
                0.5 * (p[1] + q[1]),
                0.5 * (p[2] + q[2]),
            ];
            let rim_chord = p[2].abs() < 1e-9 && q[2].abs() < 1e-9;
            if on_cap(p) && on_cap(q) && !rim_chord {
                let d = [m[0], m[1], m[2] - (h - rho)];
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                [rho * d[0] / n, rho * d[1] / n, h - rho + rho * d[2] / n]
            } else {
                m
            }
        });
        // mid-side nodes of boundary edges: both ends on the outline and on one cell side
        let half = 0.5 * cell.cell;
        let side = |p: [f64; 3]| -> [bool; 4] {
            let tol = 1e-9 * half;
            [
                (p[0] - half).abs() < tol,
                (p[0] + half).abs() < tol,
                (p[1] - half).abs() < tol,
                (p[1] + half).abs() < tol,
            ]
        };
        let mut edge = outline.clone();
        for (k, &m) in &mid {
            let (sa, sb) = (side(nodes[k[0]]), side(nodes[k[1]]));
            if (0..4).any(|i| sa[i] && sb[i]) {
                edge.push(m);
            }
        }
        edge.sort_unstable();
        edge.dedup();
        let mut p = patch.clone();
        p.extend(midside_nodes_of(&patch, &mid));
        p.sort_unstable();
        (all, ExportElements::S6(t6), edge, p)
    } else {
        (
            nodes.clone(),
            ExportElements::S3(mesh.mesh.triangles.clone()),
            outline,
            patch.clone(),
        )
    };
    let support_last = match cell.edge {
        EdgeSupport::Clamped => 6,
        EdgeSupport::Pinned => 3,
    };
    let patch_nodes = patch_set.len();
    let deck = indentation_deck(
        cell,
        heading(cell, ""),
        (all_nodes, elements),
        (edge_set, patch_set),
        support_last,
        increments,
    );
    Ok(DomeDeck {
        deck,
        depth_mm: depth,
        corner_nodes,
        patch_nodes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use manta_inp::run::run_deck;
    use manta_inp::writer::render;
    use manta_solvers::{trace_path, PathControl, PathOptions, Problem, StepDecision};

    /// Exported dome deck back through the deck runner: the same reactions as the study's own
    /// indentation model at every increment (coarse mesh, first 1 mm).
    #[test]
    fn dome_deck_round_trip_matches_indentation_model() {
        let cell = DomeCell {
            height: 3.2,
            mesh_size: 2.0,
            ..DomeCell::default()
        };
        let opts = DomeDeckOptions {
            increments: 5,
            ..DomeDeckOptions::default()
        };
        let mut d = dome_deck(&cell, &opts).unwrap();
        d.deck.step_boundaries[0].value = -1.0;
        let text = render(&d.deck);
        let deck = manta_inp::parse_str(&text, "dome.inp").unwrap();
        let res = run_deck(&deck).unwrap();
        assert!(res.completed(), "{:?}", res.steps);
        let (mut model, _, patch) = cell.indentation_model().unwrap();
        let n = model.num_dofs();
        let opts = PathOptions {
            lambda_max: 1.0,
            adaptive: false,
            ..PathOptions::default()
        };
        let mut native = Vec::new();
        trace_path(
            &mut model,
            &vec![0.0; n],
            0.0,
            PathControl::Load { step: 0.2 },
            &opts,
            &mut |p| {
                native.push((p.lambda, p.u.clone()));
                StepDecision::Continue
            },
        );
        assert_eq!(native.len(), 6);
        for (inc, (lambda, u)) in native.iter().enumerate().skip(1) {
            let r = model.full_residual(u, *lambda).unwrap();
            let f_native: f64 = patch.iter().map(|&k| -r[3 * k + 2]).sum();
            let f_deck: f64 = -res
                .rows
                .iter()
                .filter(|row| row.increment == inc && row.set == "PATCH")
                .map(|row| row.rf.unwrap()[2])
                .sum::<f64>();
            println!("d = {lambda:.1} mm: native {f_native:.6} N, deck {f_deck:.6} N");
            assert!(
                (f_native - f_deck).abs() <= 1e-6 * f_native.abs(),
                "{f_native} vs {f_deck}"
            );
        }
    }

    /// Exported solid (C3D10) dome deck back through the deck runner: the same indenter force
    /// as the study's solid model at every increment (coarse mesh, 2 layers, first 1 mm).
    #[test]
    fn solid_dome_deck_round_trip_matches_solid_model() {
        let cell = DomeCell {
            height: 3.2,
            mesh_size: 2.0,
            ..DomeCell::default()
        };
        let opts = DomeDeckOptions {
            element: DeckElement::Solid,
            layers: 2,
            increments: 4,
            ..DomeDeckOptions::default()
        };
        let mut d = dome_deck(&cell, &opts).unwrap();
        d.deck.step_boundaries[0].value = -1.0;
        let text = render(&d.deck);
        assert!(text.contains("*ELEMENT, TYPE=C3D10") && text.contains("EDGE, 1, 3, 0.0"));
        let deck = manta_inp::parse_str(&text, "solid_dome.inp").unwrap();
        let res = run_deck(&deck).unwrap();
        assert!(res.completed(), "{:?}", res.steps);
        let setup = SolidCell::new(&cell, 2).unwrap();
        let mut model = setup.indentation_model().unwrap();
        let n = model.num_dofs();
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
        for (inc, (lambda, u)) in native.iter().enumerate().skip(1) {
            let r = model.model.full_residual(u, *lambda).unwrap();
            let f_native: f64 = setup.patch.iter().map(|&k| -r[3 * k + 2]).sum();
            let f_deck: f64 = -res
                .rows
                .iter()
                .filter(|row| row.increment == inc && row.set == "PATCH")
                .map(|row| row.rf.unwrap()[2])
                .sum::<f64>();
            println!("d = {lambda:.2} mm: native {f_native:.6} N, deck {f_deck:.6} N");
            assert!(f_native > 0.0);
            assert!(
                (f_native - f_deck).abs() <= 1e-6 * f_native.abs(),
                "{f_native} vs {f_deck}"
            );
        }
    }
}
