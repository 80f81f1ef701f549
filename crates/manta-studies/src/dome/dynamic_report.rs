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
use super::dynamic::{DynamicDomeResult, Protocol, Sample};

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
    let mut files = vec![write_history_csv(r, out)?];
    for (plot, name) in plots(r, cell) {
        let p = out.join(name);
        write_plot(&plot, &p, None)?;
        files.push(p);
    }
    files.push(write_animation(r, out)?);
    Ok(files)
}

/// Writes `history.csv`, one row per step of `r`, and returns its path.
fn write_history_csv(r: &DynamicDomeResult, out: &Path) -> Result<PathBuf, OutputError> {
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
    Ok(csv)
}

/// A default-styled series named `label` through `points`.
fn line(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.into(),
        points,
        style: SeriesStyle::default(),
    }
}

/// A series named `label` of `value` per sample against the time in ms.
fn against_time(r: &DynamicDomeResult, label: &str, value: impl Fn(&Sample) -> f64) -> Series {
    line(
        label,
        r.history
            .iter()
            .map(|s| (1e3 * s.time_s, value(s)))
            .collect(),
    )
}

/// The plots of `r` with their file names, in the order they are written: apex, pressure and
/// energy against time, and pressure against apex for the quasi-static protocol.
fn plots(r: &DynamicDomeResult, cell: &DomeCell) -> Vec<(LinePlot, &'static str)> {
    let apex = LinePlot {
        title: format!("apex displacement, h = {} mm", cell.height),
        x_label: "time [ms]".into(),
        y_label: "apex displacement (down) [mm]".into(),
        series: vec![against_time(r, "apex", |s| s.apex_displacement_mm)],
        hlines: vec![(cell.height, "sheet plane".into())],
        ..LinePlot::default()
    };
    let pressure = LinePlot {
        title: "chamber pressure".into(),
        x_label: "time [ms]".into(),
        y_label: "pressure [kPa]".into(),
        series: vec![against_time(r, "pressure", |s| s.pressure_kpa)],
        ..LinePlot::default()
    };
    let energy = LinePlot {
        title: "energy audit".into(),
        x_label: "time [ms]".into(),
        y_label: "energy [mJ]".into(),
        series: vec![
            against_time(r, "kinetic", |s| s.energy.kinetic),
            against_time(r, "strain", |s| s.energy.strain),
            against_time(r, "work of pressure", |s| s.energy.external_work),
            against_time(r, "dissipated", |s| s.energy.dissipated),
            against_time(r, "balance", |s| s.energy.balance),
        ],
        ..LinePlot::default()
    };
    let mut plots = vec![
        (apex, "apex.png"),
        (pressure, "pressure.png"),
        (energy, "energy.png"),
    ];
    if r.protocol == Protocol::QuasiStatic {
        plots.push((pressure_apex_plot(r), "pressure_apex.png"));
    }
    plots
}

/// The quasi-static path: pressure against apex displacement, with the static inversion
/// pressure (when known) as a reference line.
fn pressure_apex_plot(r: &DynamicDomeResult) -> LinePlot {
    LinePlot {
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
    }
}

/// Writes the animation of the deformed mid-surface (`dome_dynamic.pvd` and its frames) and
/// returns the `.pvd` path.
fn write_animation(r: &DynamicDomeResult, out: &Path) -> Result<PathBuf, OutputError> {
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
    pvd.finish()
}
