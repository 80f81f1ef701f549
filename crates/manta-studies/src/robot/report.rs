//! Files of the robot: `robot.csv` (every pair of states), a front view of the robot in the
//! pair of largest ratio (PNG/SVG), both fins of that pair for ParaView (`robot.vtu`) and
//! `summary.json`.

use std::path::{Path, PathBuf};

use manta_output::{LinePlot, Series, SeriesStyle, SurfaceFrame};
use serde::Serialize;

use super::pairs::{RobotPair, RobotResult};
use crate::fin::report::leading_edge_nodes;
use crate::fin::FinState;
use crate::sheet_report::write_plot_pair;
use crate::StudyError;

/// The JSON summary.
#[derive(Serialize)]
pub struct RobotSummary<'a> {
    pub pairs: &'a [RobotPair],
    /// The largest `A_L / A_R` and its pair.
    pub max_ratio: Option<f64>,
    pub max_pair: Option<&'a RobotPair>,
    /// The paper's largest ratio.
    pub paper_max_ratio: f64,
    /// Pairs within the manta's 1.7 ± 0.6.
    pub manta_like_pairs: usize,
    pub left_out: &'a [String],
    pub rs_mm: f64,
    pub wall_s: f64,
}

impl<'a> RobotSummary<'a> {
    pub fn of(r: &'a RobotResult) -> Self {
        let max_pair = r.max_pair.map(|k| &r.pairs[k]);
        RobotSummary {
            pairs: &r.pairs,
            max_ratio: max_pair.and_then(|p| p.ratio),
            max_pair,
            paper_max_ratio: 4.7,
            manta_like_pairs: r.pairs.iter().filter(|p| p.manta_like).count(),
            left_out: &r.left_out,
            rs_mm: r.fin.design.robot_span(),
            wall_s: r.fin.wall_s,
        }
    }
}

fn rows_text(rows: &[usize]) -> String {
    if rows.is_empty() {
        return "none".into();
    }
    let r: Vec<String> = rows.iter().map(|k| k.to_string()).collect();
    r.join("+")
}

fn write_pairs_csv(r: &RobotResult, path: &Path) -> Result<(), StudyError> {
    let f = |v: f64| manta_output::format_f64(v);
    let rows: Vec<Vec<String>> = r
        .pairs
        .iter()
        .map(|p| {
            vec![
                rows_text(&p.left_active_rows),
                rows_text(&p.right_active_rows),
                f(p.a_left_mm),
                f(p.a_right_mm),
                p.ratio.map_or(String::new(), f),
                p.manta_like.to_string(),
            ]
        })
        .collect();
    let columns = [
        "left_active_rows",
        "right_active_rows",
        "a_left_mm",
        "a_right_mm",
        "ratio",
        "manta_like",
    ];
    manta_output::write_rows(path, &columns, &rows)?;
    Ok(())
}

fn state<'a>(r: &'a RobotResult, rows: &[usize]) -> &'a FinState {
    r.fin
        .states
        .iter()
        .find(|s| s.active_rows == rows)
        .expect("a pair is made of the fin's states")
}

/// `y` of a fin point on the robot: the right fin starts at half the body width, the left one
/// is its mirror image.
fn robot_y(y: f64, half_body: f64, left: bool) -> f64 {
    if left {
        -(half_body + y)
    } else {
        half_body + y
    }
}

