//! `manta sweep`: the fin design sweep (flags → [`SweepSpec`] → resumable run → map, table or
//! JSON), `manta sweep merge` (shards → one map) and `--emit-slurm` (a job array script).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use manta_studies::fin::FinDesign;
use manta_studies::sweep::{
    design_at, merge_dirs, run_sweep, slurm_script, write_sweep, DesignRecord, DesignStatus,
    OptimumBy, Shard, SweepParam, SweepRun, SweepSpec,
};

use crate::dome::set;
use crate::outdir;
use crate::snap::SnapArgs;

/// `manta sweep` and its `merge`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepCommand {
    #[command(subcommand)]
    sub: Option<SweepSub>,
    #[command(flatten)]
    args: SweepArgs,
}

#[derive(clap::Subcommand)]
enum SweepSub {
    /// Join the result directories of a sweep's shards (the same sweep) into one: sweep.csv
    /// in grid order, the map and the summary.
    Merge(MergeArgs),
}

/// Which F picks the optimum.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
enum OptimumFlag {
    /// (|0.3 RS - P2| + |0.15 RS - P1|) / RS: the targets met best.
    #[default]
    Distance,
    /// The paper's ((0.3 RS - P2) + (0.15 RS - P1)) / RS (rewards overshooting).
    Literal,
}

impl From<OptimumFlag> for OptimumBy {
    fn from(f: OptimumFlag) -> Self {
        match f {
            OptimumFlag::Distance => OptimumBy::Distance,
            OptimumFlag::Literal => OptimumBy::Literal,
        }
    }
}

/// Flags of `manta sweep`.
#[derive(clap::Args, Clone, Debug)]
pub struct SweepArgs {
    /// Scenario file (TOML) with a `[fin]` table: the base design (see `manta fin --help`).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Unit-cell sizes UC (mm): start:stop:step or a comma-separated list.
    #[arg(long, value_name = "RANGE")]
    uc: Option<String>,
    /// Zone-1 dome heights h1 (mm): start:stop:step or a list (h2 = h1 + h2_offset).
    #[arg(long, value_name = "RANGE")]
    h1: Option<String>,
    /// A swept field of the fin design, name=start:stop:step or name=v1,v2 (repeatable; at
    /// most two swept fields with --uc and --h1; without any: --uc 20:24:1 --h1 5:7:0.5).
    #[arg(long, value_name = "NAME=RANGE")]
    param: Vec<String>,
    /// A fixed field of the base design, name=value (repeatable), e.g. mesh_size=2.4.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set_fields: Vec<String>,
    /// Element size on the domes and the sheet (mm).
    #[arg(long, allow_hyphen_values = true)]
    mesh_size: Option<f64>,
    /// Gravity along -z (fin horizontal).
    #[arg(long)]
    gravity: bool,
    /// Every activation subset of each design, not only the all-active one.
    #[arg(long)]
    all_states: bool,
    /// Nominal pressure step (kPa).
    #[arg(long, allow_hyphen_values = true)]
    pressure_step: Option<f64>,
    /// Highest pressure (kPa) if not every dome has inverted before.
    #[arg(long, allow_hyphen_values = true)]
    max_pressure: Option<f64>,
    #[command(flatten)]
    snap: SnapArgs,
    /// Which form of F picks the optimum among fully multistable designs.
    #[arg(long, value_enum, default_value_t)]
    optimum_by: OptimumFlag,
    /// Designs computed at the same time, each on its own thread (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run part i of n (every n-th design from the i-th, 0-based), e.g. for a job array.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Write an sbatch job-array script for this sweep, one shard per task, and exit.
    #[arg(long, value_name = "FILE")]
    emit_slurm: Option<PathBuf>,
    /// Tasks of the --emit-slurm array (default: one per design).
    #[arg(long)]
    tasks: Option<usize>,
    /// Output directory (resumable: finished designs are kept and skipped on a rerun).
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
}

