//! The sweep on a one-dome fin (span and root chord 40 mm, one bistable row, mesh 2.4) over
//! UC = 20 and 30 mm: 30 mm leaves no cell inside the outline, an invalid design that is
//! recorded without a solve. Finished designs are kept and skipped on a rerun (a row cut off
//! by a kill is dropped), a directory of another sweep is refused, and the two shards of the
//! sweep merge to the designs of the whole run.

mod common;

use manta_testkit::ScratchDir;
use std::path::Path;

use manta_studies::sweep::{
    merge_dirs, optimum, run_sweep, write_sweep, DesignStatus, OptimumBy, Shard, SweepParam,
    SweepSpec, CSV_FILE, META_FILE,
};
use manta_studies::StudyError;

fn temp_dir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("sweep-test-{tag}"))
}

fn spec() -> SweepSpec {
    let base = common::one_dome_fin();
    SweepSpec {
        params: vec![
            SweepParam::parse("uc=20,30").unwrap(),
            SweepParam::parse("h1=5.5").unwrap(),
        ],
        ..SweepSpec::paper(base)
    }
}

fn run(spec: &SweepSpec, dir: &Path, shard: Shard) -> manta_studies::sweep::SweepRun {
    let mut heard = Vec::new();
    let r = run_sweep(spec, dir, shard, 1, &mut |done, failed, total| {
        heard.push((done, failed, total))
    })
    .unwrap();
    assert_eq!(
        heard.last().map(|h| h.0),
        heard.last().map(|h| h.2),
        "{heard:?}"
    );
    r
}

#[test]
fn a_sweep_keeps_its_designs_resumes_and_its_shards_merge_to_the_whole() {
    let spec = spec();
    let whole = temp_dir("whole");
    let first = run(&spec, &whole, Shard::default());
    assert_eq!((first.computed, first.resumed), (2, 0));
    let [ok, invalid] = &first.records[..] else {
        panic!("two designs: {:?}", first.records)
    };
    assert_eq!(ok.values, vec![20.0, 5.5]);
    assert_eq!(ok.status, DesignStatus::Ok, "{}", ok.reason);
    assert_eq!(ok.domes, 1);
    // the all-active state of the one dome: inverted and stable after venting
    assert!(ok.fully_multistable && ok.not_inverted.is_empty(), "{ok:?}");
    let (f, fd) = (ok.f_literal.unwrap(), ok.f_distance.unwrap());
    // P1 and P2 stay far below the targets 0.15 RS and 0.3 RS (RS = 160 mm): both forms agree
    assert!(
        (f - fd).abs() < 1e-12 && f > 0.3 && f < 0.45,
        "F {f}, F_distance {fd}"
    );
    assert_eq!(invalid.status, DesignStatus::Invalid);
    assert!(invalid.reason.contains("cell = 30"), "{}", invalid.reason);
    assert_eq!(
        optimum(&first.records, OptimumBy::Distance).map(|b| b.values.clone()),
        Some(vec![20.0, 5.5])
    );
    let summary = write_sweep(&spec, &first, OptimumBy::Distance, &whole).unwrap();
    assert_eq!(summary["optimum"]["uc_mm"], 20.0);
    assert_eq!(summary["designs"][1]["status"], "invalid");
    assert!(whole.join("map.png").exists() && whole.join("sweep_sorted.csv").exists());

    // a killed run leaves a partial row: it is dropped and the finished designs are kept
    let csv = whole.join(CSV_FILE);
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text.push_str("20,5.5,ok,tr");
    std::fs::write(&csv, text).unwrap();
    let again = run(&spec, &whole, Shard::default());
    assert_eq!((again.computed, again.resumed), (0, 2));
    assert_eq!(again.records, first.records);

    let mut other = spec.clone();
    other.base.mesh_size = 2.0;
    let refused = run_sweep(&other, &whole, Shard::default(), 1, &mut |_, _, _| {});
    assert!(
        matches!(&refused, Err(StudyError::Invalid(m)) if m.contains("other parameters")),
        "{refused:?}"
    );

    let parts: Vec<ScratchDir> = (0..2).map(|i| temp_dir(&format!("shard{i}"))).collect();
    for (i, dir) in parts.iter().enumerate() {
        let part = run(&spec, dir, Shard { index: i, count: 2 });
        assert_eq!((part.records.len(), part.other_shards), (1, 1));
    }
    let dirs: Vec<&Path> = parts.iter().map(ScratchDir::path).collect();
    let (merged_spec, merged) = merge_dirs(&dirs).unwrap();
    assert_eq!(merged_spec, spec);
    assert_eq!(merged.records.len(), 2);
    for (a, b) in merged.records.iter().zip(&first.records) {
        // the same design computed twice: the same numbers to the last bit, wall time aside
        assert_eq!(
            (&a.values, a.status, a.f_literal, a.p1_mm),
            (&b.values, b.status, b.f_literal, b.p1_mm)
        );
    }
    let odd = temp_dir("odd");
    std::fs::write(odd.join(META_FILE), serde_json::to_string(&other).unwrap()).unwrap();
    let refused = merge_dirs(&[dirs[0], &odd]);
    assert!(
        matches!(&refused, Err(StudyError::Invalid(m)) if m.contains("another sweep")),
        "{:?}",
        refused.err()
    );
    assert!(merge_dirs(&[Path::new("/nonexistent-sweep")]).is_err());
    for d in parts.iter().chain([&whole, &odd]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_bad_fixed_field_is_refused_before_any_design() {
    let mut s = spec();
    s.base.mesh_size = 0.0;
    let dir = temp_dir("bad");
    let e = run_sweep(&s, &dir, Shard::default(), 1, &mut |_, _, _| {}).unwrap_err();
    assert!(e.to_string().contains("mesh-size = 0"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