fn front_view(r: &RobotResult, pair: &RobotPair) -> LinePlot {
    let nodes = &r.fin.sheet.mesh.mesh.nodes;
    let le = leading_edge_nodes(&r.fin);
    let half_body = 0.5 * r.fin.design.body_width;
    let edge = |s: &FinState, left: bool| -> Vec<(f64, f64)> {
        le.iter()
            .map(|&k| {
                let y = robot_y(nodes[k][1] + s.u[3 * k + 1], half_body, left);
                (y, nodes[k][2] + s.u[3 * k + 2])
            })
            .collect()
    };
    let (l, rt) = (
        state(r, &pair.left_active_rows),
        state(r, &pair.right_active_rows),
    );
    LinePlot {
        title: format!(
            "robot seen from the front: A_L / A_R = {:.2} (left rows {}, right rows {})",
            pair.ratio.unwrap_or(f64::NAN),
            rows_text(&pair.left_active_rows),
            rows_text(&pair.right_active_rows)
        ),
        x_label: "y, across the robot [mm]".into(),
        y_label: "z [mm]".into(),
        series: vec![
            Series {
                label: format!("left fin, A_L = {:.2} mm", pair.a_left_mm),
                points: edge(l, true),
                style: SeriesStyle::Solid,
            },
            Series {
                label: format!("right fin, A_R = {:.2} mm", pair.a_right_mm),
                points: edge(rt, false),
                style: SeriesStyle::Solid,
            },
            Series {
                label: "body".into(),
                points: vec![(-half_body, 0.0), (half_body, 0.0)],
                style: SeriesStyle::Dashed,
            },
        ],
        ..LinePlot::default()
    }
}

/// Both fins of `pair` as one surface (the left one mirrored, its triangles turned so that
/// both face up), with the displacement and which fin (0 left, 1 right) per triangle.
fn write_robot_vtu(r: &RobotResult, pair: &RobotPair, path: &Path) -> Result<(), StudyError> {
    let mesh = &r.fin.sheet.mesh.mesh;
    let n = mesh.nodes.len();
    let half_body = 0.5 * r.fin.design.body_width;
    let mut nodes = Vec::with_capacity(2 * n);
    let mut disp = Vec::with_capacity(2 * n);
    for (left, s) in [
        (true, state(r, &pair.left_active_rows)),
        (false, state(r, &pair.right_active_rows)),
    ] {
        let mirror = if left { -1.0 } else { 1.0 };
        for (k, x) in mesh.nodes.iter().enumerate() {
            let d = [s.u[3 * k], mirror * s.u[3 * k + 1], s.u[3 * k + 2]];
            let y = robot_y(x[1] + s.u[3 * k + 1], half_body, left);
            nodes.push([x[0] + d[0], y, x[2] + d[2]]);
            disp.push(d);
        }
    }
    let mut triangles: Vec<[usize; 3]> =
        mesh.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    triangles.extend(
        mesh.triangles
            .iter()
            .map(|t| [t[0] + n, t[1] + n, t[2] + n]),
    );
    let side: Vec<f64> = (0..triangles.len())
        .map(|k| f64::from(u8::from(k >= mesh.triangles.len())))
        .collect();
    manta_output::write_vtu(
        path,
        &SurfaceFrame {
            nodes: &nodes,
            triangles: &triangles,
            point_vectors: vec![("displacement_mm", &disp)],
            point_scalars: vec![],
            cell_scalars: vec![("fin_left0_right1", &side)],
        },
    )?;
    Ok(())
}

/// Writes the robot's files into `dir` and returns their paths.
pub fn write_robot(r: &RobotResult, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    let csv = dir.join("robot.csv");
    write_pairs_csv(r, &csv)?;
    files.push(csv);
    let vtu = dir.join("robot.vtu");
    if let Some(pair) = r.max_pair.map(|k| &r.pairs[k]) {
        write_plot_pair(dir, "robot_front", &front_view(r, pair), &mut files)?;
        write_robot_vtu(r, pair, &vtu)?;
        files.push(vtu);
    } else {
        // the directory is resumable: no picture of an earlier run's pair may stay behind
        for stale in [
            vtu,
            dir.join("robot_front.png"),
            dir.join("robot_front.svg"),
        ] {
            if stale.exists() {
                std::fs::remove_file(stale)?;
            }
        }
    }
    let summary = dir.join("robot_summary.json");
    manta_output::write_json_pretty(&summary, &RobotSummary::of(r))?;
    files.push(summary);
    Ok(files)
}
