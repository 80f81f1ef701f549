//! `manta fin`: the manta fin (flags → [`FinDesign`] and [`FinOptions`] → study → files,
//! table or JSON).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use manta_output::ResumableDir;
use manta_studies::fin::{self, write_fin, FinDesign, FinOptions, FinResult, FinState, FinSummary};
use manta_studies::protocols::SnapModel;
use manta_studies::StudyError;
use serde::{Deserialize, Serialize};

use crate::dome::set;
use crate::outdir;
use crate::snap::SnapArgs;

/// Flags of `manta fin`.
#[derive(clap::Args, Clone, Debug)]
pub struct FinArgs {
    /// Scenario file (TOML) with a `[fin]` table of the design's fields (outline, root_chord,
    /// span, cell, rows, bistable_rows, h1, h2_offset, zone_split, metastable_height, margin,
    /// thickness, radius, chamber_radius_offset, chamber_height_offset, youngs, poisson,
    /// density, mesh_size, gravity, body_width, p1_span_fraction, p2_span_fraction) and
    /// optionally `study = "fin"`; flags override it.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Unit-cell size UC (mm).
    #[arg(long, allow_hyphen_values = true)]
    uc: Option<f64>,
    /// Dome height of bistable zone 1, the root side (mm).
    #[arg(long, allow_hyphen_values = true)]
    h1: Option<f64>,
    /// h2 = h1 + this (mm); negative for h1 > h2.
    #[arg(long, allow_hyphen_values = true)]
    h2_offset: Option<f64>,
    /// Spanwise fraction where bistable zone 1 ends.
    #[arg(long, allow_hyphen_values = true)]
    zone_split: Option<f64>,
    /// Dome height of the metastable rows (mm).
    #[arg(long, allow_hyphen_values = true)]
    metastable_height: Option<f64>,
    /// Rows of domes from the leading edge.
    #[arg(long)]
    rows: Option<usize>,
    /// The first this many rows are bistable.
    #[arg(long)]
    bistable_rows: Option<usize>,
    /// Root chord of the default outline (mm).
    #[arg(long, allow_hyphen_values = true)]
    root_chord: Option<f64>,
    /// Span of the default outline (mm).
    #[arg(long, allow_hyphen_values = true)]
    span: Option<f64>,
    /// Element size on the domes and the sheet (mm), at most R/3.
    #[arg(long, allow_hyphen_values = true)]
    mesh_size: Option<f64>,
    /// Gravity along -z (fin horizontal; TPU 95A density).
    #[arg(long)]
    gravity: bool,
    /// Activation subsets to compute, `;`-separated lists of bistable rows from 1 (e.g.
    /// `1;1,2;1,2,3`; `none` for the as-made fin); default: every subset.
    #[arg(long)]
    subsets: Option<String>,
    /// Activation subsets computed at the same time, each on its own thread (0: one per
    /// core); the results do not depend on it.
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Nominal pressure step (kPa).
    #[arg(long, allow_hyphen_values = true)]
    pressure_step: Option<f64>,
    /// Highest pressure (kPa) if not every dome has inverted before.
    #[arg(long, allow_hyphen_values = true)]
    max_pressure: Option<f64>,
    #[command(flatten)]
    snap: SnapArgs,
    /// Write the design as a printable solid (binary STL, mm; one closed shell of thickness
    /// t per part: the sheet with its domes, each chamber) at --mesh-size and exit.
    #[arg(long, value_name = "FILE.stl")]
    stl: Option<PathBuf>,
    /// Write the design only (planform, domes) without solving.
    #[arg(long)]
    dry_run: bool,
    /// Output directory.
    #[arg(long, default_value = "out/fin")]
    pub(crate) out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    pub(crate) json: bool,
    /// No progress display.
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// `1;1,2;none` → `[[0], [0, 1], []]`.
fn parse_subsets(text: &str) -> Result<Vec<Vec<usize>>> {
    text.split(';')
        .map(|part| {
            let part = part.trim();
            if part.eq_ignore_ascii_case("none") || part.is_empty() {
                return Ok(vec![]);
            }
            part.split(',')
                .map(|r| match r.trim().parse::<usize>() {
                    Ok(k) if k >= 1 => Ok(k - 1),
                    _ => Err(anyhow!(
                        "invalid --subsets item `{}`: expected bistable row numbers from 1, \
                         comma separated, subsets separated by `;`",
                        manta_output::shorten(r)
                    )),
                })
                .collect()
        })
        .collect()
}

impl FinArgs {
    /// Whether `--subsets` was given.
    pub(crate) fn subsets_given(&self) -> bool {
        self.subsets.is_some()
    }