/// Flags of `manta sweep merge`.
#[derive(clap::Args, Clone, Debug)]
pub struct MergeArgs {
    /// Result directories of the shards.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Which form of F picks the optimum among fully multistable designs.
    #[arg(long, value_enum, default_value_t)]
    optimum_by: OptimumFlag,
    /// Output directory of the merged sweep.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

impl SweepArgs {
    /// The sweep the flags give.
    fn spec(&self) -> Result<SweepSpec> {
        let mut base = match &self.scenario {
            Some(path) => crate::fin::read_scenario(path)?,
            None => FinDesign::default(),
        };
        set(&mut base.mesh_size, self.mesh_size);
        base.gravity |= self.gravity;
        for text in &self.set_fields {
            let p = SweepParam::parse_flag(text, "--set")?;
            if p.values.len() != 1 {
                bail!("invalid --set {text}: expected one value (name=value)");
            }
            base = design_at(&base, std::slice::from_ref(&p), &p.values)?;
        }
        let mut params = Vec::new();
        for (name, range) in [("uc", &self.uc), ("h1", &self.h1)] {
            if let Some(r) = range {
                params.push(SweepParam::parse(&format!("{name}={r}"))?);
            }
        }
        for text in &self.param {
            params.push(SweepParam::parse(text)?);
        }
        let mut spec = SweepSpec::paper(base);
        if !params.is_empty() {
            spec.params = params;
        }
        spec.all_states = self.all_states;
        set(&mut spec.step_kpa, self.pressure_step);
        set(&mut spec.max_pressure_kpa, self.max_pressure);
        spec.snap = self.snap.model()?;
        spec.validate()?;
        Ok(spec)
    }
}

/// The flags of this call that describe the sweep (not where or how it runs).
fn sweep_flags() -> Vec<String> {
    let with_value = ["--emit-slurm", "--tasks", "--shard", "--out", "--jobs"];
    let alone = ["--quiet", "-q", "--json"];
    let mut out = Vec::new();
    let mut args = std::env::args().skip_while(|a| a != "sweep").skip(1);
    while let Some(a) = args.next() {
        let name = a.split('=').next().unwrap_or("");
        if with_value.contains(&name) {
            if !a.contains('=') {
                args.next();
            }
        } else if !alone.contains(&a.as_str()) && !short_flags_of_the_run(&a) {
            out.push(a);
        }
    }
    out
}

/// `-q`, `-v`, `-vv`, `-qv`, ...: how a run shows itself, not what it computes.
fn short_flags_of_the_run(arg: &str) -> bool {
    arg.strip_prefix('-')
        .is_some_and(|s| !s.is_empty() && s.chars().all(|c| c == 'q' || c == 'v'))
}

/// Most tasks of a job array by default (Slurm's usual `MaxArraySize` is 1001).
const MAX_DEFAULT_TASKS: usize = 1000;

fn emit_slurm(args: &SweepArgs, spec: &SweepSpec, path: &Path) -> Result<i32> {
    let designs = spec.points().len();
    let tasks = args.tasks.unwrap_or(designs.min(MAX_DEFAULT_TASKS));
    if !(1..=designs).contains(&tasks) {
        bail!("invalid --tasks {tasks}: expected 1 to {designs} (the designs of the sweep)");
    }
    let manta = std::env::current_exe()
        .ok()
        .and_then(|p| p.to_str().map(str::to_string))
        .unwrap_or_else(|| "manta".into());
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let out = absolute(&args.out).display().to_string();
    let workdir = std::env::current_dir()
        .map_err(|e| anyhow!("--emit-slurm: the working directory: {e}"))?
        .display()
        .to_string();
    let script = slurm_script(&manta, &sweep_flags(), tasks, &out, &workdir);
    manta_output::write_file_atomic(path, script.as_bytes())
        .map_err(|e| anyhow!("--emit-slurm: {e}"))?;
    println!(
        "wrote {} ({tasks} tasks over {designs} designs; submit with `sbatch {}`)",
        path.display(),
        path.display()
    );
    Ok(0)
}

fn show(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}"))
}

