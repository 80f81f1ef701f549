//! The fin study on a narrow two-dome fin with a slanted trailing edge (mesh 1.6): its grid,
//! the as-made state and the one-row activation through the physical path (inflate, hold,
//! vent), and the criterion of the all-active state computed from its P1 and P2.

use manta_studies::fin::{criterion, run, write_fin, FinDesign, FinOptions};
use manta_testkit::ScratchDir;

fn narrow_fin() -> FinDesign {
    FinDesign {
        outline: vec![[0.0, 0.0], [30.0, 0.0], [26.0, 60.0], [0.0, 60.0]],
        cell: 22.0,
        rows: 1,
        bistable_rows: 1,
        mesh_size: 1.6,
        ..FinDesign::default()
    }
}

#[test]
fn the_narrow_fin_has_one_row_of_two_zones() {
    let d = narrow_fin();
    d.validate().unwrap();
    let domes = d.domes();
    assert_eq!(domes.len(), 2);
    // zone 1 at the root (h1), zone 2 outboard (h2 = h1 + 1)
    assert_eq!((domes[0].zone, domes[0].height), (1, 5.5));
    assert_eq!((domes[1].zone, domes[1].height), (2, 6.5));
    assert_eq!(d.robot_span(), 2.0 * 60.0 + 80.0);
}

