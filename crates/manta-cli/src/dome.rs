//! `manta dome` (one dome unit cell: indentation test, classification, result files) and
//! `manta run FILE.toml` (the same study from a scenario file; flags override the file).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use manta_studies::dome::indentation::{self, IndentationOptions};
use manta_studies::dome::pneumatic::{self, PneumaticOptions};
use manta_studies::dome::report::{self, DomeSummary, PneumaticSummary};
use manta_studies::dome::solid::{self, DEFAULT_LAYERS};
use manta_studies::dome::{DomeCell, EdgeSupport, MaterialLaw};
use manta_studies::StudyError;

use crate::outdir;
use crate::progress::spinner;
use manta_output::OutputDir;
use serde::Deserialize;

/// Default output directory.
const DEFAULT_OUT: &str = "out/dome";

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum EdgeArg {
    Clamped,
    Pinned,
}

impl From<EdgeSupport> for EdgeArg {
    fn from(e: EdgeSupport) -> Self {
        match e {
            EdgeSupport::Clamped => EdgeArg::Clamped,
            EdgeSupport::Pinned => EdgeArg::Pinned,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, clap::ValueEnum)]
pub enum ElementArg {
    /// Rotation-free Kirchhoff–Love shell triangles on the mid-surface.
    #[default]
    Shell,
    /// 10-node tetrahedra (C3D10) through the thickness.
    Solid,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MaterialArg {
    Svk,
    NeoHookean,
}

impl From<MaterialLaw> for MaterialArg {
    fn from(m: MaterialLaw) -> Self {
        match m {
            MaterialLaw::Svk => MaterialArg::Svk,
            MaterialLaw::NeoHookean => MaterialArg::NeoHookean,
        }
    }
}

/// `text [default: value]`: the help of a flag left out by default (an `Option`), whose
/// default lives in an options struct (`DomeCell::default()`, ...).
pub(crate) fn with_default(text: &str, default: impl std::fmt::Display) -> String {
    format!("{text} [default: {default}]")
}

/// Overrides `slot` with a flag's value when the flag was given.
pub(crate) fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

/// The name a value enum's `value` has on the command line.
pub(crate) fn value_name(value: impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

/// Help of `--force`.
pub(crate) fn force_help() -> String {
    format!(
        "Run even when the mesh is estimated above {} nodes (a study of hours)",
        crate::cost::NODE_LIMIT
    )
}

/// Parameters of the dome cell; every flag left out keeps the default (`DomeCell::default()`,
/// or the scenario file's value with `manta run`).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct DomeFlags {
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Dome apex height h (mm)", DomeCell::default().height))]
    height: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Sheet and dome thickness t (mm)", DomeCell::default().thickness))]
    thickness: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Dome base radius R (mm), R < UC/2", DomeCell::default().radius))]
    radius: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Unit-cell side UC (mm)", DomeCell::default().cell))]
    cell: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MPA",
        help = with_default("Young's modulus E (MPa)", DomeCell::default().youngs))]
    youngs: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "NU",
        help = with_default("Poisson's ratio nu, -1 < nu < 0.5", DomeCell::default().poisson))]
    poisson: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Radius of the indenter patch at the apex (mm)", DomeCell::default().patch_radius))]
    patch_radius: Option<f64>,
    #[arg(long, value_enum,
        help = with_default("Support of the cell edges", value_name(EdgeArg::from(DomeCell::default().edge))))]
    edge: Option<EdgeArg>,
    #[arg(long, value_enum,
        help = with_default("Constitutive law", value_name(MaterialArg::from(DomeCell::default().material))))]
    material: Option<MaterialArg>,
    #[arg(long, allow_hyphen_values = true, value_name = "MM",
        help = with_default("Element size on the dome (mm), at most R/3", DomeCell::default().mesh_size))]
    mesh_size: Option<f64>,
    #[arg(long, help = force_help())]
    pub(crate) force: bool,
}

impl DomeFlags {
    /// True when `--mesh-size` was given.
    pub(crate) fn mesh_size_given(&self) -> bool {
        self.mesh_size.is_some()
    }

    /// `base` with every given flag applied.
    pub(crate) fn apply(&self, mut base: DomeCell) -> DomeCell {
        set(&mut base.height, self.height);
        set(&mut base.thickness, self.thickness);
        set(&mut base.radius, self.radius);
        set(&mut base.cell, self.cell);
        set(&mut base.youngs, self.youngs);
        set(&mut base.poisson, self.poisson);
        set(&mut base.patch_radius, self.patch_radius);
        set(&mut base.mesh_size, self.mesh_size);
        if let Some(e) = self.edge {
            base.edge = match e {
                EdgeArg::Clamped => EdgeSupport::Clamped,
                EdgeArg::Pinned => EdgeSupport::Pinned,
            };
        }
        if let Some(m) = self.material {
            base.material = match m {
                MaterialArg::Svk => MaterialLaw::Svk,
                MaterialArg::NeoHookean => MaterialLaw::NeoHookean,
            };
        }
        base
    }
}

