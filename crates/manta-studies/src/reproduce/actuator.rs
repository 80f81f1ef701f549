//! Fig. 2c–e: the combined actuator locked at its flat and curved set points and burst about
//! each by the metastable row.

use std::path::Path;
use std::time::Instant;

use super::section::{Comparison, Section, Verdict};
use crate::actuator::{self, write_actuator, ActuatorDesign, ActuatorOptions, SetPointRun};
use crate::StudyError;

/// Runs the paper's actuator at `mesh_size` into `dir`.
pub fn run(
    dir: &Path,
    mesh_size: f64,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Section, StudyError> {
    let start = Instant::now();
    let design = ActuatorDesign {
        mesh_size,
        ..ActuatorDesign::default()
    };
    let opts = ActuatorOptions::default();
    let r = actuator::run(&design, &opts, progress)?;
    write_actuator(&r, opts.burst.schedule.damping_ratio, dir)?;
    let mut comparisons: Vec<Comparison> = r.runs.iter().flat_map(lines).collect();
    comparisons.extend(r.failures.iter().map(|f| {
        Comparison::new(
            "set point",
            "reached",
            format!("failed: {f}"),
            Verdict::Differ,
            "",
        )
    }));
    if let [flat, curved] = &r.runs[..] {
        comparisons.push(Comparison::new(
            "burst amplitude, curved over flat",
            "smaller about the curved state (fin: 0.05 RS against 0.1 RS)",
            format!("{:.2}", curved.burst_amplitude_mm / flat.burst_amplitude_mm),
            Verdict::of(curved.burst_amplitude_mm < flat.burst_amplitude_mm),
            "the paper's ratio 0.5 is for the fin (Fig. 4c), not this actuator",
        ));
    }
    Ok(Section {
        name: String::new(),
        figure: "Fig. 2c–e".into(),
        title: "Combined actuator: shape locking and bursting".into(),
        setup: format!(
            "2 x 5 strip of 22 mm cells, root clamped; bistable row H1 = 6.5 (3 cells), \
             H2 = 7.5 mm (2 at the tip), metastable row H3 = 3.15 mm, own inlets; curved set \
             point by quasi-static inflation, hold and vent; burst: pulse to 1.5 x the \
             metastable row's inversion pressure, generalized-alpha, 2 % damping \
             (mass-proportional and Kelvin–Voigt); mesh {mesh_size} mm"
        ),
        comparisons,
        plots: vec![
            "actuator/tip_time.png".into(),
            "actuator/burst_path.png".into(),
            "actuator/states_side.png".into(),
        ],
        wall_s: start.elapsed().as_secs_f64(),
        key: serde_json::Value::Null,
    })
}

fn lines(run: &SetPointRun) -> Vec<Comparison> {
    let name = run.name;
    let locked = run.set_point.inverted.iter().filter(|&&i| i).count();
    let set_point = Comparison::new(
        &format!("{name} set point"),
        if name == "flat" {
            "flat, stress free"
        } else {
            "curved, locked by the inverted bistable row"
        },
        format!(
            "tip {:.2} mm, {locked} domes inverted, {}",
            run.tip_displacement_mm,
            if run.set_point.stable {
                "certified stable"
            } else {
                "not certified"
            }
        ),
        Verdict::of(run.set_point.stable && (name == "flat") == (locked == 0)),
        "",
    );
    let burst = Comparison::new(
        &format!("burst about the {name} set point"),
        "the metastable domes snap through and the tip oscillates (plot only)",
        format!(
            "{} of 5 metastable domes inverted, tip amplitude {:.2} mm peak to peak",
            run.most_inverted, run.burst_amplitude_mm
        ),
        Verdict::of(run.most_inverted > 0),
        "",
    );
    let back = Comparison::new(
        &format!("return to the {name} set point"),
        "returns to the locked shape once the metastable actuator resets",
        match run.return_error_mm {
            Some(e) => format!(
                "{}: rest tip {e:+.2e} mm from the set point, every dome as before: {}",
                if run.returns_to_set_point {
                    "returns"
                } else {
                    "does not return"
                },
                run.final_inverted.as_deref() == Some(&run.set_point.inverted[..])
            ),
            None => format!("no rest state ({})", run.failure.as_deref().unwrap_or("-")),
        },
        Verdict::of(run.returns_to_set_point),
        "",
    );
    vec![set_point, burst, back]
}