#[test]
fn activating_the_row_inverts_its_domes_and_f_follows_from_p1_p2() {
    let d = narrow_fin();
    let r = run(&d, &FinOptions::default(), &[], &mut |_, _, _| Ok(())).unwrap();
    for s in &r.states {
        println!(
            "rows {:?}: inversions {:?}, inverted {:?}, P1 {:.3} P2 {:.3} tip {:.3} mm, \
             {:.3} mJ, stable {} ({} negative pivots), failures {:?}, {:.1} s",
            s.active_rows,
            s.inversions,
            s.inverted,
            s.p1_mm,
            s.p2_mm,
            s.tip_mm,
            s.strain_energy_mj,
            s.stable,
            s.negative_pivots,
            s.failures,
            s.wall_s
        );
    }
    println!("F {:?} / {:?}, {} DOFs", r.f_literal, r.f_distance, r.dofs);
    assert_eq!(r.states.len(), 2);
    let (flat, active) = (&r.states[0], &r.states[1]);
    assert!(flat.active_rows.is_empty() && flat.stable && flat.as_intended);
    assert_eq!(flat.inverted, vec![false, false]);
    assert_eq!((flat.p1_mm, flat.p2_mm), (0.0, 0.0));
    assert!(
        flat.strain_energy_mj.abs() < 1e-12,
        "{}",
        flat.strain_energy_mj
    );
    assert_eq!(active.active_rows, vec![1]);
    assert!(active.failures.is_empty(), "{:?}", active.failures);
    // both domes of the row invert under the pressure, each once
    let mut inverted: Vec<usize> = active.inversions.iter().map(|x| x.0).collect();
    inverted.sort_unstable();
    assert_eq!(inverted, vec![0, 1]);
    assert!(active.stable, "{} negative pivots", active.negative_pivots);
    // both domes stay inverted after venting: the intended state, fully multistable (mesh
    // 1.6, 4314 DOFs: inversions at 70.8 and 85.1 kPa; P1 9.88, P2 26.20, tip 28.58 mm,
    // 78.6 mJ; at mesh 1.2, 8019 DOFs: 67.2 and 83.3 kPa, P1 10.14, P2 29.08, tip 29.60 mm,
    // 73.8 mJ. At mesh 2.4 the outboard dome snapped back instead: too coarse for the state)
    assert_eq!(active.inverted, vec![true, true]);
    assert!(active.as_intended && r.fully_multistable);
    assert!((8.0..12.0).contains(&active.p1_mm), "{}", active.p1_mm);
    assert!((22.0..32.0).contains(&active.p2_mm), "{}", active.p2_mm);
    assert!(active.strain_energy_mj > 0.0);
    // an inverted dome bends its sheet: the tip moves out of the plane
    assert!(active.tip_mm.abs() > 1.0, "{}", active.tip_mm);
    let (f, fd) = criterion(d.robot_span(), active.p1_mm, active.p2_mm);
    assert_eq!((r.f_literal, r.f_distance), (Some(f), Some(fd)));
    let dir = ScratchDir::new("fin-test");
    let files = write_fin(&r, &dir).unwrap();
    for name in [
        "states.csv",
        "domes.csv",
        "planform.png",
        "summary.json",
        "states.pvd",
    ] {
        assert!(files.iter().any(|f| f.ends_with(name)), "{name} missing");
    }
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    for key in [
        "\"F\"",
        "\"F_distance\"",
        "\"fully_multistable\"",
        "\"p1_mm\"",
        "\"rs_mm\"",
    ] {
        assert!(summary.contains(key), "{key} missing from summary.json");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The subsets computed at the same time on two threads (each on its own sheet) give the same
/// states, to the last bit, as one after the other on one thread, and every state is handed
/// to the caller once.
#[test]
fn subsets_on_two_threads_give_the_states_of_one_thread() {
    // one dome: the states need not be those of a real fin to be the same
    let d = FinDesign {
        outline: vec![[0.0, 0.0], [30.0, 0.0], [30.0, 30.0], [0.0, 30.0]],
        ..narrow_fin()
    };
    assert_eq!(d.domes().len(), 1);
    let solve = |jobs: usize| {
        let mut heard = Vec::new();
        let opts = FinOptions {
            jobs,
            ..FinOptions::default()
        };
        let r = run(&d, &opts, &[], &mut |s, done, total| {
            heard.push((s.active_rows.clone(), done, total));
            Ok(())
        })
        .unwrap();
        heard.sort();
        (r, heard)
    };
    let ((one, heard_one), (two, heard_two)) = (solve(1), solve(2));
    assert_eq!(heard_one, vec![(vec![], 1, 2), (vec![1], 2, 2)]);
    let mut rows: Vec<_> = heard_two.iter().map(|h| h.0.clone()).collect();
    rows.sort();
    assert_eq!(rows, vec![vec![], vec![1]]);
    for (a, b) in one.states.iter().zip(&two.states) {
        assert_eq!(a.active_rows, b.active_rows);
        assert_eq!(a.inversions, b.inversions);
        assert_eq!(a.inverted, b.inverted);
        assert_eq!(a.u, b.u, "rows {:?}", a.active_rows);
        assert_eq!(
            (a.p1_mm, a.p2_mm, a.tip_mm, a.strain_energy_mj),
            (b.p1_mm, b.p2_mm, b.tip_mm, b.strain_energy_mj)
        );
    }
    assert_eq!(one.states.len(), 2);
    assert_eq!(
        (one.f_literal, one.f_distance),
        (two.f_literal, two.f_distance)
    );
}

/// Gravity (the fin horizontal, g along -z): the as-made fin is not its rest state; the empty
/// subset is the sagged equilibrium, below the plane at P2 and lower at P2 than at P1 (the
/// root is clamped), and stable.
#[test]
fn under_gravity_the_as_made_fin_sags() {
    let d = FinDesign {
        gravity: true,
        ..narrow_fin()
    };
    let opts = FinOptions {
        subsets: vec![vec![]],
        ..FinOptions::default()
    };
    let r = run(&d, &opts, &[], &mut |_, _, _| Ok(())).unwrap();
    let s = &r.states[0];
    println!(
        "gravity: P1 {:.4} P2 {:.4} tip {:.4} mm, {:.4e} mJ, stable {}, failures {:?}",
        s.p1_mm, s.p2_mm, s.tip_mm, s.strain_energy_mj, s.stable, s.failures
    );
    assert!(s.stable && s.failures.is_empty());
    assert!(
        s.p2_mm < 0.0 && s.p2_mm < s.p1_mm,
        "P1 {} P2 {}",
        s.p1_mm,
        s.p2_mm
    );
    assert!(s.strain_energy_mj > 0.0);
    assert_eq!(s.inverted, vec![false, false]);
}