/// Flags of `manta dome` (also accepted by `manta run`, where they override the file).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct DomeArgs {
    #[command(flatten)]
    pub(crate) cell: DomeFlags,
    /// Also run the pneumatic inversion test (chamber pressurised, then vented; shell only).
    #[arg(long)]
    pneumatic: bool,
    /// Element of the indentation model.
    #[arg(long, value_enum, default_value_t)]
    element: ElementArg,
    /// Solid elements through the thickness (2..=16; with `--element solid`).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_LAYERS)]
    layers: usize,
    #[arg(long, value_name = "DIR", help = with_default("Output directory", DEFAULT_OUT))]
    out: Option<PathBuf>,
    /// Print the summary as JSON on stdout (and nothing else on stdout).
    #[arg(long)]
    pub(crate) json: bool,
    /// No progress indicator.
    #[arg(long, short = 'q')]
    pub(crate) quiet: bool,
}

/// `manta run FILE.toml [flags]`.
#[derive(clap::Args, Clone, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML): `study = "dome"`, optional `pneumatic`, `out`, and a `[dome]`
    /// table with the cell parameters.
    file: PathBuf,
    #[command(flatten)]
    args: DomeArgs,
}

/// Top level of a scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenario {
    study: String,
    #[serde(default)]
    pneumatic: bool,
    out: Option<PathBuf>,
    #[serde(default)]
    dome: DomeCell,
    /// Read only to point a row scenario to `manta row --scenario`.
    row: Option<toml::Table>,
    /// Read only to point a fin scenario to `manta fin --scenario`.
    fin: Option<toml::Table>,
    /// Read only to point an actuator scenario to `manta actuator --scenario`.
    actuator: Option<toml::Table>,
}

/// `manta dome`.
pub fn run_dome(args: &DomeArgs) -> Result<i32> {
    let cell = args.cell.apply(DomeCell::default());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    study(&cell, args, args.pneumatic, &out)
}

/// `manta run FILE.toml`.
pub fn run_file(run: &RunArgs) -> Result<i32> {
    let scenario = read_scenario(&run.file)?;
    if scenario.study == "row" || scenario.row.is_some() {
        bail!(
            "{}: a row scenario (study = \"row\", a [row] table) runs with `manta row \
             --scenario {}` (its flags override the table)",
            run.file.display(),
            run.file.display()
        );
    }
    if scenario.study == "actuator" || scenario.actuator.is_some() {
        bail!(
            "{}: an actuator scenario (study = \"actuator\", an [actuator] table) runs with \
             `manta actuator --scenario {}` (its flags override the table)",
            run.file.display(),
            run.file.display()
        );
    }
    if scenario.study == "fin" || scenario.fin.is_some() {
        bail!(
            "{}: a fin scenario (study = \"fin\", a [fin] table) runs with `manta fin \
             --scenario {}` (its flags override the table)",
            run.file.display(),
            run.file.display()
        );
    }
    if scenario.study != "dome" {
        bail!(
            "{}: invalid study = \"{}\": expected \"dome\"",
            run.file.display(),
            manta_output::shorten(&scenario.study)
        );
    }
    let args = &run.args;
    let cell = args.cell.apply(scenario.dome);
    let pneumatic = args.pneumatic || scenario.pneumatic;
    let out = args
        .out
        .clone()
        .or(scenario.out)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    study(&cell, args, pneumatic, &out)
}

fn read_scenario(path: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))?;
    toml::from_str::<Scenario>(&text).map_err(|e| scenario_error(path, &text, e))
}

/// Reads a study's scenario file `S` (a `study` key and the study's table) and returns the
/// table, refusing a `study` other than `name`.
/// One mark per dome: `I` inverted, `-` as made (the state column of the row and fin tables).
pub(crate) fn inverted_marks(inverted: &[bool]) -> String {
    inverted
        .iter()
        .map(|&i| if i { 'I' } else { '-' })
        .collect()
}

pub(crate) fn read_study_table<S, T>(
    path: &Path,
    name: &str,
    split: impl FnOnce(S) -> (Option<String>, T),
) -> Result<T>
where
    S: serde::de::DeserializeOwned,
{
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))?;
    let scenario = toml::from_str::<S>(&text).map_err(|e| scenario_error(path, &text, e))?;
    let (study, table) = split(scenario);
    match study.as_deref() {
        None => Ok(table),
        Some(s) if s == name => Ok(table),
        Some(other) => bail!(
            "{}: invalid study = \"{}\": expected \"{name}\" (or no study key)",
            path.display(),
            manta_output::shorten(other)
        ),
    }
}

