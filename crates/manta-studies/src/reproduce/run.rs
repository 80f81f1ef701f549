//! The sections in order, each cached in the report directory by its parameters.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::section::Section;
use crate::StudyError;

/// Options of `manta reproduce`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ReproduceOptions {
    /// Coarse meshes: a first look in minutes, said at the top of the report.
    pub quick: bool,
}

/// Element sizes (mm) of the sections.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Meshes {
    pub cells: f64,
    pub rows: f64,
    pub actuator: f64,
}

impl ReproduceOptions {
    /// The studies' default meshes, or coarse ones with `quick`.
    pub fn meshes(&self) -> Meshes {
        if self.quick {
            // the cells stay at 0.8: at 1.6 the 6.5 mm cell reads metastable
            Meshes {
                cells: 0.8,
                rows: 2.4,
                actuator: 2.4,
            }
        } else {
            Meshes {
                cells: 0.8,
                rows: 1.6,
                actuator: 1.6,
            }
        }
    }
}

/// The figures not reproduced yet, and why.
pub const NOT_YET: [(&str, &str); 5] = [
    (
        "Fig. 3b, 3d",
        "the fin's stable states for the sweep's corner designs and the optimum \
         (`manta fin` computes them one design at a time: hours on this engine)",
    ),
    (
        "Fig. 3c",
        "the multistable map and F over UC x h1 (`manta sweep` computes them, but one \
         default fin takes about 25 min at mesh 2.4 on this engine and the 25 designs hours: \
         run it on its own, or sharded on a cluster)",
    ),
    ("Fig. 4a", "experimental photographs: nothing to compute"),
    (
        "Fig. 4b",
        "the two-fin robot's A_L/A_R table (`manta robot` computes it from the fin's eight \
         states: hours at the default mesh on this engine; run it on its own)",
    ),
    (
        "Fig. 4c",
        "bursting of the fin about its set points (`manta fin burst --set-point flat` or \
         `curved`, `--medium air` or `water`, computes it, but the default fin's curved set \
         point alone takes about 25 min at mesh 2.4 and each burst 10 min (curved, in water) \
         to half an hour (flat, in air, an earlier build) on this engine: run it on its own; \
         the actuator's bursts of Fig. 2c–e are here)",
    ),
];

/// What a reproduction gives.
#[derive(Debug, Serialize)]
pub struct Reproduction {
    pub quick: bool,
    pub meshes: Meshes,
    pub sections: Vec<Section>,
    /// Sections computed by this run, and those read from an earlier run.
    pub computed: Vec<String>,
    pub resumed: Vec<String>,
    /// Sections that failed: `(name, why)`.
    pub failed: Vec<(String, String)>,
    pub wall_s: f64,
}

type Runner<'a> = Box<dyn Fn(&Path) -> Result<Section, StudyError> + 'a>;

