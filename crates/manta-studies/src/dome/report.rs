//! Result files of a dome study for people and post-processing tools:
//!
//! * `indentation_curve.csv`: `displacement_mm,force_N,strain_energy_mJ,negative_pivots,stable`
//!   (`stable` is `1` when the tangent stiffness has no negative pivot, `0` otherwise, `NaN`
//!   when the pivots were not counted);
//! * `indentation_curve.png` / `.svg`: force vs apex displacement, stable parts solid, unstable
//!   parts dashed, markers at the peak, the minimum and the zero-force crossings;
//! * `energy.png` / `.svg`: strain energy vs apex displacement;
//! * `deformation.pvd` (+ `deformation_NNNN.vtu`): about 20 states along the path, deformed
//!   nodes with the point vector `displacement_mm`;
//! * `summary.json`: the [`DomeSummary`];
//! * with the pneumatic test ([`write_pneumatic`]): `pneumatic_pv.csv`
//!   (`stage,pressure_kPa,volume_mm3,apex_displacement_mm,negative_pivots`, stage 0 = pressure
//!   control, 1 = volume control, 2 = vent) and `pneumatic_pv.png` / `.svg`.

use std::path::{Path, PathBuf};

use manta_output::{
    write_json_pretty, write_plot, LinePlot, PvdSeries, Series, SeriesStyle, SurfaceFrame, Table,
};
use serde::Serialize;

use super::cell::DomeCell;
use super::indentation::{CurvePoint, IndentationResult};
use super::pneumatic::PneumaticResult;
use crate::StudyError;

/// Number of states written to `deformation.pvd` (fewer when the path is shorter).
pub const PVD_FRAMES: usize = 20;

/// Results of the pneumatic inversion test that go into the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PneumaticSummary {
    /// Cavity (gauge) pressure at which the dome inverts (kPa).
    #[serde(rename = "inversion_pressure_kPa")]
    pub inversion_pressure_kpa: Option<f64>,
    /// State the dome ends in after the chamber is vented (e.g. `"inverted"` / `"reverted"`).
    pub vented_final_state: Option<String>,
    /// Kind of the first critical point under pressure control (`"limit-point"`,
    /// `"bifurcation"`, ...), where the inversion pressure was taken.
    pub inversion_kind: Option<String>,
    /// Largest pressure on the volume-controlled p–V curve (kPa): the limit point of the
    /// symmetric path. Equal to `inversion_pressure_kPa` when that is a limit point (a check
    /// of both controls); above it when an asymmetric bifurcation comes first.
    #[serde(rename = "pv_max_pressure_kPa")]
    pub pv_max_pressure_kpa: Option<f64>,
    /// What each stage did (pressure, snap, volume, vent, certify), in order: how the vented
    /// state was reached and why a value may be missing.
    pub pneumatic_stages: Vec<super::pneumatic::StageNote>,
}

impl PneumaticSummary {
    pub fn from_result(result: &PneumaticResult) -> Self {
        PneumaticSummary {
            inversion_pressure_kpa: result.inversion_pressure_kpa.and_then(finite),
            vented_final_state: result.vented_final_state.and_then(|s| {
                serde_json::to_value(s)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
            }),
            inversion_kind: result
                .first_critical_kind
                .map(|k| super::pneumatic::kind_name(k).to_string()),
            pv_max_pressure_kpa: result.max_pressure_on_pv_kpa.and_then(finite),
            pneumatic_stages: result.stages.clone(),
        }
    }
}

