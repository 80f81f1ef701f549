//! `dome::map`: a small map finishes, writes its files, and resumes without recomputing.

use manta_testkit::ScratchDir;
use std::sync::atomic::{AtomicUsize, Ordering};

use manta_studies::dome::map::{parse_values, run_map, MapSpec, MAP_COLUMNS};

fn temp_dir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("map-test-{tag}"))
}

#[test]
fn parse_values_ranges_and_lists() {
    assert_eq!(parse_values("1:2:0.5").unwrap(), vec![1.0, 1.5, 2.0]);
    assert_eq!(parse_values("1.5:7:0.5").unwrap().len(), 12);
    assert_eq!(parse_values("0.5:1.0:0.25").unwrap(), vec![0.5, 0.75, 1.0]);
    assert_eq!(parse_values("0.1:0.3:0.1").unwrap(), vec![0.1, 0.2, 0.3]);
    assert_eq!(parse_values("1.7, 6.5").unwrap(), vec![1.7, 6.5]);
    assert_eq!(parse_values("3").unwrap(), vec![3.0]);
    for bad in [
        "1:0:0.5", "1:2:0", "1:2:-1", "1:2", "a:2:1", "1,x", "", "-1,2", "0:1:0.5",
    ] {
        assert!(parse_values(bad).is_err(), "'{bad}' should be rejected");
    }
    let e = parse_values("1:0:0.5").unwrap_err();
    assert!(e.contains("stop"), "{e}");
}

#[test]
fn small_map_finishes_and_resumes() {
    let dir = temp_dir("2x2");
    let mut spec = MapSpec::new(vec![1.7, 6.5], vec![0.75, 1.0]);
    spec.base.mesh_size = 1.6;
    let calls = AtomicUsize::new(0);
    let progress = |done: usize, total: usize| {
        assert!(done <= total && total == 4);
        calls.fetch_add(1, Ordering::SeqCst);
    };
    let r = run_map(&spec, &dir, &progress, 2).unwrap();
    assert_eq!(r.computed, 4);
    assert_eq!(r.resumed, 0);
    assert_eq!(r.points.len(), 4);
    assert_eq!(calls.load(Ordering::SeqCst), 5);
    for p in &r.points {
        eprintln!(
            "h = {} t = {} lambda = {:.2}: {} (peak {:?} N, zeros {:?}, {}, {:.1} s)",
            p.height_mm,
            p.thickness_mm,
            p.lambda,
            p.classification,
            p.peak_force_n,
            p.zero_crossings_mm,
            p.termination,
            p.wall_s
        );
        assert!([
            "monostable",
            "metastable",
            "bistable",
            "inconclusive",
            "invalid",
            "failed"
        ]
        .contains(&p.classification.as_str()));
        // a traced path says whether it reached the final depth; an untraced point does not
        let traced = !matches!(p.classification.as_str(), "invalid" | "failed");
        assert_eq!(p.path_completed.is_some(), traced, "{p:?}");
    }
    // sorted by (h, t)
    let keys: Vec<(f64, f64)> = r
        .points
        .iter()
        .map(|p| (p.height_mm, p.thickness_mm))
        .collect();
    assert_eq!(keys, vec![(1.7, 0.75), (1.7, 1.0), (6.5, 0.75), (6.5, 1.0)]);

    let csv = std::fs::read_to_string(dir.join("map.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    assert_eq!(lines[0], MAP_COLUMNS.join(","));
    let sorted = std::fs::read_to_string(dir.join("map_sorted.csv")).unwrap();
    assert_eq!(sorted.lines().count(), 5);
    assert!(sorted.lines().nth(1).unwrap().starts_with("1.7,0.75,8,22,"));
    let png = std::fs::read(dir.join("map.png")).unwrap();
    assert!(png.len() > 1000 && png.starts_with(b"\x89PNG"));
    let svg = std::fs::read_to_string(dir.join("map.svg")).unwrap();
    assert!(svg.contains("dome height h [mm]") && svg.contains("thickness t [mm]"));
    assert!(svg.contains("bistable") && svg.contains("λ = "));

    // resume: nothing recomputed, nothing deleted
    let again = run_map(&spec, &dir, &|_, _| {}, 2).unwrap();
    assert_eq!(again.computed, 0);
    assert_eq!(again.resumed, 4);
    assert_eq!(again.points, r.points);
    assert_eq!(std::fs::read_to_string(dir.join("map.csv")).unwrap(), csv);
    assert!(dir.join("map.png").exists() && dir.join("map_sorted.csv").exists());

    // a different mesh size in the same directory is refused, not mixed in
    let mut other = spec.clone();
    other.base.mesh_size = 1.4;
    let e = run_map(&other, &dir, &|_, _| {}, 1).unwrap_err();
    assert!(
        e.to_string().contains("holds a map of other parameters"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn infeasible_points_are_recorded_as_invalid() {
    let dir = temp_dir("invalid");
    // t = 20 mm is far too thick for a dome of radius 8 mm
    let mut spec = MapSpec::new(vec![2.0], vec![20.0]);
    spec.base.mesh_size = 1.6;
    let r = run_map(&spec, &dir, &|_, _| {}, 1).unwrap();
    assert_eq!(r.computed, 1);
    assert_eq!(r.points[0].classification, "invalid", "{:?}", r.points[0]);
    assert!(!r.points[0].termination.is_empty());
    assert_eq!(r.points[0].path_completed, None);
    assert!(dir.join("map.png").exists());
    // a parameter shared by every point aborts the map instead
    let mut bad = MapSpec::new(vec![2.0], vec![0.5]);
    bad.base.poisson = 0.7;
    assert!(run_map(&bad, &temp_dir("bad"), &|_, _| {}, 1).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
