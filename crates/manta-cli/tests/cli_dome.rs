//! End-to-end tests of `manta dome` and `manta run` (the built binary).

use manta_testkit::ScratchDir;
use std::path::Path;
use std::process::{Command, Output};

fn manta(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_manta"))
        .args(args)
        .output()
        .expect("run manta")
}

/// A fresh, empty directory under the system temp dir, removed when the test is done.
fn temp_dir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("cli-dome-{tag}"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 2, one-line message on stderr containing `needle`, nothing on stdout.
fn assert_user_error(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line expected: {err}");
    assert!(
        o.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn invalid_flags_exit_2_naming_the_field() {
    let out = temp_dir("invalid");
    let out = out.to_str().unwrap();
    for (flag, value, field) in [
        ("--height", "-1", "height"),
        ("--radius", "12", "radius"),
        ("--thickness", "0", "thickness"),
        ("--poisson", "0.7", "poisson"),
        ("--mesh-size", "5", "mesh-size"),
    ] {
        let o = manta(&["dome", flag, value, "--json", "--out", out]);
        assert_user_error(&o, field);
        assert!(stderr(&o).contains(value), "{}", stderr(&o));
    }
    // nothing was written
    assert!(!Path::new(out).join("summary.json").exists());
}

#[test]
fn scenario_errors_exit_2() {
    let dir = temp_dir("scenario-errors");
    let unknown = dir.join("unknown.toml");
    std::fs::write(
        &unknown,
        "study = \"dome\"\n[dome]\nheight = 3.2\nheigth_mm = 4\n",
    )
    .unwrap();
    assert_user_error(&manta(&["run", unknown.to_str().unwrap()]), "heigth_mm");

    let top = dir.join("top.toml");
    std::fs::write(&top, "study = \"dome\"\nbogus = 1\n").unwrap();
    assert_user_error(&manta(&["run", top.to_str().unwrap()]), "bogus");

    let study = dir.join("study.toml");
    std::fs::write(&study, "study = \"fin\"\n").unwrap();
    assert_user_error(&manta(&["run", study.to_str().unwrap()]), "study");

    let bad_value = dir.join("bad_value.toml");
    std::fs::write(&bad_value, "study = \"dome\"\n[dome]\npoisson = 0.7\n").unwrap();
    assert_user_error(&manta(&["run", bad_value.to_str().unwrap()]), "poisson");

    let missing = dir.join("does-not-exist.toml");
    assert_user_error(
        &manta(&["run", missing.to_str().unwrap()]),
        "does-not-exist.toml",
    );
}

const REQUIRED_KEYS: [&str; 16] = [
    "classification",
    "peak_force_N",
    "peak_displacement_mm",
    "min_force_N",
    "min_force_displacement_mm",
    "zero_crossings_mm",
    "inverted_state_stable",
    "energy_barrier_mJ",
    "inverted_energy_mJ",
    "nodes",
    "dofs",
    "newton_iterations",
    "wall_s",
    "termination",
    "min_angle_deg",
    "input",
];

fn parse_summary(o: &Output) -> serde_json::Value {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}): {}",
            String::from_utf8_lossy(&o.stdout)
        )
    })
}

/// The summary without the wall-clock time.
fn comparable(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("wall_s");
    v
}

