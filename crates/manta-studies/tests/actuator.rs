//! The combined actuator on a coarse 2 x 1 strip (one bistable and one metastable cell).

use manta_dynamics::Scheme;
use manta_studies::actuator::{run, ActuatorDesign, ActuatorOptions, SetPoint};
use manta_studies::protocols::BurstOptions;

fn strip() -> ActuatorDesign {
    ActuatorDesign {
        bistable_heights: vec![6.5],
        metastable_heights: vec![3.15],
        mesh_size: 2.4,
        ..ActuatorDesign::default()
    }
}

#[test]
fn a_burst_about_the_flat_set_point_inverts_the_metastable_dome_and_returns() {
    let mut opts = ActuatorOptions {
        set_points: vec![SetPoint::Flat],
        ..ActuatorOptions::default()
    };
    let r = run(&strip(), &opts, &|_| ()).unwrap();
    let b = &r.runs[0];
    assert_eq!(b.set_point.inverted, vec![false, false]);
    assert!(b.set_point.stable && b.set_point.tip_displacement_mm.abs() < 1e-9);
    // measured at mesh 2.4: critical 29.16 kPa (the first critical point of the pressure
    // path, the reference of an earlier build), 1 dome inverted, amplitude 11.37 mm
    let critical = b.metastable_inversion_pressure_kpa.unwrap();
    assert!((20.0..40.0).contains(&critical), "critical {critical} kPa");
    assert!((b.pulse_pressure_kpa / critical - 1.5).abs() < 1e-12);
    assert_eq!(b.most_inverted, 1, "the metastable dome snaps through");
    assert!(
        b.burst_amplitude_mm > 3.0,
        "amplitude {}",
        b.burst_amplitude_mm
    );
    assert!(b.failure.is_none(), "{:?}", b.failure);
    let rest = b.rest.as_ref().unwrap();
    assert!(
        rest.stable && b.returns_to_set_point,
        "rest {:?}",
        rest.inverted
    );
    // generalized-alpha's numerical dissipation of high frequencies is part of the balance
    // (measured 2.6e-3)
    assert!(b.energy_balance_error < 1e-2, "{}", b.energy_balance_error);
    // the history samples every step and ends after the ring-down
    let last = b.run.samples.last().unwrap();
    assert!((last.time_s - b.pulse_times_s[3]).abs() < 1e-12);
    assert_eq!(last.pressures_kpa[0], 0.0);

    // the energy-consistent scheme: the work of the chamber pressures, the strain and kinetic
    // energy and the dissipation balance to the Newton tolerance; the same burst
    opts.burst.schedule.scheme = Scheme::EnergyConsistent;
    let exact = run(&strip(), &opts, &|_| ()).unwrap();
    let e = &exact.runs[0];
    assert!(e.energy_balance_error < 1e-5, "{}", e.energy_balance_error);
    let rel = (b.burst_amplitude_mm / e.burst_amplitude_mm - 1.0).abs();
    assert!(
        rel < 2e-2,
        "{} {}",
        b.burst_amplitude_mm,
        e.burst_amplitude_mm
    );
    assert_eq!(b.final_inverted, e.final_inverted);
}

#[test]
fn a_pulse_below_the_critical_pressure_inverts_nothing() {
    let opts = ActuatorOptions {
        set_points: vec![SetPoint::Flat],
        burst: BurstOptions {
            pulse_pressure_kpa: Some(10.0),
            ..BurstOptions::default()
        },
        ..ActuatorOptions::default()
    };
    let r = run(&strip(), &opts, &|_| ()).unwrap();
    let b = &r.runs[0];
    assert_eq!(b.most_inverted, 0);
    assert!(b.returns_to_set_point);
    assert!(
        b.burst_amplitude_mm < 3.0,
        "amplitude {}",
        b.burst_amplitude_mm
    );
}

#[test]
fn a_bistable_row_that_does_not_lock_is_said_so() {
    // measured: one 5.0 mm cell beside a 3.15 mm one, mesh 2.4, inverts under pressure and
    // snaps back at 3.8 kPa while venting (a 6.5 mm cell there stays inverted, at -3.46 mm)
    let opts = ActuatorOptions {
        set_points: vec![SetPoint::Curved],
        ..ActuatorOptions::default()
    };
    let design = ActuatorDesign {
        bistable_heights: vec![5.0],
        ..strip()
    };
    let r = run(&design, &opts, &|_| ()).unwrap();
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    let b = &r.runs[0];
    assert_eq!(b.set_point.inverted, vec![false, false]);
    assert!(
        r.notes.iter().any(|n| n.contains("did not lock")),
        "{:?}",
        r.notes
    );
}

#[test]
fn bad_actuator_input_names_the_field() {
    let mut d = strip();
    d.metastable_heights = vec![3.15, 3.15];
    let e = run(&d, &ActuatorOptions::default(), &|_| ())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("metastable heights") && e.contains("2 cells"),
        "{e}"
    );
    let opts = ActuatorOptions {
        set_points: Vec::new(),
        ..ActuatorOptions::default()
    };
    let e = run(&strip(), &opts, &|_| ()).err().unwrap().to_string();
    assert!(e.contains("set points"), "{e}");
    let opts = ActuatorOptions {
        burst: BurstOptions {
            pulse_factor: f64::NAN,
            ..BurstOptions::default()
        },
        ..ActuatorOptions::default()
    };
    let e = run(&strip(), &opts, &|_| ()).err().unwrap().to_string();
    assert!(e.contains("pulse factor"), "{e}");
}

/// The two set points locked and burst at the same time, each on its own thread and sheet,
/// give what they give one after the other on one thread, to the last bit, in set-point order.
#[test]
fn set_points_on_two_threads_give_the_runs_of_one_thread() {
    let solve = |jobs: usize| {
        let opts = ActuatorOptions {
            set_points: vec![SetPoint::Curved, SetPoint::Flat],
            burst: BurstOptions {
                pulse_pressure_kpa: Some(10.0),
                ..BurstOptions::default()
            },
            jobs,
            ..ActuatorOptions::default()
        };
        run(&strip(), &opts, &|_| ()).unwrap()
    };
    let (one, two) = (solve(1), solve(2));
    assert!(one.failures.is_empty(), "{:?}", one.failures);
    assert_eq!((one.runs.len(), two.runs.len()), (2, 2));
    assert_eq!(one.notes, two.notes);
    for (a, b) in one.runs.iter().zip(&two.runs) {
        assert_eq!(a.set_point.inverted, b.set_point.inverted);
        assert_eq!(a.set_point.u, b.set_point.u);
        assert_eq!(a.burst_amplitude_mm, b.burst_amplitude_mm);
        assert_eq!(a.final_inverted, b.final_inverted);
        assert_eq!(a.energy_balance_error, b.energy_balance_error);
        assert_eq!(a.run.samples.len(), b.run.samples.len());
    }
    // the curved set point first, as asked: its bistable dome is inverted
    assert_eq!(one.runs[0].set_point.inverted, vec![true, false]);
    assert_eq!(one.runs[1].set_point.inverted, vec![false, false]);
}
