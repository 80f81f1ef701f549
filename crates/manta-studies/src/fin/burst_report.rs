//! Files of the fin burst: `burst.csv` (the time history), `tip_time` (tip and P1 over time),
//! `pressure_time`, `edge_paths` (the trailing-edge points in the spanwise–vertical plane, a
//! front view; the paper's Fig. 4c) as PNG/SVG, ParaView series (`burst.pvd` the motion,
//! `states.pvd` the set point and the rest state) and `burst_summary.json`.

use std::path::{Path, PathBuf};

use manta_output::{write_json_pretty, LinePlot, Series, SeriesStyle, Table};

use super::burst::{BurstFin, FinBurst};
use crate::sheet_report::{write_plot_pair as plot, write_states_pvd, StateFrame};
use crate::StudyError;

fn history_table(b: &FinBurst) -> Result<Table, StudyError> {
    let mut columns: Vec<String> = [
        "time_s",
        "pressure_kPa",
        "tip_mm",
        "p1_mm",
        "inverted_domes",
        "kinetic_mJ",
        "strain_mJ",
        "external_work_mJ",
        "dissipated_mJ",
        "balance_mJ",
    ]
    .map(String::from)
    .to_vec();
    for k in 0..b.edge_points_mm.len() {
        columns.push(format!("edge{}_y_mm", k + 1));
        columns.push(format!("edge{}_z_mm", k + 1));
    }
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(&names);
    for s in &b.run.samples {
        let e = &s.energy;
        let mut row = vec![
            s.time_s,
            s.pressures_kpa.first().copied().unwrap_or(0.0),
            s.probes[0],
            s.probes[1],
            s.inverted.iter().filter(|&&i| i).count() as f64,
            e.kinetic,
            e.strain,
            e.external_work,
            e.dissipated,
            e.balance,
        ];
        row.extend_from_slice(&s.probes[2..]);
        table.push(row)?;
    }
    Ok(table)
}

fn label(b: &FinBurst) -> String {
    format!("{} set point in {}", b.set_point, b.medium)
}

fn plots(b: &FinBurst, dir: &Path, files: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    let samples = &b.run.samples;
    let over_time = |k: usize| samples.iter().map(|s| (s.time_s, s.probes[k])).collect();
    let tip = LinePlot {
        title: format!("fin burst ({}): vertical displacement", label(b)),
        x_label: "time [s]".into(),
        y_label: "vertical displacement [mm]".into(),
        series: vec![
            Series {
                label: "tip".into(),
                points: over_time(0),
                style: SeriesStyle::Solid,
            },
            Series {
                label: "P1".into(),
                points: over_time(1),
                style: SeriesStyle::Dashed,
            },
        ],
        ..LinePlot::default()
    };
    plot(dir, "tip_time", &tip, files)?;
    let pressure = LinePlot {
        title: format!("fin burst ({}): metastable rows' pressure", label(b)),
        x_label: "time [s]".into(),
        y_label: "gauge pressure [kPa]".into(),
        series: vec![Series {
            label: "metastable inlets".into(),
            points: samples
                .iter()
                .map(|s| (s.time_s, s.pressures_kpa.first().copied().unwrap_or(0.0)))
                .collect(),
            style: SeriesStyle::Solid,
        }],
        ..LinePlot::default()
    };
    plot(dir, "pressure_time", &pressure, files)?;
    let edges = LinePlot {
        title: format!("fin burst ({}): trailing-edge paths, front view", label(b)),
        x_label: "spanwise position y [mm]".into(),
        y_label: "vertical position z [mm]".into(),
        series: b
            .edge_points_mm
            .iter()
            .enumerate()
            .map(|(k, p)| Series {
                label: format!("trailing edge at y = {:.0} mm", p[0]),
                points: samples
                    .iter()
                    .map(|s| (s.probes[2 + 2 * k], s.probes[3 + 2 * k]))
                    .collect(),
                style: SeriesStyle::Solid,
            })
            .collect(),
        ..LinePlot::default()
    };
    plot(dir, "edge_paths", &edges, files)
}

/// Writes every file of the fin burst into `dir` and returns their paths.
pub fn write_fin_burst(
    b: &FinBurst,
    fin: &BurstFin,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let _phase = manta_linalg::phases::enter(manta_linalg::Phase::Output);
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let csv = dir.join("burst.csv");
    history_table(b)?.write_csv(&csv)?;
    files.push(csv);
    if !b.run.samples.is_empty() {
        plots(b, dir, &mut files)?;
    }
    let frames: Vec<StateFrame> = b
        .run
        .frames
        .iter()
        .map(|(t, u)| StateFrame { time: *t, u })
        .collect();
    files.push(write_states_pvd(
        &fin.sheet,
        dir,
        "burst",
        &frames,
        usize::MAX,
    )?);
    let mut states = vec![StateFrame {
        time: 0.0,
        u: &b.set_point_state.u,
    }];
    if let Some(rest) = &b.run.rest {
        states.push(StateFrame {
            time: 1.0,
            u: &rest.u,
        });
    }
    files.push(write_states_pvd(
        &fin.sheet,
        dir,
        "states",
        &states,
        usize::MAX,
    )?);
    let summary = dir.join("burst_summary.json");
    write_json_pretty(&summary, b)?;
    files.push(summary);
    Ok(files)
}
