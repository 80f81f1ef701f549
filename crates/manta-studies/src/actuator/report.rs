//! Files of the actuator study: `burst_<set point>.csv` (the time history), `set_points.csv`,
//! PNG/SVG plots (tip displacement and pulse pressure over time, the tip's path in the `x–z`
//! plane, side views of the set points and rest states), ParaView series
//! (`burst_<set point>.pvd`, `states.pvd`) and `summary.json`.

use std::path::{Path, PathBuf};

use manta_output::{write_json_pretty, LinePlot, Series, SeriesStyle, Table};
use serde::Serialize;

use super::study::{ActuatorResult, SetPointRun};
use crate::sheet_report::{write_plot_pair as plot, write_states_pvd, StateFrame};
use crate::StudyError;

/// The JSON summary.
#[derive(Serialize)]
pub struct ActuatorSummary<'a> {
    pub bistable_heights_mm: &'a [f64],
    pub metastable_heights_mm: &'a [f64],
    pub set_points: &'a [SetPointRun],
    /// Largest energy balance error of the bursts.
    pub energy_balance_error: f64,
    pub notes: &'a [String],
    pub failures: &'a [String],
    pub damping_ratio: f64,
    pub nodes: usize,
    pub dofs: usize,
    pub factorizations: u64,
    pub mesh_size_mm: f64,
    pub wall_s: f64,
}

impl<'a> ActuatorSummary<'a> {
    pub fn of(r: &'a ActuatorResult, damping_ratio: f64) -> Self {
        ActuatorSummary {
            bistable_heights_mm: &r.design.bistable_heights,
            metastable_heights_mm: &r.design.metastable_heights,
            set_points: &r.runs,
            energy_balance_error: r
                .runs
                .iter()
                .map(|s| s.energy_balance_error)
                .fold(0.0, f64::max),
            notes: &r.notes,
            failures: &r.failures,
            damping_ratio,
            nodes: r.sheet.model.num_nodes(),
            dofs: r.dofs,
            factorizations: r.factorizations,
            mesh_size_mm: r.design.mesh_size,
            wall_s: r.wall_s,
        }
    }
}

fn inverted_in(domes: &[bool]) -> usize {
    domes.iter().filter(|&&i| i).count()
}

/// The time history of a burst (domes `0..cells` are the bistable row's).
fn history_table(run: &SetPointRun, cells: usize) -> Result<Table, StudyError> {
    let mut table = Table::new(&[
        "time_s",
        "pressure_kPa",
        "tip_displacement_mm",
        "tip_x_mm",
        "tip_z_mm",
        "inverted_bistable",
        "inverted_metastable",
        "kinetic_mJ",
        "strain_mJ",
        "external_work_mJ",
        "dissipated_mJ",
        "balance_mJ",
    ]);
    for s in &run.run.samples {
        let e = &s.energy;
        table.push(vec![
            s.time_s,
            s.pressures_kpa[0],
            s.probes[0],
            s.probes[1],
            s.probes[2],
            inverted_in(&s.inverted[..cells]) as f64,
            inverted_in(&s.inverted[cells..]) as f64,
            e.kinetic,
            e.strain,
            e.external_work,
            e.dissipated,
            e.balance,
        ])?;
    }
    Ok(table)
}

fn set_points_table(r: &ActuatorResult) -> Result<Table, StudyError> {
    let domes = r.design.cells() * 2;
    let mut columns: Vec<String> = [
        "set_point",
        "state",
        "tip_displacement_mm",
        "curvature_per_mm",
        "strain_energy_mJ",
        "stable",
        "negative_pivots",
    ]
    .map(String::from)
    .to_vec();
    columns.extend((0..domes).map(|d| format!("inverted_dome{}", d + 1)));
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(&names);
    for (k, run) in r.runs.iter().enumerate() {
        for (which, state) in [(0.0, Some(&run.set_point)), (1.0, run.rest.as_ref())] {
            let Some(s) = state else { continue };
            let mut row = vec![
                k as f64,
                which,
                s.tip_displacement_mm,
                s.curvature_per_mm,
                s.strain_energy_mj,
                f64::from(u8::from(s.stable)),
                s.negative_pivots as f64,
            ];
            row.extend(s.inverted.iter().map(|&i| f64::from(u8::from(i))));
            table.push(row)?;
        }
    }
    Ok(table)
}

