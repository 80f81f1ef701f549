//! Loads of a surrounding liquid (`manta_dynamics::fluid`) on a clamped circular plate:
//! a uniform added mass lowers every bending frequency by `sqrt(m / (m + m_a))`, and the
//! quadratic drag decays mode 1 as a quadratically damped oscillator does,
//! `1/A_{k+1} - 1/A_k = (8/3) c_q / m_q` per cycle with `c_q = ½ ρ C_D Σ A_a |φ_a·n_a|³` and
//! `m_q = φᵀ M φ`; its dissipation closes the energy audit.

mod common;

use common::{clamped_plate, peaks, DENSITY, THICKNESS};
use manta_dynamics::{
    integrate_with_forces, natural_frequencies, with_added_mass, DynamicOptions, History,
    LoadFactorLoading, Mass, ModeOptions, Observation, QuadraticDrag, Scheme, ViscousForce,
    WettedSurface,
};
use manta_model::ShellModel;
use manta_solvers::Problem;

fn surface(model: &ShellModel) -> WettedSurface {
    WettedSurface {
        nodes: model.mesh.nodes.clone(),
        triangles: model.mesh.triangles.clone(),
    }
}

fn frequencies(model: &mut ShellModel, mass: &Mass, k: usize) -> Vec<f64> {
    let n = model.num_dofs();
    natural_frequencies(model, mass, &vec![0.0; n], 0.0, k, &ModeOptions::default())
        .unwrap()
        .iter()
        .map(|m| m.frequency_hz)
        .collect()
}

#[test]
fn a_uniform_added_mass_lowers_the_bending_frequencies_by_the_mass_ratio() {
    let mut model = clamped_plate(1.6);
    let lumped = model.lumped_mass();
    let air = frequencies(&mut model, &Mass::Lumped(lumped.clone()), 3);
    // three times the plate's own mass per area: every bending frequency halves
    let mu = 3.0 * DENSITY * THICKNESS;
    let n = model.num_dofs();
    let water = with_added_mass(
        &lumped,
        model.pattern(),
        &surface(&model),
        &vec![0.0; n],
        &|_| mu,
    )
    .unwrap();
    let wet = frequencies(&mut model, &water, 3);
    for (a, w) in air.iter().zip(&wet) {
        let ratio = w / a;
        println!("air {a:.3} Hz, wet {w:.3} Hz, ratio {ratio:.7} (exact 0.5)");
        assert!((ratio - 0.5).abs() < 1e-5, "ratio {ratio}");
    }
}

/// `c_q / m_q` of mode `phi` under drag `drag` with mass `mass` on a flat plate (n = z).
fn modal_drag_ratio(drag: &QuadraticDrag, mass: &Mass, phi: &[f64], fixed: &[bool]) -> f64 {
    let normals = drag.surface.nodal_normals(&vec![0.0; phi.len()]);
    let c: f64 = normals
        .iter()
        .enumerate()
        .map(|(a, nrm)| nrm[2].abs() * phi[3 * a + 2].abs().powi(3))
        .sum::<f64>()
        * 0.5
        * drag.density
        * drag.drag_coefficient;
    c / mass.quadratic(phi, Some(fixed))
}

#[test]
fn quadratic_drag_decays_mode_one_as_the_modal_oscillator_and_closes_the_audit() {
    let mut model = clamped_plate(2.2);
    let n = model.num_dofs();
    let fixed = model.fixed_dofs().unwrap().to_vec();
    let mass = Mass::Lumped(model.lumped_mass());
    let modes = natural_frequencies(
        &mut model,
        &mass,
        &vec![0.0; n],
        0.0,
        1,
        &ModeOptions::default(),
    )
    .unwrap();
    let period = 1.0 / modes[0].frequency_hz;
    let peak = modes[0].shape.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let phi: Vec<f64> = modes[0].shape.iter().map(|v| v / peak).collect();
    // 5 % of the thickness: linear enough that the stiffness stays the small-motion one
    let amplitude = 0.01;
    let u0: Vec<f64> = phi.iter().map(|v| amplitude * v).collect();
    let drag = QuadraticDrag {
        surface: surface(&model),
        density: 1.0e-9,
        drag_coefficient: 40.0,
    };
    let kappa = 8.0 / 3.0 * modal_drag_ratio(&drag, &mass, &phi, &fixed);
    let opts = DynamicOptions {
        scheme: Scheme::EnergyConsistent,
        end_time: 6.2 * period,
        step: period / 80.0,
        ..DynamicOptions::default()
    };
    let mut mphi = vec![0.0; n];
    mass.apply(&phi, &mut mphi, Some(&fixed));
    let mq = mass.quadratic(&phi, Some(&fixed));
    let mut q = Vec::new();
    let forces: Vec<Box<dyn ViscousForce<ShellModel>>> = vec![Box::new(drag)];
    let res = integrate_with_forces(
        &mut model,
        &LoadFactorLoading(History::Constant { value: 0.0 }),
        &mass,
        (&u0, &vec![0.0; n], 0.0),
        &opts,
        forces,
        &mut |s| {
            q.push(s.u.iter().zip(&mphi).map(|(a, b)| a * b).sum::<f64>() / mq);
            Observation::Continue
        },
    )
    .unwrap();
    assert!(res.failure.is_none(), "{:?}", res.failure);
    let peaks = peaks(&q);
    assert!(peaks.len() >= 5, "{} peaks", peaks.len());
    let k = peaks.len() - 1;
    let measured = (1.0 / peaks[k] - 1.0 / peaks[0]) / k as f64;
    let err = measured / kappa - 1.0;
    println!(
        "1/A grows by {measured:.4} per cycle against (8/3) c_q/m_q = {kappa:.4} /mm \
         ({err:+.2e}); amplitude {:.4} -> {:.4} mm over {k} cycles",
        peaks[0], peaks[k]
    );
    // the decay is real (more than a third of the amplitude) and as the oscillator's
    assert!(peaks[k] < 0.67 * peaks[0], "{peaks:?}");
    assert!(err.abs() < 0.01, "relative error {err:+.3e}");
    let e = res.audit.current;
    println!(
        "dissipated {:.4e} mJ (drag {:.4e}), T + U {:.4e} mJ, balance error {:.2e}",
        e.dissipated,
        res.viscous_dissipated,
        e.kinetic + e.strain,
        res.audit.max_relative_error()
    );
    assert!(res.viscous_dissipated > 0.5 * (e.kinetic + e.strain));
    assert!(res.audit.max_relative_error() < 1e-6);
}
