//! Result files of the dome dynamic test ([`super::dynamic::run`]):
//!
//! * `history.csv`: `time_s, pressure_kpa, apex_displacement_mm, apex_velocity_mm_per_s, dt_s,
//!   kinetic_mJ, strain_mJ, external_work_mJ, dissipated_mJ, balance_mJ` per step;
//! * `apex.png`, `pressure.png`, `energy.png` against time (and `pressure_apex.png`, pressure
//!   against apex displacement, for the quasi-static protocol);
//! * `dome_dynamic.pvd` (+ its `.vtu` frames): the deformed mid-surface with the point vector
//!   `displacement_mm`;
//! * `summary.json`: the [`DynamicSummary`].

use std::path::{Path, PathBuf};

use manta_output::{
    write_plot, LinePlot, OutputError, PvdSeries, Series, SeriesStyle, SurfaceFrame, Table,
};
use serde::Serialize;

use super::cell::DomeCell;
use super::dynamic::{DynamicDomeResult, Protocol};

/// The JSON summary of a dynamic test: the headline numbers, the whole result (without its
/// history, frames and mesh) and the files written.
#[derive(Serialize)]
pub struct DynamicSummary<'a> {
    pub final_state: &'a str,
    pub snap_time_s: Option<f64>,
    #[serde(rename = "ringing_frequency_Hz")]
    pub ringing_frequency_hz_: Option<f64>,
    pub energy_balance_error: f64,
    pub steps: usize,
    pub wall_s: f64,
    #[serde(flatten)]
    pub result: &'a DynamicDomeResult,
    pub height_mm: f64,
    pub thickness_mm: f64,
    pub files: Vec<String>,
}

impl<'a> DynamicSummary<'a> {
    /// The summary of `result` on `cell` naming `files`.
    pub fn new(result: &'a DynamicDomeResult, cell: &DomeCell, files: Vec<String>) -> Self {
        DynamicSummary {
            final_state: &result.final_state,
            snap_time_s: result.snap_time_s,
            ringing_frequency_hz_: result.ringing_frequency_hz,
            energy_balance_error: result.energy_balance_error,
            steps: result.steps,
            wall_s: result.wall_s,
            result,
            height_mm: cell.height,
            thickness_mm: cell.thickness,
            files,
        }
    }
}

/// Writes `summary.json` into `out` (whole or not at all) and returns its text.
pub fn write_summary(summary: &DynamicSummary, out: &Path) -> Result<String, OutputError> {
    let json = manta_output::to_json_pretty(summary);
    manta_output::write_file_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(json)
}

/// Writes the time history, the plots and the animation of `r` into `out`; returns their
/// paths (the `.pvd` for the animation).
pub fn write_outputs(
    r: &DynamicDomeResult,
    cell: &DomeCell,
    out: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = Vec::new();
    let mut t = Table::new(&[
        "time_s",
        "pressure_kpa",
        "apex_displacement_mm",
        "apex_velocity_mm_per_s",
        "dt_s",
        "kinetic_mJ",
        "strain_mJ",
        "external_work_mJ",
        "dissipated_mJ",
        "balance_mJ",
    ]);
    for s in &r.history {
        t.push(vec![
            s.time_s,
            s.pressure_kpa,
            s.apex_displacement_mm,
            s.apex_velocity_mm_s,
            s.dt_s,
            s.energy.kinetic,
            s.energy.strain,
            s.energy.external_work,
            s.energy.dissipated,
            s.energy.balance,
        ])?;
    }
    let csv = out.join("history.csv");
    t.write_csv(&csv)?;
    files.push(csv);
    let ms = |x: f64| 1e3 * x;
    let line = |label: &str, pts: Vec<(f64, f64)>| Series {
        label: label.into(),
        points: pts,
        style: SeriesStyle::default(),
    };
    let apex = LinePlot {
        title: format!("apex displacement, h = {} mm", cell.height),
        x_label: "time [ms]".into(),
        y_label: "apex displacement (down) [mm]".into(),
        series: vec![line(
            "apex",
            r.history
                .iter()
                .map(|s| (ms(s.time_s), s.apex_displacement_mm))
                .collect(),
        )],
        hlines: vec![(cell.height, "sheet plane".into())],
        ..LinePlot::default()
    };
    let p = out.join("apex.png");
    write_plot(&apex, &p, None)?;
    files.push(p);
    let pressure = LinePlot {
        title: "chamber pressure".into(),
        x_label: "time [ms]".into(),
        y_label: "pressure [kPa]".into(),
        series: vec![line(
            "pressure",
            r.history
                .iter()
                .map(|s| (ms(s.time_s), s.pressure_kpa))
                .collect(),
        )],
        ..LinePlot::default()
    };
    let p = out.join("pressure.png");
    write_plot(&pressure, &p, None)?;
    files.push(p);
    let energy = LinePlot {
        title: "energy audit".into(),
        x_label: "time [ms]".into(),
        y_label: "energy [mJ]".into(),
        series: vec![
            line(
                "kinetic",
                r.history
                    .iter()
                    .map(|s| (ms(s.time_s), s.energy.kinetic))
                    .collect(),
            ),
            line(
                "strain",
                r.history
                    .iter()
                    .map(|s| (ms(s.time_s), s.energy.strain))
                    .collect(),
            ),
            line(
                "work of pressure",
                r.history
                    .iter()
                    .map(|s| (ms(s.time_s), s.energy.external_work))
                    .collect(),
            ),
            line(
                "dissipated",
                r.history
                    .iter()
                    .map(|s| (ms(s.time_s), s.energy.dissipated))
                    .collect(),
            ),
            line(
                "balance",
                r.history
                    .iter()
                    .map(|s| (ms(s.time_s), s.energy.balance))
                    .collect(),
            ),
        ],
        ..LinePlot::default()
    };
    let p = out.join("energy.png");
    write_plot(&energy, &p, None)?;
    files.push(p);
    if r.protocol == Protocol::QuasiStatic {
        let path = LinePlot {
            title: "quasi-static dynamics: pressure vs apex".into(),
            x_label: "apex displacement (down) [mm]".into(),
            y_label: "pressure [kPa]".into(),
            series: vec![line(
                "quasi-static",
                r.history
                    .iter()
                    .map(|s| (s.apex_displacement_mm, s.pressure_kpa))
                    .collect(),
            )],
            hlines: r
                .static_inversion_pressure_kpa
                .map(|p| vec![(p, "static inversion (arc-length)".into())])
                .unwrap_or_default(),
            ..LinePlot::default()
        };
        let p = out.join("pressure_apex.png");
        write_plot(&path, &p, None)?;
        files.push(p);
    }
    // animation
    let mesh = &r.mesh.mesh;
    let mut pvd = PvdSeries::new(out, "dome_dynamic")?;
    for (time, u) in &r.frames {
        let nn = mesh.nodes.len();
        let disp: Vec<[f64; 3]> = (0..nn)
            .map(|k| [u[3 * k], u[3 * k + 1], u[3 * k + 2]])
            .collect();
        let nodes: Vec<[f64; 3]> = (0..nn)
            .map(|k| {
                let x = mesh.nodes[k];
                [x[0] + disp[k][0], x[1] + disp[k][1], x[2] + disp[k][2]]
            })
            .collect();
        pvd.add(
            *time,
            &SurfaceFrame {
                nodes: &nodes,
                triangles: &mesh.triangles,
                point_vectors: vec![("displacement_mm", &disp)],
                ..SurfaceFrame::default()
            },
        )?;
    }
    files.push(pvd.finish()?);
    Ok(files)
}
