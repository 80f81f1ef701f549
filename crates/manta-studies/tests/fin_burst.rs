//! The fin burst (`manta fin burst`) on the two-dome fin: about the flat set point the pulse
//! snaps the metastable dome, the fin rings at its lowest frequency and comes back; in water
//! the added mass lowers that frequency and the drag and added mass shrink the stroke, with
//! the energy audit closing in both media.

mod common;

use manta_studies::fin::burst::{build, lock, run_burst};
use manta_studies::fin::{FinBurst, FinBurstOptions};
use manta_studies::protocols::{Liquid, Medium};

fn burst(medium: Medium) -> FinBurst {
    let design = common::two_dome_fin();
    let opts = FinBurstOptions {
        medium,
        ..FinBurstOptions::default()
    };
    let mut fin = build(&design, &opts).unwrap();
    let set_point = lock(&mut fin, &opts).unwrap();
    assert!(set_point.stable && set_point.inverted == [false, false]);
    let b = run_burst(&design, &mut fin, set_point, &opts, &|_| {}).unwrap();
    println!(
        "{}: inversion {:?} kPa, pulse {:.2} kPa, f1 {:.3} Hz (air {:.3}), added mass ratio \
         {:.2}, tip amplitude {:.3} mm ({:.4} RS), P1 {:.3} mm, ringing {:?} Hz, most inverted \
         {}, returns {}, balance {:.2e}, dissipated {:.4} mJ, {} steps, {:.1} s",
        b.medium,
        b.metastable_inversion_pressure_kpa,
        b.pulse_pressure_kpa,
        b.first_frequency_hz,
        b.first_frequency_air_hz,
        b.added_mass_ratio,
        b.tip_amplitude_mm,
        b.tip_amplitude_rs,
        b.p1_amplitude_mm,
        b.ringing_frequency_hz,
        b.most_metastable_inverted,
        b.returns_to_set_point,
        b.energy_balance_error,
        b.dissipated_mj,
        b.steps,
        b.wall_s
    );
    assert!(b.failure.is_none(), "{:?}", b.failure);
    b
}

#[test]
fn a_flat_burst_snaps_the_metastable_dome_and_returns_in_air_and_in_water() {
    let air = burst(Medium::Air);
    let water = burst(Medium::Water(Liquid::default()));
    for b in [&air, &water] {
        // the pulse is 1.5 x the pressure at which the metastable dome snaps: it snaps
        assert_eq!(b.most_metastable_inverted, 1, "{}", b.medium);
        assert!(b.returns_to_set_point, "{}", b.medium);
        assert_eq!(b.rest_inverted.as_deref(), Some(&[false, false][..]));
        assert!(b.tip_amplitude_mm > 1.0, "{}", b.tip_amplitude_mm);
        assert!(b.energy_balance_error < 1e-2, "{}", b.energy_balance_error);
        assert_eq!(b.pulse_pressure_kpa, air.pulse_pressure_kpa);
    }
    assert_eq!(air.added_mass_ratio, 0.0);
    assert_eq!(air.first_frequency_hz, air.first_frequency_air_hz);
    // a 0.75 mm TPU sheet carries many times its own mass of water (strip theory)
    assert!(water.added_mass_ratio > 5.0, "{}", water.added_mass_ratio);
    let ratio = water.first_frequency_hz / air.first_frequency_hz;
    assert!(
        ratio < 1.0 / (1.0 + water.added_mass_ratio).sqrt() * 1.5 && ratio < 0.5,
        "frequency ratio {ratio}"
    );
    assert_eq!(water.first_frequency_air_hz, air.first_frequency_hz);
    // the same valve timing in both media
    assert_eq!(water.pulse_times_s[..3], air.pulse_times_s[..3]);
    assert!(water.tip_amplitude_mm < air.tip_amplitude_mm);
    // the ringing after the vent is the lowest mode's, in either medium
    for b in [&air, &water] {
        let f = b.ringing_frequency_hz.expect("a ringing frequency");
        assert!(
            (f / b.first_frequency_hz - 1.0).abs() < 0.05,
            "{}: ringing {f} Hz against f1 {}",
            b.medium,
            b.first_frequency_hz
        );
    }
}

#[test]
fn a_fin_without_metastable_rows_has_nothing_to_burst() {
    let design = common::one_dome_fin();
    let e = build(&design, &FinBurstOptions::default())
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("rows") && e.contains("metastable"), "{e}");
}

#[test]
fn in_water_under_gravity_the_material_and_the_chamber_air_are_buoyed() {
    use manta_model::Load;
    let design = manta_studies::fin::FinDesign {
        gravity: true,
        ..common::two_dome_fin()
    };
    let opts = FinBurstOptions {
        medium: Medium::Water(Liquid::default()),
        ..FinBurstOptions::default()
    };
    let fin = build(&design, &opts).unwrap();
    let model = &fin.sheet.model;
    let accelerations: Vec<f64> = model
        .loads
        .iter()
        .filter_map(|l| match l {
            Load::Gravity { acceleration, .. } => Some(acceleration[2]),
            _ => None,
        })
        .collect();
    // the weight, and the material's buoyancy as a gravity of -rho_l / rho_s g
    let ratio = 1e-9 / design.density;
    assert_eq!(accelerations.len(), 2);
    let g = -accelerations[0];
    assert!((g - 9806.65).abs() < 1e-9, "{g}");
    assert!((accelerations[1] - ratio * g).abs() < 1e-12 * g);
    let lift: f64 = model
        .loads
        .iter()
        .filter_map(|l| match l {
            Load::NodalForce { force, .. } => Some(force[2]),
            _ => None,
        })
        .sum();
    let chambers: f64 = (0..fin.sheet.mesh.cavities.len())
        .map(|k| fin.sheet.mesh.cavity_volume(k))
        .sum();
    let expected = 1e-9 * g * chambers;
    let weight = model.lumped_mass().iter().step_by(3).sum::<f64>() * g;
    println!(
        "chamber air {chambers:.0} mm^3 lifts {lift:.4e} N (expected {expected:.4e}); the sheet \
         weighs {weight:.4e} N, buoyed by {:.4e} N",
        ratio * weight
    );
    assert!((lift - expected).abs() < 1e-12 * expected);
    // in air: no buoyancy
    let dry = build(&design, &FinBurstOptions::default()).unwrap();
    assert_eq!(dry.sheet.model.loads.len(), 1);
}