#[test]
fn coarse_dome_run_writes_everything_and_run_file_matches() {
    let dir = temp_dir("coarse");
    let out_flags = dir.join("flags");
    // the same study from a scenario file, with a flag overriding the file
    let out_file = dir.join("file");
    let scenario = dir.join("dome.toml");
    std::fs::write(
        &scenario,
        format!(
            "study = \"dome\"\nout = {:?}\n\n[dome]\nheight = 5.0\nmesh_size = 1.5\n",
            out_file.to_str().unwrap()
        ),
    )
    .unwrap();
    // both runs at once (keeps the test time down)
    let (o, o_file) = std::thread::scope(|scope| {
        let file_run = scope.spawn(|| {
            manta(&[
                "run",
                scenario.to_str().unwrap(),
                "--height",
                "3.2",
                "--json",
            ])
        });
        let o = manta(&[
            "dome",
            "--mesh-size",
            "1.5",
            "--height",
            "3.2",
            "--json",
            "--out",
            out_flags.to_str().unwrap(),
        ]);
        (o, file_run.join().unwrap())
    });
    let v = parse_summary(&o);
    let obj = v.as_object().unwrap();
    for k in REQUIRED_KEYS {
        assert!(obj.contains_key(k), "missing key {k} in {v:#}");
    }
    assert!(!obj.contains_key("inversion_pressure_kPa"));
    assert!(
        ["monostable", "metastable", "bistable"].contains(&v["classification"].as_str().unwrap())
    );
    assert!(v["zero_crossings_mm"].is_array());
    assert!(v["inverted_state_stable"].is_boolean());
    assert!(v["nodes"].as_u64().unwrap() > 0);
    assert_eq!(v["input"]["height"], 3.2);
    assert_eq!(v["input"]["mesh_size"], 1.5);
    assert_eq!(v["input"]["thickness"], 0.75);

    for f in [
        "indentation_curve.csv",
        "indentation_curve.png",
        "indentation_curve.svg",
        "energy.png",
        "deformation.pvd",
        "deformation_0000.vtu",
        "summary.json",
    ] {
        let p = out_flags.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{} missing or empty",
            p.display()
        );
    }
    let csv = std::fs::read_to_string(out_flags.join("indentation_curve.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "displacement_mm,force_N,strain_energy_mJ,negative_pivots,stable"
    );
    assert!(csv.lines().count() > 10);
    let png = std::fs::read(out_flags.join("indentation_curve.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let pvd = std::fs::read_to_string(out_flags.join("deformation.pvd")).unwrap();
    let frames = pvd.matches("<DataSet").count();
    assert!((2..=20).contains(&frames), "{frames} frames");
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_flags.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(comparable(file), comparable(v.clone()));

    let w = parse_summary(&o_file);
    assert_eq!(comparable(w), comparable(v));
    assert!(out_file.join("summary.json").exists());
}

#[test]
fn human_output_lists_summary_and_files() {
    let dir = temp_dir("human");
    let o = manta(&[
        "dome",
        "--mesh-size",
        "2.5",
        "--height",
        "3.2",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "classification",
        "peak force",
        "energy barrier",
        "files written to",
        "indentation_curve.png",
        "deformation.pvd",
    ] {
        assert!(text.contains(needle), "'{needle}' missing in:\n{text}");
    }
    assert!(dir.join("summary.json").exists());
}

/// The pneumatic test traces three paths (about 16 s at mesh 1.5).
#[test]
fn pneumatic_adds_its_keys() {
    let dir = temp_dir("pneumatic");
    let o = manta(&[
        "dome",
        "--mesh-size",
        "1.5",
        "--height",
        "3.2",
        "--pneumatic",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let v = parse_summary(&o);
    for k in REQUIRED_KEYS.iter().chain(&[
        "inversion_pressure_kPa",
        "vented_final_state",
        "pv_max_pressure_kPa",
    ]) {
        assert!(v.get(k).is_some(), "missing key {k} in {v:#}");
    }
    assert!(dir.join("pneumatic_pv.csv").exists());
    // h = 3.2 inverts at a limit point: pressure and volume control give the same pressure
    assert_eq!(v["inversion_kind"], "limit-point", "{v:#}");
    let p_inv = v["inversion_pressure_kPa"]
        .as_f64()
        .expect("inversion pressure");
    let p_pv = v["pv_max_pressure_kPa"].as_f64().expect("p-V maximum");
    assert!(
        (p_pv - p_inv).abs() <= 0.01 * p_inv,
        "{p_inv} vs {p_pv} kPa"
    );
}

#[test]
fn bench_dome_rejects_bad_values_naming_them() {
    assert_user_error(&manta(&["bench", "dome", "--meshes", "5"]), "mesh-size");
    assert_user_error(&manta(&["bench", "dome", "--repeats", "0"]), "--repeats");
    assert_user_error(
        &manta(&["bench", "dome", "--mesh-size", "0.8"]),
        "--mesh-size",
    );
    assert_user_error(
        &manta(&["bench", "dome", "--height", "0", "--meshes", "1.6"]),
        "height",
    );
}