fn time_plots(r: &ActuatorResult, dir: &Path, files: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    let series = |run: &SetPointRun, f: &dyn Fn(usize) -> (f64, f64)| Series {
        label: format!("{} set point", run.name),
        points: (0..run.run.samples.len()).map(f).collect(),
        style: SeriesStyle::Solid,
    };
    let tip = LinePlot {
        title: "burst: tip displacement over time".into(),
        x_label: "time [s]".into(),
        y_label: "tip displacement [mm]".into(),
        series: r
            .runs
            .iter()
            .map(|run| {
                series(run, &|k| {
                    (run.run.samples[k].time_s, run.run.samples[k].probes[0])
                })
            })
            .collect(),
        ..LinePlot::default()
    };
    plot(dir, "tip_time", &tip, files)?;
    let pressure = LinePlot {
        title: "burst: metastable row pressure over time".into(),
        x_label: "time [s]".into(),
        y_label: "gauge pressure [kPa]".into(),
        series: r
            .runs
            .iter()
            .map(|run| {
                series(run, &|k| {
                    let s = &run.run.samples[k];
                    (s.time_s, s.pressures_kpa[0])
                })
            })
            .collect(),
        ..LinePlot::default()
    };
    plot(dir, "pressure_time", &pressure, files)?;
    let path = LinePlot {
        title: "burst path: the tip in the x-z plane".into(),
        x_label: "tip x [mm]".into(),
        y_label: "tip z [mm]".into(),
        series: r
            .runs
            .iter()
            .map(|run| {
                series(run, &|k| {
                    (run.run.samples[k].probes[1], run.run.samples[k].probes[2])
                })
            })
            .collect(),
        ..LinePlot::default()
    };
    plot(dir, "burst_path", &path, files)
}

fn side_plot(r: &ActuatorResult, dir: &Path, files: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    let mut side = LinePlot {
        title: "set points and rest states: side view of the long edge y = -UC/2".into(),
        x_label: "x [mm]".into(),
        y_label: "z [mm]".into(),
        ..LinePlot::default()
    };
    for run in &r.runs {
        side.series.push(Series {
            label: format!("{} set point", run.name),
            points: r.frame.edge_profile(&run.set_point.u),
            style: SeriesStyle::Solid,
        });
        if let Some(rest) = &run.rest {
            side.series.push(Series {
                label: format!("{}: rest after the burst", run.name),
                points: r.frame.edge_profile(&rest.u),
                style: SeriesStyle::Dashed,
            });
        }
    }
    plot(dir, "states_side", &side, files)
}

/// Writes every file of the actuator study into `dir` and returns their paths.
pub fn write_actuator(
    r: &ActuatorResult,
    damping_ratio: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    for run in &r.runs {
        let csv = dir.join(format!("burst_{}.csv", run.name));
        history_table(run, r.design.cells())?.write_csv(&csv)?;
        files.push(csv);
        let frames: Vec<StateFrame> = run
            .run
            .frames
            .iter()
            .map(|(t, u)| StateFrame { time: *t, u })
            .collect();
        let name = format!("burst_{}", run.name);
        files.push(write_states_pvd(&r.sheet, dir, &name, &frames, usize::MAX)?);
    }
    let csv = dir.join("set_points.csv");
    set_points_table(r)?.write_csv(&csv)?;
    files.push(csv);
    if !r.runs.is_empty() {
        time_plots(r, dir, &mut files)?;
        side_plot(r, dir, &mut files)?;
    }
    let states: Vec<StateFrame> = r
        .runs
        .iter()
        .flat_map(|run| std::iter::once(&run.set_point).chain(run.rest.as_ref()))
        .enumerate()
        .map(|(k, s)| StateFrame {
            time: k as f64,
            u: &s.u,
        })
        .collect();
    if !states.is_empty() {
        files.push(write_states_pvd(
            &r.sheet,
            dir,
            "states",
            &states,
            usize::MAX,
        )?);
    }
    let summary = dir.join("summary.json");
    write_json_pretty(&summary, &ActuatorSummary::of(r, damping_ratio))?;
    files.push(summary);
    Ok(files)
}