/// Runs every section not already in `dir` with the same parameters (see the module docs).
pub fn run(
    dir: &Path,
    opts: &ReproduceOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Reproduction, StudyError> {
    let start = Instant::now();
    let m = opts.meshes();
    let sections: Vec<(&str, f64, Runner)> = vec![
        (
            "cells",
            m.cells,
            Box::new(move |d| super::cells::run(d, m.cells)),
        ),
        (
            "rows",
            m.rows,
            Box::new(move |d| super::rows::run(d, m.rows)),
        ),
        (
            "actuator",
            m.actuator,
            Box::new(move |d| super::actuator::run(d, m.actuator, progress)),
        ),
    ];
    let mut out = Reproduction {
        quick: opts.quick,
        meshes: m,
        sections: Vec::new(),
        computed: Vec::new(),
        resumed: Vec::new(),
        failed: Vec::new(),
        wall_s: 0.0,
    };
    run_sections(dir, &sections, &mut out, progress)?;
    out.wall_s = start.elapsed().as_secs_f64();
    Ok(out)
}

/// Reads or computes each section `(name, mesh, runner)` into `out`.
fn run_sections(
    dir: &Path,
    sections: &[(&str, f64, Runner)],
    out: &mut Reproduction,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<(), StudyError> {
    for (k, (name, mesh, runner)) in sections.iter().enumerate() {
        let key = serde_json::json!({ "section": name, "mesh_mm": mesh, "format": 1 });
        if let Some(s) = cached(&dir.join(name), &key) {
            out.resumed.push(name.to_string());
            out.sections.push(s);
            continue;
        }
        progress(&format!("section {} of {}: {name}", k + 1, sections.len()));
        match compute(dir, name, key, runner) {
            Ok(s) => {
                out.computed.push(name.to_string());
                out.sections.push(s);
            }
            Err(StudyError::Solve { stage, message }) => out
                .failed
                .push((name.to_string(), format!("{stage}: {message}"))),
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// The finished section in `dir` when it was computed with `key`.
fn cached(dir: &Path, key: &serde_json::Value) -> Option<Section> {
    let text = std::fs::read_to_string(dir.join("section.json")).ok()?;
    let s: Section = serde_json::from_str(&text).ok()?;
    (s.key == *key).then_some(s)
}

/// Computes a section into `NAME.partial` and renames it to `NAME` once whole, so a killed
/// run leaves either the finished section or nothing under its name.
fn compute(
    dir: &Path,
    name: &str,
    key: serde_json::Value,
    runner: &Runner,
) -> Result<Section, StudyError> {
    let partial: PathBuf = dir.join(format!("{name}.partial"));
    if partial.exists() {
        std::fs::remove_dir_all(&partial)?;
    }
    std::fs::create_dir_all(&partial)?;
    let mut section = runner(&partial)?;
    section.name = name.to_string();
    section.key = key;
    manta_output::write_json_pretty(&partial.join("section.json"), &section)?;
    let done = dir.join(name);
    if done.exists() {
        std::fs::remove_dir_all(&done)?;
    }
    std::fs::rename(&partial, &done)?;
    Ok(section)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    fn empty() -> Reproduction {
        Reproduction {
            quick: false,
            meshes: ReproduceOptions::default().meshes(),
            sections: Vec::new(),
            computed: Vec::new(),
            resumed: Vec::new(),
            failed: Vec::new(),
            wall_s: 0.0,
        }
    }

    fn fake<'a>(name: &'static str, calls: &'a Cell<usize>, fail: bool) -> Runner<'a> {
        Box::new(move |d: &Path| {
            calls.set(calls.get() + 1);
            std::fs::write(d.join("data.csv"), "x\n1\n")?;
            if fail {
                return Err(StudyError::solve(name, "did not converge"));
            }
            Ok(Section {
                name: String::new(),
                figure: "Fig. 0".into(),
                title: name.into(),
                setup: String::new(),
                comparisons: Vec::new(),
                plots: Vec::new(),
                wall_s: 0.0,
                key: serde_json::Value::Null,
            })
        })
    }

    #[test]
    fn finished_sections_are_read_back_failed_and_changed_ones_are_computed() {
        let dir = manta_testkit::ScratchDir::new("reproduce");
        let (a, b) = (Cell::new(0), Cell::new(0));
        // first run: a finishes, b fails (its partial files are left under b.partial only)
        let mut out = empty();
        let first = [
            ("a", 1.0, fake("a", &a, false)),
            ("b", 1.0, fake("b", &b, true)),
        ];
        run_sections(&dir, &first, &mut out, &|_| ()).unwrap();
        assert_eq!(
            (out.computed.clone(), out.failed.len()),
            (vec!["a".to_string()], 1)
        );
        assert!(dir.join("a/section.json").exists() && dir.join("a/data.csv").exists());
        assert!(!dir.join("b").exists());
        // second run: a is read back, b is computed again
        let mut out = empty();
        let second = [
            ("a", 1.0, fake("a", &a, false)),
            ("b", 1.0, fake("b", &b, false)),
        ];
        run_sections(&dir, &second, &mut out, &|_| ()).unwrap();
        assert_eq!(out.resumed, vec!["a".to_string()]);
        assert_eq!(out.computed, vec!["b".to_string()]);
        assert_eq!((a.get(), b.get()), (1, 2));
        assert!(!dir.join("b.partial").exists());
        // other parameters for a: computed again
        let mut out = empty();
        let third = [("a", 2.0, fake("a", &a, false))];
        run_sections(&dir, &third, &mut out, &|_| ()).unwrap();
        assert_eq!((out.computed.len(), a.get()), (1, 2));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
