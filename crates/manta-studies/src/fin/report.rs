//! Files of the fin study: `states.csv` (one row per activation subset), `domes.csv` (the
//! grid), PNG/SVG plots (the planform with its zones and targeted points, the spanwise
//! leading-edge profile of every state, the energy levels), ParaView series (`states.pvd`) and
//! `summary.json`.

use std::path::{Path, PathBuf};

use manta_output::{write_json_pretty, LinePlot, Series, SeriesStyle, Table};
use serde::Serialize;

use super::design::FinDome;
use super::planform::chord_at;
use super::study::{FinResult, FinState};
use crate::protocols::SnapModel;
use crate::sheet_report::{write_plot_pair as plot, write_states_pvd, StateFrame};
use crate::StudyError;

/// The design part of the summary.
#[derive(Serialize)]
pub struct FinDesignSummary {
    pub h1_mm: f64,
    pub h2_mm: f64,
    pub uc_mm: f64,
    pub domes: usize,
    pub domes_per_row: Vec<usize>,
    pub rs_mm: f64,
    pub span_mm: f64,
    pub p1_point_mm: [f64; 2],
    pub p2_point_mm: [f64; 2],
}

/// The JSON summary.
#[derive(Serialize)]
pub struct FinSummary<'a> {
    pub design: FinDesignSummary,
    pub states: &'a [FinState],
    pub fully_multistable: bool,
    #[serde(rename = "F")]
    pub f_literal: Option<f64>,
    #[serde(rename = "F_distance")]
    pub f_distance: Option<f64>,
    pub nodes: usize,
    pub dofs: usize,
    pub factorizations: u64,
    pub mesh_size_mm: f64,
    pub gravity: bool,
    /// How the snaps under pressure control landed.
    pub snap: SnapModel,
    pub wall_s: f64,
}

impl<'a> FinSummary<'a> {
    pub fn of(r: &'a FinResult) -> Self {
        let d = &r.design;
        FinSummary {
            design: FinDesignSummary {
                h1_mm: d.h1,
                h2_mm: d.h2(),
                uc_mm: d.cell,
                domes: r.domes.len(),
                domes_per_row: (0..d.rows)
                    .map(|k| r.domes.iter().filter(|x| x.row == k).count())
                    .collect(),
                rs_mm: d.robot_span(),
                span_mm: d.fin_span(),
                p1_point_mm: d.target_point(d.p1_span_fraction),
                p2_point_mm: d.target_point(d.p2_span_fraction),
            },
            states: &r.states,
            fully_multistable: r.fully_multistable,
            f_literal: r.f_literal,
            f_distance: r.f_distance,
            nodes: r.sheet.model.num_nodes(),
            dofs: r.dofs,
            factorizations: r.factorizations,
            mesh_size_mm: d.mesh_size,
            gravity: d.gravity,
            snap: r.snap,
            wall_s: r.wall_s,
        }
    }
}

fn states_table(r: &FinResult) -> Result<Table, StudyError> {
    let mut columns = vec![
        "active_rows_mask".to_string(),
        "active_row_count".into(),
        "p1_mm".into(),
        "p2_mm".into(),
        "tip_mm".into(),
        "strain_energy_mJ".into(),
        "stable".into(),
        "negative_pivots".into(),
        "as_intended".into(),
        "wall_s".into(),
    ];
    columns.extend((0..r.domes.len()).map(|d| format!("inverted_dome{}", d + 1)));
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(&names);
    for s in &r.states {
        let mask: usize = s.active_rows.iter().map(|&k| 1usize << (k - 1)).sum();
        let mut row = vec![
            mask as f64,
            s.active_rows.len() as f64,
            s.p1_mm,
            s.p2_mm,
            s.tip_mm,
            s.strain_energy_mj,
            f64::from(u8::from(s.stable)),
            s.negative_pivots as f64,
            f64::from(u8::from(s.as_intended)),
            s.wall_s,
        ];
        row.extend(s.inverted.iter().map(|&i| f64::from(u8::from(i))));
        table.push(row)?;
    }
    Ok(table)
}

fn domes_table(domes: &[FinDome]) -> Result<Table, StudyError> {
    let mut table = Table::new(&["dome", "row", "column", "x_mm", "y_mm", "height_mm", "zone"]);
    for (k, d) in domes.iter().enumerate() {
        table.push(vec![
            (k + 1) as f64,
            (d.row + 1) as f64,
            (d.column + 1) as f64,
            d.centre[0],
            d.centre[1],
            d.height,
            d.zone as f64,
        ])?;
    }
    Ok(table)
}

/// Circles of radius `r` around the centres, one polyline each, broken by a non-finite point.
fn circles(centres: impl Iterator<Item = [f64; 2]>, r: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for c in centres {
        out.extend((0..=32).map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 32.0;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        }));
        out.push((f64::NAN, f64::NAN));
    }
    out
}