    /// The design and options the flags give, over the defaults.
    pub fn apply(&self) -> Result<(FinDesign, FinOptions)> {
        let mut d = match &self.scenario {
            Some(path) => read_scenario(path)?,
            None => FinDesign::default(),
        };
        set(&mut d.cell, self.uc);
        set(&mut d.h1, self.h1);
        set(&mut d.h2_offset, self.h2_offset);
        set(&mut d.zone_split, self.zone_split);
        set(&mut d.metastable_height, self.metastable_height);
        set(&mut d.root_chord, self.root_chord);
        set(&mut d.span, self.span);
        set(&mut d.mesh_size, self.mesh_size);
        set(&mut d.rows, self.rows);
        set(&mut d.bistable_rows, self.bistable_rows);
        d.gravity |= self.gravity;
        let mut o = FinOptions::default();
        set(&mut o.inflation.step_kpa, self.pressure_step);
        set(&mut o.inflation.max_pressure_kpa, self.max_pressure);
        o.inflation.snap = self.snap.model()?;
        o.jobs = self.jobs;
        if let Some(s) = &self.subsets {
            o.subsets = parse_subsets(s)?;
        }
        d.validate().map_err(|e| anyhow!("{e}"))?;
        o.inflation.validate().map_err(|e| anyhow!("{e}"))?;
        if let Some(bad) = o.subsets.iter().flatten().find(|&&r| r >= d.bistable_rows) {
            bail!(
                "invalid --subsets row {}: the fin has bistable rows 1 to {}",
                bad + 1,
                d.bistable_rows
            );
        }
        Ok((d, o))
    }
}

/// Top level of a fin scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FinScenario {
    study: Option<String>,
    #[serde(default)]
    fin: FinDesign,
}

pub(crate) fn read_scenario(path: &Path) -> Result<FinDesign> {
    crate::dome::read_study_table(path, "fin", |s: FinScenario| (s.study, s.fin))
}

fn print_table(s: &FinSummary) {
    let d = &s.design;
    println!(
        "fin: {} domes (per row {:?}), UC = {} mm, h1 = {} mm, h2 = {} mm, RS = {} mm",
        d.domes, d.domes_per_row, d.uc_mm, d.h1_mm, d.h2_mm, d.rs_mm
    );
    println!(
        "{:>12} {:>9} {:>9} {:>9} {:>11} {:>7} {:>9}  inverted",
        "active rows", "P1(mm)", "P2(mm)", "tip(mm)", "energy(mJ)", "stable", "intended"
    );
    for st in s.states {
        let inv = crate::dome::inverted_marks(&st.inverted);
        println!(
            "{:>12} {:>9.2} {:>9.2} {:>9.2} {:>11.3} {:>7} {:>9}  {inv}",
            format!("{:?}", st.active_rows),
            st.p1_mm,
            st.p2_mm,
            st.tip_mm,
            st.strain_energy_mj,
            st.stable,
            st.as_intended
        );
        for f in &st.failures {
            println!("    failed: {f}");
        }
    }
    println!("fully multistable: {}", s.fully_multistable);
    let show = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
    println!(
        "F = {} (literal), F_distance = {}",
        show(s.f_literal),
        show(s.f_distance)
    );
    let snaps = crate::snap::describe(s.snap);
    println!(
        "{} DOFs, {} factorisations, {:.1} s; {snaps}",
        s.dofs, s.factorizations, s.wall_s
    );
}

fn print_design(d: &FinDesign) {
    let domes = d.domes();
    let per_row: Vec<usize> = (0..d.rows)
        .map(|k| domes.iter().filter(|x| x.row == k).count())
        .collect();
    println!(
        "fin: {} domes (per row from the leading edge {per_row:?}), UC = {} mm, h1 = {} mm, \
         h2 = {} mm, span {} mm, RS = {} mm",
        domes.len(),
        d.cell,
        d.h1,
        d.h2(),
        d.fin_span(),
        d.robot_span()
    );
}

/// What a result directory holds a run of: a rerun with other values is refused.
#[derive(Serialize, Deserialize, PartialEq)]
struct RunKey {
    design: FinDesign,
    step_kpa: f64,
    max_pressure_kpa: f64,
    /// Absent in directories of earlier builds, which all minimised.
    #[serde(default)]
    snap: SnapModel,
}

const RUN_FILE: &str = "fin_run.json";
const SUBSETS_DIR: &str = "subsets";

/// Refuses a directory holding a run of other parameters; records these otherwise.
fn claim(dir: &Path, key: &RunKey) -> Result<()> {
    let path = dir.join(RUN_FILE);
    if let Ok(text) = std::fs::read_to_string(&path) {
        let same = serde_json::from_str::<RunKey>(&text).is_ok_and(|k| k == *key);
        if !same {
            bail!(
                "--out {}: holds a fin run of other parameters ({RUN_FILE}); give another \
                 --out or remove that directory",
                dir.display()
            );
        }
        return Ok(());
    }
    manta_output::write_json_pretty(&path, key)?;
    Ok(())
}