/// `FILE:LINE: key `a.b`: message` for a scenario that does not parse or deserialize (the
/// key, when known, names the offending entry; echoed values are cut down).
pub(crate) fn scenario_error(path: &Path, text: &str, mut e: toml::de::Error) -> anyhow::Error {
    let line = e
        .span()
        .map(|s| {
            format!(
                ":{}",
                1 + text[..s.start.min(text.len())].matches('\n').count()
            )
        })
        .unwrap_or_default();
    let message = e.message().trim().replace('\n', " ");
    // without the input, toml's Display ends in "in `KEY.PATH`"
    e.set_input(None);
    let shown = e.to_string();
    let key = shown
        .trim_end()
        .rsplit_once("in `")
        .and_then(|(_, k)| k.strip_suffix('`'))
        .filter(|k| !k.is_empty() && !message.contains(&format!("`{k}`")))
        .map(|k| format!(" key `{k}`:"))
        .unwrap_or_default();
    anyhow!(
        "{}{line}:{key} {}",
        path.display(),
        manta_output::shorten_quoted(&message, 500)
    )
}

/// A user error (exit code 2, via `main`) or a failed study (exit code 1).
fn study_error(e: StudyError) -> Result<i32> {
    match e {
        StudyError::Invalid(_) | StudyError::Design(_) => Err(anyhow!("{e}")),
        other => {
            eprintln!("error: {other}");
            Ok(1)
        }
    }
}

/// The checks of a dome study that need no computation: the parameters, the element with
/// the pneumatic test, the estimated mesh size (refused above the limit without `--force`).
pub(crate) fn check_study(cell: &DomeCell, args: &DomeArgs, pneumatic: bool) -> Result<()> {
    // StudyError's Display already holds the whole message (no source chain in the output)
    cell.validate(pneumatic).map_err(|e| anyhow!("{e}"))?;
    if args.element == ElementArg::Solid && pneumatic {
        bail!("invalid --pneumatic with --element solid: the solid model has no chamber yet (shell only)");
    }
    crate::cost::check_cell(cell, pneumatic, args.cell.force)
}

fn study(cell: &DomeCell, args: &DomeArgs, pneumatic: bool, out: &Path) -> Result<i32> {
    check_study(cell, args, pneumatic)?;
    let dir = outdir::open(out)?;
    let Some(done) = run_study(cell, args, pneumatic, &dir)? else {
        return Ok(outdir::finish(dir, 1));
    };
    let code = outdir::finish(dir, done.code);
    if args.json {
        println!("{}", manta_output::to_json_pretty(&done.summary));
        if !done.summary.completed() {
            eprintln!(
                "note: the indentation path ended early ({})",
                done.summary.termination
            );
        }
    } else {
        print_summary(&done.summary, &done.files, out);
    }
    Ok(code)
}

/// A finished dome study: its summary, the files written and the exit code (1 when a part
/// failed after the indentation test).
pub(crate) struct StudyDone {
    pub summary: DomeSummary,
    pub files: Vec<PathBuf>,
    pub code: i32,
}

