//! Writes demo plots for eyeballing:
//! `cargo run -p manta-output --example plot_demo [OUT_DIR]` (default `/tmp`) ->
//! `manta_plot_demo.png/.svg`, `manta_plot_log_demo.png`, `manta_map_demo.png/.svg`.

use std::path::PathBuf;

use manta_output::{
    write_map, write_plot, IsoLine, LinePlot, MapCell, MapPlot, OutputError, Series, SeriesStyle,
};

fn main() -> Result<(), OutputError> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp".into()));

    // Load-deflection curve with a limit point: stable / unstable branches.
    let curve: Vec<(f64, f64)> = (0..=120)
        .map(|i| {
            let d = i as f64 * 0.05; // tip deflection [mm]
            (d, 0.9 * d - 0.3 * d * d + 0.028 * d * d * d)
        })
        .collect();
    let pick = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        curve
            .iter()
            .copied()
            .filter(|p| p.0 >= lo - 1e-9 && p.0 <= hi + 1e-9)
            .collect()
    };
    let (stable, unstable, stable2) = (pick(0.0, 2.0), pick(2.0, 5.0), pick(5.0, 6.0));
    let experiment: Vec<(f64, f64)> = (0..=12)
        .map(|i| {
            let d = i as f64 * 0.5;
            let p = 0.9 * d - 0.3 * d * d + 0.028 * d * d * d + 0.03 * ((i * 7 % 5) as f64 - 2.0);
            (d, if i == 5 { f64::NAN } else { p })
        })
        .collect();
    let plot = LinePlot {
        title: "Soft finger: pressure vs tip deflection".into(),
        x_label: "tip deflection [mm]".into(),
        y_label: "pressure [MPa]".into(),
        series: vec![
            Series {
                label: "FE stable".into(),
                points: stable,
                style: SeriesStyle::Solid,
            },
            Series {
                label: "FE unstable".into(),
                points: unstable,
                style: SeriesStyle::Dashed,
            },
            Series {
                label: "FE stable (after snap)".into(),
                points: stable2,
                style: SeriesStyle::Solid,
            },
            Series {
                label: "experiment".into(),
                points: experiment,
                style: SeriesStyle::Markers,
            },
        ],
        hlines: vec![(0.8, "burst 0.8 MPa".into())],
        vlines: vec![(2.0, "limit point".into())],
        log_x: false,
        log_y: false,
    };
    write_plot(
        &plot,
        &dir.join("manta_plot_demo.png"),
        Some(&dir.join("manta_plot_demo.svg")),
    )?;

    let conv = LinePlot {
        title: "Mesh convergence".into(),
        x_label: "element size [mm]".into(),
        y_label: "tip error [mm]".into(),
        series: vec![
            Series {
                label: "T3 shell".into(),
                points: (0..8)
                    .map(|k| {
                        let h = 2f64.powi(-k);
                        (h, 0.3 * h * h)
                    })
                    .collect(),
                style: SeriesStyle::SolidWithMarkers,
            },
            Series {
                label: "T6 shell".into(),
                points: (0..8)
                    .map(|k| {
                        let h = 2f64.powi(-k);
                        (h, 0.05 * h.powi(3))
                    })
                    .collect(),
                style: SeriesStyle::SolidWithMarkers,
            },
        ],
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    write_plot(&conv, &dir.join("manta_plot_log_demo.png"), None)?;

    let mut cells = Vec::new();
    for i in 0..10 {
        for j in 0..8 {
            let t = 0.5 + 0.25 * i as f64; // wall thickness [mm]
            let p = 0.05 + 0.1 * j as f64; // pressure [MPa]
            let s = p / (t * t);
            let category = if s < 0.3 {
                0
            } else if s < 1.0 {
                1
            } else {
                2
            };
            cells.push(MapCell {
                x: t,
                y: p,
                w: 0.25,
                h: 0.1,
                category,
                text: Some(format!("{s:.2}")),
            });
        }
    }
    let iso = |c: f64| IsoLine {
        label: format!("p/t² = {c} MPa/mm²"),
        points: (0..=60)
            .map(|k| {
                let t = 0.375 + k as f64 * 0.04;
                (t, c * t * t)
            })
            .filter(|q| q.1 <= 0.8)
            .collect(),
    };
    let map = MapPlot {
        title: "Sweep classification".into(),
        x_label: "wall thickness [mm]".into(),
        y_label: "pressure [MPa]".into(),
        cells,
        categories: vec![
            ("stable".into(), (86, 180, 233)),
            ("snap-through".into(), (230, 159, 0)),
            ("burst".into(), (213, 94, 0)),
        ],
        iso_lines: vec![iso(0.3), iso(1.0)],
    };
    write_map(
        &map,
        &dir.join("manta_map_demo.png"),
        Some(&dir.join("manta_map_demo.svg")),
    )?;
    println!("wrote demo plots to {}", dir.display());
    Ok(())
}