/// The summary of a dome study (`summary.json`, `manta dome --json`). Absent or non-finite
/// values are `null`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DomeSummary {
    /// `"monostable"`, `"metastable"` or `"bistable"`; `"inconclusive"` when the path stopped
    /// early without a stable inverted state (see `termination`).
    pub classification: String,
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: Option<f64>,
    pub peak_displacement_mm: Option<f64>,
    #[serde(rename = "min_force_N")]
    pub min_force_n: Option<f64>,
    pub min_force_displacement_mm: Option<f64>,
    /// Apex displacements where the indenter force changes sign, in path order.
    pub zero_crossings_mm: Vec<f64>,
    /// The released inverted zero-force state exists and is stable.
    pub inverted_state_stable: bool,
    #[serde(rename = "energy_barrier_mJ")]
    pub energy_barrier_mj: Option<f64>,
    #[serde(rename = "inverted_energy_mJ")]
    pub inverted_energy_mj: Option<f64>,
    /// Only with the pneumatic test: `inversion_pressure_kPa`, `vented_final_state`.
    #[serde(flatten)]
    pub pneumatic: Option<PneumaticSummary>,
    pub nodes: usize,
    pub dofs: usize,
    pub newton_iterations: usize,
    pub wall_s: Option<f64>,
    /// Why the path ended (`"completed"` when the final depth was reached).
    pub termination: String,
    /// The path reached its final depth (the typed end of the stable path).
    #[serde(skip)]
    pub reached_final_depth: bool,
    pub min_angle_deg: Option<f64>,
    /// The input parameters (same names as the `[dome]` table of a scenario file).
    pub input: DomeCell,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl DomeSummary {
    /// Summary of an indentation result (no pneumatic part).
    pub fn from_indentation(result: &IndentationResult, cell: &DomeCell) -> Self {
        let f = &result.features;
        DomeSummary {
            classification: result.classification.as_str().to_string(),
            peak_force_n: f.peak.and_then(|p| finite(p.1)),
            peak_displacement_mm: f.peak.and_then(|p| finite(p.0)),
            min_force_n: f.minimum.and_then(|p| finite(p.1)),
            min_force_displacement_mm: f.minimum.and_then(|p| finite(p.0)),
            zero_crossings_mm: f
                .zero_crossings
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect(),
            inverted_state_stable: result.inverted.as_ref().is_some_and(|s| s.stable),
            energy_barrier_mj: result.energy_barrier_mj.and_then(finite),
            inverted_energy_mj: result.inverted.as_ref().and_then(|s| finite(s.energy_mj)),
            pneumatic: None,
            nodes: result.nodes,
            dofs: result.dofs,
            newton_iterations: result.newton_iterations,
            wall_s: finite(result.wall_s),
            termination: result.termination.clone(),
            reached_final_depth: result.path_end.completed(),
            min_angle_deg: finite(result.min_angle_deg),
            input: cell.clone(),
        }
    }

    /// True when the indentation path reached its final depth.
    pub fn completed(&self) -> bool {
        self.reached_final_depth
    }
}

/// Writes `summary.json` into `out_dir`.
pub fn write_summary(summary: &DomeSummary, out_dir: &Path) -> Result<PathBuf, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(out_dir)?;
    let path = out_dir.join("summary.json");
    write_json_pretty(&path, summary)?;
    Ok(path)
}

/// Stability of a curve point: `Some(true)` without negative pivots.
fn stable(p: &CurvePoint) -> Option<bool> {
    p.negative_pivots.map(|n| n == 0)
}