/// Runs the indentation test (and the pneumatic test) and writes the result files into the
/// staging directory of `dir` (the files returned are their paths after the commit; the
/// caller commits). `Ok(None)`: the study failed (the message is already on stderr); `Err`:
/// invalid input.
pub(crate) fn run_study(
    cell: &DomeCell,
    args: &DomeArgs,
    pneumatic: bool,
    dir: &OutputDir,
) -> Result<Option<StudyDone>> {
    let (json, quiet, solid) = (args.json, args.quiet, args.element == ElementArg::Solid);
    check_study(cell, args, pneumatic)?;
    let out = dir.path();
    let shown = dir.target();
    let bar = spinner(quiet || json);
    bar.set_message(format!(
        "indenting dome h = {} mm, t = {} mm, R = {} mm",
        cell.height, cell.thickness, cell.radius
    ));
    let result = if solid {
        solid::run(cell, args.layers, &IndentationOptions::default()).map(|(r, info)| {
            eprintln!(
                "solid mesh: {}",
                manta_output::to_json_pretty(&info).replace('\n', " ")
            );
            r
        })
    } else {
        let t0 = manta_linalg::phases::snapshot();
        let r = indentation::run(cell, &IndentationOptions::default());
        let d = manta_linalg::phases::snapshot().since(&t0);
        log::info!(
            "indentation: {} factorisations; exclusive wall time by phase (s) {:?}",
            d.factorizations,
            manta_linalg::Phase::ALL
                .iter()
                .map(|p| (p.name(), (d.exclusive(*p) * 100.0).round() / 100.0))
                .collect::<Vec<_>>()
        );
        r
    };
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e) => return study_error(e).map(|_| None),
    };
    let mut files = match report::write_indentation(&result, cell, out) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: writing results to {}: {e}", shown.display());
            return Ok(None);
        }
    };
    let mut summary = DomeSummary::from_indentation(&result, cell);
    let mut code = 0;
    if pneumatic {
        let bar = spinner(quiet || json);
        bar.set_message("pneumatic inversion (pressure, volume control, vent)");
        let pneu = pneumatic::run(cell, &PneumaticOptions::default());
        bar.finish_and_clear();
        match pneu {
            Ok(p) => {
                summary.pneumatic = Some(PneumaticSummary::from_result(&p));
                for note in p.stages.iter().filter(|n| n.outcome != "completed") {
                    eprintln!(
                        "note: pneumatic stage {} ended: {} {}",
                        note.stage, note.outcome, note.message
                    );
                }
                match report::write_pneumatic(&p, cell, out) {
                    Ok(f) => files.extend(f),
                    Err(e) => {
                        eprintln!(
                            "error: writing pneumatic results to {}: {e}",
                            shown.display()
                        );
                        code = 1;
                    }
                }
            }
            Err(e) => {
                eprintln!("error: pneumatic test: {e}");
                summary.pneumatic = Some(PneumaticSummary {
                    inversion_pressure_kpa: None,
                    vented_final_state: None,
                    inversion_kind: None,
                    pv_max_pressure_kpa: None,
                    pneumatic_stages: Vec::new(),
                });
                code = 1;
            }
        }
        if let Err(e) = report::write_summary(&summary, out) {
            eprintln!("error: writing the summary to {}: {e}", shown.display());
            code = 1;
        }
    }
    Ok(Some(StudyDone {
        summary,
        files: files.iter().map(|f| dir.final_path(f)).collect(),
        code,
    }))
}

fn opt(v: Option<f64>, digits: usize, unit: &str) -> String {
    match v {
        Some(v) => format!("{v:.digits$} {unit}"),
        None => "-".into(),
    }
}

fn print_summary(s: &DomeSummary, files: &[PathBuf], out: &Path) {
    let c = &s.input;
    let mut rows: Vec<(&str, String)> = vec![
        (
            "dome",
            format!(
                "h = {} mm, t = {} mm, R = {} mm, UC = {} mm, E = {} MPa, nu = {}, {:?}, {:?} edges",
                c.height, c.thickness, c.radius, c.cell, c.youngs, c.poisson, c.material, c.edge
            ),
        ),
        ("classification", s.classification.clone()),
        (
            "peak force",
            match (s.peak_force_n, s.peak_displacement_mm) {
                (Some(f), Some(d)) => format!("{f:.4} N at {d:.3} mm"),
                _ => "- (no force maximum)".into(),
            },
        ),
        (
            "minimum force",
            match (s.min_force_n, s.min_force_displacement_mm) {
                (Some(f), Some(d)) => format!("{f:.4} N at {d:.3} mm"),
                _ => "-".into(),
            },
        ),
        (
            "zero-force crossings",
            if s.zero_crossings_mm.is_empty() {
                "-".into()
            } else {
                let v: Vec<String> = s
                    .zero_crossings_mm
                    .iter()
                    .map(|d| format!("{d:.3}"))
                    .collect();
                format!("{} mm", v.join(", "))
            },
        ),
        (
            "inverted state stable",
            if s.inverted_state_stable { "yes" } else { "no" }.into(),
        ),
        ("energy barrier", opt(s.energy_barrier_mj, 4, "mJ")),
        ("inverted energy", opt(s.inverted_energy_mj, 4, "mJ")),
        (
            "mesh",
            format!(
                "{} nodes, {} dofs, min angle {}",
                s.nodes,
                s.dofs,
                opt(s.min_angle_deg, 1, "deg")
            ),
        ),
        (
            "solve",
            format!(
                "{} Newton iterations, {}",
                s.newton_iterations,
                opt(s.wall_s, 2, "s")
            ),
        ),
        ("path", s.termination.clone()),
    ];
    if let Some(p) = &s.pneumatic {
        rows.push((
            "inversion pressure",
            opt(p.inversion_pressure_kpa, 3, "kPa"),
        ));
        rows.push((
            "after venting",
            p.vented_final_state.clone().unwrap_or_else(|| "-".into()),
        ));
    }
    for (k, v) in &rows {
        println!("{k:<22} {v}");
    }
    if !s.completed() {
        println!(
            "\nnote: the indentation path ended early; the results cover the path up to there."
        );
    }
    println!("\nfiles written to {}:", out.display());
    for f in files {
        println!("  {}", f.display());
    }
}