fn planform_plot(r: &FinResult) -> LinePlot {
    let d = &r.design;
    let mut outline: Vec<(f64, f64)> = d.planform().iter().map(|p| (p[0], p[1])).collect();
    outline.push(outline[0]);
    let zone = |z: usize| {
        circles(
            r.domes.iter().filter(|x| x.zone == z).map(|x| x.centre),
            d.radius,
        )
    };
    let point = |label: &str, p: [f64; 2]| Series {
        label: label.into(),
        points: vec![(p[0], p[1])],
        style: SeriesStyle::Markers,
    };
    LinePlot {
        title: format!(
            "fin planform: {} domes, UC = {} mm, h1 = {} mm, h2 = {} mm (root at y = 0)",
            r.domes.len(),
            d.cell,
            d.h1,
            d.h2()
        ),
        x_label: "x, chordwise [mm]".into(),
        y_label: "y, spanwise [mm]".into(),
        series: vec![
            Series {
                label: "outline".into(),
                points: outline,
                style: SeriesStyle::Solid,
            },
            Series {
                label: format!("bistable zone 1, h1 = {} mm", d.h1),
                points: zone(1),
                style: SeriesStyle::Solid,
            },
            Series {
                label: format!("bistable zone 2, h2 = {} mm", d.h2()),
                points: zone(2),
                style: SeriesStyle::Solid,
            },
            Series {
                label: format!("metastable, h = {} mm", d.metastable_height),
                points: zone(0),
                style: SeriesStyle::Dashed,
            },
            point("P1", d.target_point(d.p1_span_fraction)),
            point("P2", d.target_point(d.p2_span_fraction)),
        ],
        ..LinePlot::default()
    }
}

/// Outline nodes on the leading-edge half of the chord, by span.
pub(crate) fn leading_edge_nodes(r: &FinResult) -> Vec<usize> {
    let nodes = &r.sheet.mesh.mesh.nodes;
    let poly = r.design.planform();
    let mut le: Vec<usize> = r
        .sheet
        .mesh
        .outline_nodes
        .iter()
        .copied()
        .filter(|&k| {
            let p = nodes[k];
            chord_at(p[1], &poly).is_some_and(|(a, b)| p[0] <= 0.5 * (a + b))
        })
        .collect();
    le.sort_by(|&a, &b| nodes[a][1].total_cmp(&nodes[b][1]));
    le
}

fn profile_plot(r: &FinResult) -> LinePlot {
    let nodes = &r.sheet.mesh.mesh.nodes;
    let le = leading_edge_nodes(r);
    let rs = r.design.robot_span();
    let series = r
        .states
        .iter()
        .map(|s| Series {
            label: format!("active rows {:?}", s.active_rows),
            points: le
                .iter()
                .map(|&k| (nodes[k][1] + s.u[3 * k + 1], nodes[k][2] + s.u[3 * k + 2]))
                .collect(),
            style: if s.as_intended {
                SeriesStyle::Solid
            } else {
                SeriesStyle::Dashed
            },
        })
        .collect();
    LinePlot {
        title: "stable states: leading edge seen from the front (dashed: not as intended)".into(),
        x_label: "y, spanwise [mm]".into(),
        y_label: "z [mm]".into(),
        series,
        hlines: vec![
            (0.15 * rs, "P1 target 0.15 RS".into()),
            (0.3 * rs, "P2 target 0.3 RS".into()),
        ],
        ..LinePlot::default()
    }
}

fn energy_plot(r: &FinResult) -> LinePlot {
    LinePlot {
        title: "energy levels of the stable states".into(),
        x_label: "active bistable rows [count]".into(),
        y_label: "strain energy [mJ]".into(),
        series: vec![Series {
            label: "stable state of each subset".into(),
            points: r
                .states
                .iter()
                .map(|s| (s.active_rows.len() as f64, s.strain_energy_mj))
                .collect(),
            style: SeriesStyle::Markers,
        }],
        ..LinePlot::default()
    }
}

/// Writes every file of the fin study into `dir` and returns their paths.
pub fn write_fin(r: &FinResult, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    for (name, table) in [
        ("states.csv", states_table(r)?),
        ("domes.csv", domes_table(&r.domes)?),
    ] {
        let csv = dir.join(name);
        table.write_csv(&csv)?;
        files.push(csv);
    }
    plot(dir, "planform", &planform_plot(r), &mut files)?;
    plot(dir, "states_profile", &profile_plot(r), &mut files)?;
    plot(dir, "energy_levels", &energy_plot(r), &mut files)?;
    let frames: Vec<StateFrame> = r
        .states
        .iter()
        .enumerate()
        .map(|(k, s)| StateFrame {
            time: k as f64,
            u: &s.u,
        })
        .collect();
    if !frames.is_empty() {
        files.push(write_states_pvd(
            &r.sheet,
            dir,
            "states",
            &frames,
            usize::MAX,
        )?);
    }
    let summary = dir.join("summary.json");
    write_json_pretty(&summary, &FinSummary::of(r))?;
    files.push(summary);
    Ok(files)
}