fn subset_stem(state: &FinState) -> String {
    if state.active_rows.is_empty() {
        return "rows_none".into();
    }
    let rows: Vec<String> = state.active_rows.iter().map(|r| r.to_string()).collect();
    format!("rows_{}", rows.join("_"))
}

/// Keeps a finished subset: its state (JSON) and displacements (little-endian f64).
fn keep(dir: &Path, state: &FinState) -> Result<(), StudyError> {
    let sub = dir.join(SUBSETS_DIR);
    std::fs::create_dir_all(&sub)?;
    let stem = subset_stem(state);
    let bytes: Vec<u8> = state.u.iter().flat_map(|x| x.to_le_bytes()).collect();
    manta_output::write_file_atomic(&sub.join(format!("{stem}.f64")), &bytes)?;
    manta_output::write_json_pretty(&sub.join(format!("{stem}.json")), state)?;
    Ok(())
}

/// The subsets finished by earlier runs in `dir` (unreadable ones are computed again).
fn finished(dir: &Path) -> Vec<FinState> {
    let Ok(entries) = std::fs::read_dir(dir.join(SUBSETS_DIR)) else {
        return vec![];
    };
    let mut out: Vec<FinState> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter_map(|p| {
            let mut state: FinState =
                serde_json::from_str(&std::fs::read_to_string(&p).ok()?).ok()?;
            let bytes = std::fs::read(p.with_extension("f64")).ok()?;
            state.u = bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect();
            Some(state)
        })
        .collect();
    out.sort_by(|a, b| a.active_rows.cmp(&b.active_rows));
    out
}

/// The fin study of `design` and `opts` in `args.out` (resumable: finished subsets are kept
/// and not computed again): the result and its directory, or the exit code of a failure
/// already reported on stderr.
pub(crate) fn study(
    args: &FinArgs,
    design: &FinDesign,
    opts: &FinOptions,
) -> Result<Result<(FinResult, ResumableDir), i32>> {
    let dir = outdir::open_resumable(&args.out)?;
    claim(
        dir.path(),
        &RunKey {
            design: design.clone(),
            step_kpa: opts.inflation.step_kpa,
            max_pressure_kpa: opts.inflation.max_pressure_kpa,
            snap: opts.inflation.snap,
        },
    )?;
    let before = finished(dir.path());
    let total = if opts.subsets.is_empty() {
        1u64 << design.bistable_rows
    } else {
        opts.subsets.len() as u64
    };
    let bar = crate::progress::counter(
        args.quiet || args.json,
        total,
        "{bar:30} {pos}/{len} activation subsets [{elapsed} elapsed, {eta} left]",
    );
    let path = dir.path().to_path_buf();
    let result = fin::run(design, opts, &before, &mut |state, done, _| {
        bar.set_position(done as u64);
        keep(&path, state)
    });
    bar.finish_and_clear();
    match result {
        Ok(r) => Ok(Ok((r, dir))),
        Err(e @ StudyError::Invalid(_)) => Err(anyhow!("{e}")),
        Err(e) => {
            eprintln!(
                "error: {e} (finished subsets are kept in {}/{SUBSETS_DIR})",
                path.display()
            );
            Ok(Err(1))
        }
    }
}

/// `--stl` and `--dry-run`: what they print, or `None` to go on with the study.
pub(crate) fn without_solving(args: &FinArgs, design: &FinDesign) -> Result<Option<i32>> {
    if let Some(path) = &args.stl {
        return crate::stl::export(&design.setup(), path, args.json).map(Some);
    }
    if args.dry_run {
        if args.json {
            println!("{}", serde_json::to_string_pretty(&design.domes())?);
        } else {
            print_design(design);
        }
        return Ok(Some(0));
    }
    Ok(None)
}

/// Runs `manta fin`.
pub fn run(args: &FinArgs) -> Result<i32> {
    let (design, opts) = args.apply()?;
    if let Some(code) = without_solving(args, &design)? {
        return Ok(code);
    }
    let (result, dir) = match study(args, &design, &opts)? {
        Ok(done) => done,
        Err(code) => return Ok(code),
    };
    if let Err(e) = write_fin(&result, dir.path()) {
        eprintln!("error: writing results: {e}");
        return Ok(1);
    }
    let summary = FinSummary::of(&result);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(&summary);
    }
    let failed = result.states.iter().any(|s| !s.failures.is_empty());
    Ok(i32::from(failed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_parse_and_bad_items_are_named() {
        assert_eq!(
            parse_subsets("none;1;1,3").unwrap(),
            vec![vec![], vec![0], vec![0, 2]]
        );
        let e = parse_subsets("1;0").unwrap_err().to_string();
        assert!(e.contains("`0`"), "{e}");
        let e = parse_subsets("1,x").unwrap_err().to_string();
        assert!(e.contains("`x`"), "{e}");
    }
}