fn print_table(spec: &SweepSpec, run: &SweepRun, summary: &serde_json::Value) {
    let names: Vec<String> = spec.params.iter().map(SweepParam::column).collect();
    println!(
        "{:>22} {:>8} {:>6} {:>9} {:>10} {:>9} {:>9} {:>8}  not inverted / reason",
        names.join(", "),
        "status",
        "multi",
        "F",
        "F_dist",
        "P1(mm)",
        "P2(mm)",
        "wall(s)"
    );
    for r in &run.records {
        let values: Vec<String> = r.values.iter().map(|v| v.to_string()).collect();
        println!(
            "{:>22} {:>8} {:>6} {:>9} {:>10} {:>9} {:>9} {:>8.1}  {}",
            values.join(", "),
            format!("{:?}", r.status).to_lowercase(),
            r.fully_multistable,
            show(r.f_literal),
            show(r.f_distance),
            show(r.p1_mm),
            show(r.p2_mm),
            r.wall_s,
            note(r)
        );
    }
    match &summary["optimum"] {
        serde_json::Value::Null => println!("optimum: no fully multistable design"),
        o => println!("optimum: {o}"),
    }
    println!(
        "{} computed, {} resumed, {} in other shards; paper's optimum UC 24 mm, h1 5.5 mm",
        run.computed, run.resumed, run.other_shards
    );
}

fn note(r: &DesignRecord) -> String {
    match r.status {
        DesignStatus::Ok if r.not_inverted.is_empty() => String::new(),
        DesignStatus::Ok => format!("{:?}", r.not_inverted),
        _ => manta_output::shorten(&r.reason),
    }
}

/// Runs `manta sweep` (or its `merge`).
pub fn run(cmd: &SweepCommand) -> Result<i32> {
    if let Some(SweepSub::Merge(m)) = &cmd.sub {
        return merge(m);
    }
    let args = &cmd.args;
    let spec = args.spec()?;
    if let Some(path) = &args.emit_slurm {
        return emit_slurm(args, &spec, path);
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::default(),
    };
    let dir = outdir::open_resumable(&args.out)?;
    let bar = crate::progress::counter(
        args.quiet || args.json,
        0,
        "{bar:30} {pos}/{len} designs, {msg} [{elapsed} elapsed, {eta} left]",
    );
    let run = run_sweep(
        &spec,
        dir.path(),
        shard,
        args.jobs,
        &mut |done, failed, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_message(format!("{failed} failed"));
        },
    );
    bar.finish_and_clear();
    let run = match run {
        Ok(r) => r,
        Err(e @ manta_studies::StudyError::Invalid(_)) => return Err(anyhow!("{e}")),
        Err(e) => {
            eprintln!(
                "error: {e} (finished designs are kept in {})",
                dir.path().display()
            );
            return Ok(1);
        }
    };
    finish(&spec, &run, args.optimum_by.into(), dir.path(), args.json)
}

fn finish(spec: &SweepSpec, run: &SweepRun, by: OptimumBy, dir: &Path, json: bool) -> Result<i32> {
    let summary = match write_sweep(spec, run, by, dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: writing results: {e}");
            return Ok(1);
        }
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(spec, run, &summary);
    }
    Ok(0)
}

fn merge(args: &MergeArgs) -> Result<i32> {
    let dirs: Vec<&Path> = args.dirs.iter().map(PathBuf::as_path).collect();
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let target = absolute(&args.out);
    if let Some(d) = dirs.iter().find(|d| absolute(d).starts_with(&target)) {
        bail!(
            "invalid --out {}: it holds the shard directory {} that the merge reads (the \
             merged directory replaces --out as a whole); give another --out",
            args.out.display(),
            d.display()
        );
    }
    let (spec, run) = merge_dirs(&dirs)?;
    let out = outdir::open(&args.out)?;
    let columns = spec.columns();
    let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let rows: Vec<Vec<String>> = run.records.iter().map(DesignRecord::to_row).collect();
    manta_output::write_rows(
        &out.path().join(manta_studies::sweep::CSV_FILE),
        &column_refs,
        &rows,
    )?;
    manta_output::write_json_pretty(&out.path().join(manta_studies::sweep::META_FILE), &spec)?;
    let code = finish(&spec, &run, args.optimum_by.into(), out.path(), args.json)?;
    Ok(outdir::finish(out, code))
}