/// Indices of about `count` states evenly spread over `0..n` (first and last included).
fn frame_indices(n: usize, count: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    if n <= count {
        return (0..n).collect();
    }
    let mut out: Vec<usize> = (0..count)
        .map(|k| ((k as f64) * (n - 1) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// Points of a plot series.
type Points = Vec<(f64, f64)>;

/// Force–displacement points split into a stable and an unstable series; the line of each
/// series is broken (NaN point) where the other one takes over, and each run shares its end
/// point with the next so the curve stays connected.
fn split_by_stability(curve: &[CurvePoint], jump_ends: &[usize]) -> (Points, Points) {
    let gap = (f64::NAN, f64::NAN);
    let mut solid = Vec::new();
    let mut dashed = Vec::new();
    for (k, p) in curve.iter().enumerate() {
        let xy = (p.displacement_mm, p.force_n);
        if jump_ends.contains(&k) {
            // a jump is not part of the equilibrium path: break both lines
            solid.push(gap);
            dashed.push(gap);
        }
        // points whose pivots were not counted are drawn with the stable line
        let s = stable(p).unwrap_or(true);
        let (mine, other) = if s {
            (&mut solid, &mut dashed)
        } else {
            (&mut dashed, &mut solid)
        };
        mine.push(xy);
        if k > 0 && stable(&curve[k - 1]).unwrap_or(true) != s {
            // close the other run at this point, then break it
            other.push(xy);
            other.push(gap);
        }
    }
    (solid, dashed)
}

fn curve_plot(result: &IndentationResult, cell: &DomeCell) -> LinePlot {
    let (solid, dashed) = split_by_stability(&result.curve, &result.jump_ends);
    let mut series = Vec::new();
    if !result.jump_ends.is_empty() {
        let mut jumps = Vec::new();
        for &k in &result.jump_ends {
            let (a, b) = (&result.curve[k - 1], &result.curve[k]);
            jumps.extend([
                (a.displacement_mm, a.force_n),
                (b.displacement_mm, b.force_n),
                (f64::NAN, f64::NAN),
            ]);
        }
        series.push(Series {
            label: "jump (snap-through at fixed displacement)".into(),
            points: jumps,
            style: SeriesStyle::Markers,
        });
    }
    if solid.iter().any(|p| p.0.is_finite()) {
        series.push(Series {
            label: "stable (no negative pivot)".into(),
            points: solid,
            style: SeriesStyle::Solid,
        });
    }
    if dashed.iter().any(|p| p.0.is_finite()) {
        series.push(Series {
            label: "unstable (negative pivots)".into(),
            points: dashed,
            style: SeriesStyle::Dashed,
        });
    }
    let f = &result.features;
    if let Some((d, force)) = f.peak {
        series.push(Series {
            label: format!("peak {force:.3} N at {d:.2} mm"),
            points: vec![(d, force)],
            style: SeriesStyle::Markers,
        });
    }
    if let Some((d, force)) = f.minimum {
        series.push(Series {
            label: format!("minimum {force:.3} N at {d:.2} mm"),
            points: vec![(d, force)],
            style: SeriesStyle::Markers,
        });
    }
    if !f.zero_crossings.is_empty() {
        let list: Vec<String> = f.zero_crossings.iter().map(|d| format!("{d:.2}")).collect();
        series.push(Series {
            label: format!("zero force at {} mm", list.join(", ")),
            points: f.zero_crossings.iter().map(|&d| (d, 0.0)).collect(),
            style: SeriesStyle::Markers,
        });
    }
    LinePlot {
        title: format!(
            "Dome indentation ({}): h = {} mm, t = {} mm, R = {} mm, E = {} MPa",
            result.classification.as_str(),
            cell.height,
            cell.thickness,
            cell.radius,
            cell.youngs
        ),
        x_label: "apex displacement [mm]".into(),
        y_label: "indenter force [N]".into(),
        series,
        hlines: vec![(0.0, "F = 0 N".into())],
        vlines: Vec::new(),
        log_x: false,
        log_y: false,
    }
}

fn energy_plot(result: &IndentationResult, cell: &DomeCell) -> LinePlot {
    let mut series = vec![Series {
        label: "strain energy (line broken at jumps)".into(),
        points: result
            .curve
            .iter()
            .enumerate()
            .flat_map(|(k, p)| {
                let gap = result
                    .jump_ends
                    .contains(&k)
                    .then_some((f64::NAN, f64::NAN));
                gap.into_iter()
                    .chain(std::iter::once((p.displacement_mm, p.energy_mj)))
            })
            .collect(),
        style: SeriesStyle::Solid,
    }];

    if let (Some((k, s)), Some(e)) = (result.features.barrier_crossing, result.energy_barrier_mj) {
        let c = &result.curve;
        let d = c[k].displacement_mm + s * (c[k + 1].displacement_mm - c[k].displacement_mm);
        series.push(Series {
            label: format!("energy barrier {e:.3} mJ at {d:.2} mm"),
            points: vec![(d, e)],
            style: SeriesStyle::Markers,
        });
    }
    let mut hlines = Vec::new();
    if let (None, Some(e)) = (result.features.barrier_crossing, result.energy_barrier_mj) {
        hlines.push((
            e,
            format!("energy barrier <= {e:.3} mJ (unstable state jumped over)"),
        ));
    }
    if let Some(inv) = &result.inverted {
        hlines.push((
            inv.energy_mj,
            format!(
                "released inverted state {:.3} mJ ({})",
                inv.energy_mj,
                if inv.stable { "stable" } else { "unstable" }
            ),
        ));
    }
    LinePlot {
        title: format!(
            "Dome indentation strain energy: h = {} mm, t = {} mm, R = {} mm",
            cell.height, cell.thickness, cell.radius
        ),
        x_label: "apex displacement [mm]".into(),
        y_label: "strain energy [mJ]".into(),
        series,
        hlines,
        vlines: Vec::new(),
        log_x: false,
        log_y: false,
    }
}

/// Writes the indentation result files into `out_dir` (created if needed) and returns their
/// paths (the `.vtu` frames of the PVD series are not listed).
pub fn write_indentation(
    result: &IndentationResult,
    cell: &DomeCell,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(out_dir)?;
    let mut files = Vec::new();

    // curve table
    let mut table = Table::new(&[
        "displacement_mm",
        "force_N",
        "strain_energy_mJ",
        "negative_pivots",
        "stable",
    ]);
    for p in &result.curve {
        let (pivots, stable) = match p.negative_pivots {
            Some(n) => (n as f64, if n == 0 { 1.0 } else { 0.0 }),
            None => (f64::NAN, f64::NAN),
        };
        table.push(vec![
            p.displacement_mm,
            p.force_n,
            p.energy_mj,
            pivots,
            stable,
        ])?;
    }
    let csv = out_dir.join("indentation_curve.csv");
    table.write_csv(&csv)?;
    files.push(csv);

    // plots (need at least one point)
    if !result.curve.is_empty() {
        let png = out_dir.join("indentation_curve.png");
        let svg = out_dir.join("indentation_curve.svg");
        write_plot(&curve_plot(result, cell), &png, Some(&svg))?;
        files.push(png);
        files.push(svg);
        let png = out_dir.join("energy.png");
        let svg = out_dir.join("energy.svg");
        write_plot(&energy_plot(result, cell), &png, Some(&svg))?;
        files.push(png);
        files.push(svg);
    }

    // deformation series
    let mesh = &result.mesh.mesh;
    let nn = mesh.nodes.len();
    let indices = frame_indices(result.states.len().min(result.curve.len()), PVD_FRAMES);
    let monotone = indices
        .windows(2)
        .all(|w| result.curve[w[1]].displacement_mm > result.curve[w[0]].displacement_mm);
    let part: Vec<f64> = result.mesh.part.iter().map(|&p| p as f64).collect();
    let mut pvd = PvdSeries::new(out_dir, "deformation")?;
    for (frame, &k) in indices.iter().enumerate() {
        let u = &result.states[k];
        let per_node = u.len().checked_div(nn).unwrap_or(0);
        if per_node < 3 {
            return Err(StudyError::solve(
                "output",
                format!(
                    "state {k} has {} values for {nn} nodes (expected 3 per node)",
                    u.len()
                ),
            ));
        }
        let disp: Vec<[f64; 3]> = (0..nn)
            .map(|n| {
                let b = per_node * n;
                [u[b], u[b + 1], u[b + 2]]
            })
            .collect();
        let deformed: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .zip(&disp)
            .map(|(x, d)| [x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            .collect();
        let time = if monotone {
            result.curve[k].displacement_mm
        } else {
            frame as f64
        };
        pvd.add(
            time,
            &SurfaceFrame {
                nodes: &deformed,
                triangles: &mesh.triangles,
                point_vectors: vec![("displacement_mm", &disp)],
                point_scalars: Vec::new(),
                cell_scalars: vec![("part", &part)],
            },
        )?;
    }
    files.push(pvd.finish()?);

    files.push(write_summary(
        &DomeSummary::from_indentation(result, cell),
        out_dir,
    )?);
    Ok(files)
}

/// Writes the pneumatic p–V table and plot into `out_dir` and returns their paths.
pub fn write_pneumatic(
    result: &PneumaticResult,
    cell: &DomeCell,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(out_dir)?;
    let mut files = Vec::new();
    let stages = [
        (&result.pressure_path, "pressure control"),
        (&result.pv_curve, "volume control"),
        (&result.vent_path, "vent"),
    ];
    let mut table = Table::new(&[
        "stage",
        "pressure_kPa",
        "volume_mm3",
        "apex_displacement_mm",
        "negative_pivots",
    ]);
    for (k, (path, _)) in stages.iter().enumerate() {
        for p in path.iter() {
            table.push(vec![
                k as f64,
                p.pressure_kpa,
                p.volume_mm3,
                p.apex_displacement_mm,
                p.negative_pivots.map_or(f64::NAN, |n| n as f64),
            ])?;
        }
    }
    let csv = out_dir.join("pneumatic_pv.csv");
    table.write_csv(&csv)?;
    files.push(csv);
    let styles = [
        SeriesStyle::Solid,
        SeriesStyle::SolidWithMarkers,
        SeriesStyle::Dashed,
    ];
    let mut series: Vec<Series> = stages
        .iter()
        .zip(styles)
        .filter(|((path, _), _)| !path.is_empty())
        .map(|((path, label), style)| Series {
            label: label.to_string(),
            points: path
                .iter()
                .map(|p| (p.volume_mm3, p.pressure_kpa))
                .collect(),
            style,
        })
        .collect();
    if let (Some(p), Some(first)) = (
        result.inversion_pressure_kpa,
        result
            .pressure_path
            .iter()
            .max_by(|a, b| a.pressure_kpa.total_cmp(&b.pressure_kpa)),
    ) {
        series.push(Series {
            label: format!("inversion {p:.2} kPa"),
            points: vec![(first.volume_mm3, p)],
            style: SeriesStyle::Markers,
        });
    }
    if !series.is_empty() {
        let png = out_dir.join("pneumatic_pv.png");
        let svg = out_dir.join("pneumatic_pv.svg");
        let plot = LinePlot {
            title: format!(
                "Pneumatic inversion: h = {} mm, t = {} mm, R = {} mm, E = {} MPa",
                cell.height, cell.thickness, cell.radius, cell.youngs
            ),
            x_label: "cavity volume [mm^3]".into(),
            y_label: "cavity gauge pressure [kPa]".into(),
            series,
            hlines: vec![(0.0, "p = 0 kPa".into())],
            vlines: Vec::new(),
            log_x: false,
            log_y: false,
        };
        write_plot(&plot, &png, Some(&svg))?;
        files.push(png);
        files.push(svg);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_indices_spread_evenly() {
        assert_eq!(frame_indices(0, 20), Vec::<usize>::new());
        assert_eq!(frame_indices(5, 20), vec![0, 1, 2, 3, 4]);
        let v = frame_indices(101, 20);
        assert_eq!(v.len(), 20);
        assert_eq!((v[0], v[19]), (0, 100));
        assert!(v.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn unstable_runs_are_split_and_connected() {
        let pivots = [0, 0, 1, 1, 0, 0];
        let curve: Vec<CurvePoint> = pivots
            .iter()
            .enumerate()
            .map(|(k, &n)| CurvePoint {
                displacement_mm: k as f64,
                force_n: 1.0,
                energy_mj: 0.0,
                negative_pivots: Some(n),
            })
            .collect();
        let (solid, dashed) = split_by_stability(&curve, &[]);
        let xs = |v: &[(f64, f64)]| -> Vec<f64> { v.iter().map(|p| p.0).collect() };
        // solid: 0 1 2 | gap | 4 5 ; dashed: 2 3 4 | gap
        let s = xs(&solid);
        assert_eq!(&s[..3], &[0.0, 1.0, 2.0]);
        assert!(s[3].is_nan());
        assert_eq!(&s[4..], &[4.0, 5.0]);
        let d = xs(&dashed);
        assert_eq!(&d[..3], &[2.0, 3.0, 4.0]);
        assert!(d[3].is_nan() && d.len() == 4);
    }
}
