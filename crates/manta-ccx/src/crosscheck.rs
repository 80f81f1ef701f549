//! The dome cell indentation test in manta and in CalculiX on the same model (same corner
//! nodes, supports, patch displacement and material), with both curves' features, their
//! differences, both wall times, both curves as CSV and one plot.
//!
//! Shells: CalculiX gets quadratic S6 triangles on manta's corner nodes (its linear S3,
//! expanded to one layer of wedges, locks in bending). Solids: both run C3D10 on one mesh.
//! CalculiX follows the patch displacement in fixed increments (it has no Riks under
//! prescribed displacement), manta its indentation path (displacement control, arc-length
//! through snap-backs).
//!
//! Material: `*ELASTIC` under NLGEOM is St. Venant-Kirchhoff in 3D, and CalculiX expands S6
//! into a layer of C3D15 wedges, so the whole thickness carries that law. 3D St. Venant-Kirchhoff
//! loses ellipticity in compression (nu = 0.45, S33 = 0, from the acoustic tensor to 0.01: at a
//! stretch of 0.70 uniaxially, 0.80 with a hoop stretch of 0.90, 0.85 equibiaxially). At
//! h = 6.5 the compressed outer surface at the patch circle gets there (meridional stretch
//! about 0.85, hoop about 0.9, at 2.76 mm on the default mesh 0.8) and CalculiX stops in a local
//! mode: the outer-surface nodes of the circle slide round it (about 0.09 mm, against 0.01 mm
//! at the mid-surface). manta's Kirchhoff-Love element has no through-thickness law to lose
//! (its bending moduli are linear). With `MaterialLaw::NeoHookean` both sides are neo-Hookean
//! with the same shear and bulk moduli, which stays elliptic: manta's plane-stress
//! `mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2` membrane (bending still linear), CalculiX's
//! `*HYPERELASTIC, NEO HOOKE` `C10 (I1_bar - 3) + (J - 1)^2 / D1` through the thickness; the two
//! agree to first order in the strain only.
//!
//! Files (in the directory given): `dome_ccx.inp` (and CalculiX's `dome_ccx.*` results and
//! `dome_ccx.log`), `manta_curve.csv`, `calculix_curve.csv` (`displacement_mm,force_N`),
//! `crosscheck.png`.

use std::path::{Path, PathBuf};

use manta_inp::writer::{render_with, ExportMaterial};
use manta_output::{write_plot, LinePlot, Series, SeriesStyle};
use manta_studies::dome::indentation::{self, IndentationOptions};
use manta_studies::dome::solid::{self, DEFAULT_LAYERS};
use manta_studies::dome::{curve_features, DomeCell, MaterialLaw};
use serde::Serialize;

use crate::calculix::{ccx_available, run_ccx};
use crate::export::{dome_deck, DeckElement, DomeDeck, DomeDeckOptions, DEFAULT_INCREMENTS};
use crate::CcxError;

/// Name of the deck (and of CalculiX's result files) in the output directory.
pub const DECK_NAME: &str = "dome_ccx";

/// Options of the cross-check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrosscheckOptions {
    /// Shell (manta's KL triangle against CalculiX S6) or solid (C3D10 in both).
    pub element: DeckElement,
    /// Solid elements through the thickness (solids only).
    pub layers: usize,
    /// Fixed increments of the CalculiX step over the depth 2.2 h.
    pub increments: usize,
    /// CalculiX automatic incrementation instead of fixed increments: increments of
    /// 2.2 h / `increments` at most, cut down to this fraction of the depth where Newton does
    /// not converge; up to 20 x `increments` increments.
    pub ccx_min_increment: Option<f64>,
    /// Threads for CalculiX (OMP_NUM_THREADS); manta's factorisation is sequential.
    pub ccx_threads: usize,
}

impl Default for CrosscheckOptions {
    fn default() -> Self {
        CrosscheckOptions {
            element: DeckElement::Shell,
            layers: DEFAULT_LAYERS,
            increments: DEFAULT_INCREMENTS,
            ccx_min_increment: None,
            ccx_threads: 1,
        }
    }
}

impl CrosscheckOptions {
    /// Checks the options against `cell` (its material): everything that needs no
    /// computation.
    pub fn validate(&self, cell: &DomeCell) -> Result<(), CcxError> {
        if self.increments == 0 || self.ccx_threads == 0 {
            return Err(CcxError::invalid(
                "invalid --increments / --ccx-threads: expected >= 1",
            ));
        }
        if cell.material == MaterialLaw::NeoHookean && self.element == DeckElement::Solid {
            return Err(CcxError::invalid("invalid --material neo-hookean with --element solid: the crosscheck writes neo-Hookean decks for shells only"));
        }
        if let Some(m) = self.ccx_min_increment {
            let largest = 1.0 / self.increments as f64;
            if !(m > 0.0 && m <= largest) {
                return Err(CcxError::Invalid(format!("invalid --ccx-min-increment {m}: expected 0 < fraction <= 1 / --increments = {largest}")));
            }
        }
        Ok(())
    }
}

/// Features of one curve and the wall time that produced it.
#[derive(Clone, Debug, Serialize)]
pub struct Side {
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: Option<f64>,
    pub peak_displacement_mm: Option<f64>,
    #[serde(rename = "min_force_N")]
    pub min_force_n: Option<f64>,
    pub zero_crossings_mm: Vec<f64>,
    pub wall_s: f64,
    /// Last displacement reached (mm) and whether the full depth was reached.
    pub final_displacement_mm: f64,
    pub completed: bool,
    pub note: String,
    #[serde(skip)]
    pub curve: Vec<(f64, f64)>,
}

/// The result of a cross-check (the JSON summary).
#[derive(Serialize)]
pub struct CrosscheckSummary {
    pub element: String,
    /// `svk` or `neo-hookean` (both sides).
    pub material: String,
    pub manta: Side,
    /// `None` when `ccx` is not installed.
    pub calculix: Option<Side>,
    /// CalculiX wall time / manta wall time.
    pub speedup: Option<f64>,
    /// Relative differences (CalculiX - manta) / |manta|.
    pub peak_force_rel_diff: Option<f64>,
    pub zero_crossings_rel_diff: Vec<f64>,
    pub deck: String,
    pub plot: Option<String>,
    pub nodes_manta: usize,
    pub nodes_calculix: usize,
    /// What the user should hear of (e.g. that `ccx` is missing); not in the JSON.
    #[serde(skip)]
    pub notes: Vec<String>,
}

fn side(
    curve: Vec<(f64, f64)>,
    breaks: &[usize],
    wall_s: f64,
    completed: bool,
    note: String,
) -> Side {
    let d: Vec<f64> = curve.iter().map(|p| p.0).collect();
    let f: Vec<f64> = curve.iter().map(|p| p.1).collect();
    let feat = curve_features(&d, &f, 1e-3, breaks);
    Side {
        peak_force_n: feat.peak.map(|p| p.1),
        peak_displacement_mm: feat.peak.map(|p| p.0),
        min_force_n: feat.minimum.map(|p| p.1),
        zero_crossings_mm: feat.zero_crossings.clone(),
        wall_s,
        final_displacement_mm: d.last().copied().unwrap_or(0.0),
        completed,
        note,
        curve,
    }
}

fn rel(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some((b? - a?) / a?.abs())
}

/// Runs the cross-check of `cell` (valid, see [`DomeCell::validate`]) and writes its files
/// into `out`; paths in the summary and notes name `shown_dir` in place of `out` (where the
/// files end up when `out` is a staging directory). Without `ccx` only manta's side is run.
pub fn run(
    cell: &DomeCell,
    opts: &CrosscheckOptions,
    out: &Path,
    shown_dir: &Path,
) -> Result<CrosscheckSummary, CcxError> {
    opts.validate(cell)?;
    let c = Crosscheck {
        cell,
        opts,
        out,
        shown_dir,
        quadratic: opts.element == DeckElement::Shell,
        neo_hookean: cell.material == MaterialLaw::NeoHookean,
    };
    let (d, deck_path) = c.write_deck()?;
    let (manta, nodes_manta) = c.run_manta()?;
    let mut notes = Vec::new();
    let calculix = if ccx_available() {
        Some(c.run_calculix(&d)?)
    } else {
        notes.push(format!("ccx (CalculiX) is not installed: only the manta side was run; install calculix-ccx and rerun, or run {} yourself", c.shown(&deck_path)));
        None
    };
    let plot = c.plot(&manta, calculix.as_ref());
    c.write_curves(&manta, calculix.as_ref())?;
    let png = out.join("crosscheck.png");
    write_plot(&plot, &png, None)?;
    Ok(CrosscheckSummary {
        element: match opts.element {
            DeckElement::Shell => "shell".into(),
            DeckElement::Solid => "solid".into(),
        },
        material: if c.neo_hookean { "neo-hookean" } else { "svk" }.into(),
        speedup: calculix.as_ref().map(|c| c.wall_s / manta.wall_s),
        peak_force_rel_diff: calculix
            .as_ref()
            .and_then(|c| rel(manta.peak_force_n, c.peak_force_n)),
        zero_crossings_rel_diff: calculix
            .as_ref()
            .map(|c| {
                manta
                    .zero_crossings_mm
                    .iter()
                    .zip(&c.zero_crossings_mm)
                    .map(|(m, x)| (x - m) / m.abs())
                    .collect()
            })
            .unwrap_or_default(),
        deck: c.shown(&deck_path),
        plot: Some(c.shown(&png)),
        nodes_manta,
        nodes_calculix: d.deck.nodes.len(),
        manta,
        calculix,
        notes,
    })
}

/// What every step of one cross-check shares: its inputs and the model variant they select.
struct Crosscheck<'a> {
    cell: &'a DomeCell,
    opts: &'a CrosscheckOptions,
    out: &'a Path,
    shown_dir: &'a Path,
    /// S6 shells (CalculiX's side of manta's KL triangle) rather than C3D10 solids.
    quadratic: bool,
    neo_hookean: bool,
}

impl Crosscheck<'_> {
    /// `p` as the user will find it: under `shown_dir` in place of `out`.
    fn shown(&self, p: &Path) -> String {
        match p.strip_prefix(self.out) {
            Ok(rel) => self.shown_dir.join(rel).display().to_string(),
            Err(_) => p.display().to_string(),
        }
    }

    /// Builds the CalculiX deck of the cell and writes it into `out`; returns it and its path.
    fn write_deck(&self) -> Result<(DomeDeck, PathBuf), CcxError> {
        let opts = self.opts;
        // the deck is built for the St. Venant-Kirchhoff twin of the cell (same moduli) and the
        // material card is chosen when it is written
        let svk_twin = DomeCell {
            material: MaterialLaw::Svk,
            ..self.cell.clone()
        };
        let deck_opts = DomeDeckOptions {
            element: opts.element,
            quadratic: self.quadratic,
            layers: opts.layers,
            increments: opts.increments,
        };
        let mut d = dome_deck(&svk_twin, &deck_opts)?;
        let material = if self.neo_hookean {
            for h in &mut d.deck.heading {
                *h = h.replace(
                    "St.Venant-Kirchhoff",
                    "neo-Hookean, *HYPERELASTIC NEO HOOKE",
                );
            }
            ExportMaterial::NeoHooke
        } else {
            ExportMaterial::StVenantKirchhoff
        };
        if let Some(m) = opts.ccx_min_increment {
            d.deck.min_increment = Some(m);
            d.deck.max_increments = 20 * opts.increments;
        }
        let deck_path = self.out.join(format!("{DECK_NAME}.inp"));
        manta_output::write_file_atomic(&deck_path, render_with(&d.deck, material).as_bytes())?;
        Ok((d, deck_path))
    }

    /// Runs manta's indentation test on the same model; returns its side and its node count.
    fn run_manta(&self) -> Result<(Side, usize), CcxError> {
        let cell = self.cell;
        let res = match self.opts.element {
            DeckElement::Shell => indentation::run(cell, &IndentationOptions::default())?,
            DeckElement::Solid => {
                solid::run(cell, self.opts.layers, &IndentationOptions::default())
                    .map_err(|e| CcxError::Invalid(e.to_string()))?
                    .0
            }
        };
        let curve: Vec<(f64, f64)> = res
            .curve
            .iter()
            .map(|p| (p.displacement_mm, p.force_n))
            .collect();
        let manta = side(
            curve,
            &res.jump_ends,
            res.wall_s,
            res.path_end.completed(),
            format!(
                "{} ({} DOFs, {} Newton iterations)",
                res.termination, res.dofs, res.newton_iterations
            ),
        );
        Ok((manta, res.nodes))
    }

    /// Runs `ccx` on the deck `d` written into `out`; returns CalculiX's side.
    fn run_calculix(&self, d: &DomeDeck) -> Result<Side, CcxError> {
        let run = run_ccx(
            self.out,
            DECK_NAME,
            d.depth_mm,
            self.opts.ccx_threads,
            self.shown_dir,
        )?;
        let mut note = run.note;
        if !run.completed && self.quadratic && !self.neo_hookean {
            note.push_str("; the S6 expansion is 3D St. Venant-Kirchhoff, which loses ellipticity where the outer surface is compressed (at the patch circle): --material neo-hookean runs both sides neo-Hookean");
        }
        Ok(side(run.curve, &[], run.wall_s, run.completed, note))
    }

    /// The plot of both curves (CalculiX's when it ran).
    fn plot(&self, manta: &Side, calculix: Option<&Side>) -> LinePlot {
        let (quadratic, neo_hookean) = (self.quadratic, self.neo_hookean);
        let mut plot = LinePlot {
            title: format!(
                "dome cell indentation, h = {} mm: manta vs CalculiX",
                self.cell.height
            ),
            x_label: "apex displacement [mm]".into(),
            y_label: "indenter force [N]".into(),
            hlines: vec![(0.0, String::new())],
            ..Default::default()
        };
        plot.series.push(Series {
            label: match (quadratic, neo_hookean) {
                (true, false) => "manta (KL shell)",
                (true, true) => "manta (KL shell, neo-Hookean)",
                (false, _) => "manta (C3D10)",
            }
            .into(),
            points: manta.curve.clone(),
            style: SeriesStyle::Solid,
        });
        if let Some(c) = calculix {
            let label = match (quadratic, neo_hookean) {
                (true, false) => "CalculiX S6 (NLGEOM)",
                (true, true) => "CalculiX S6 (NLGEOM, NEO HOOKE)",
                (false, _) => "CalculiX C3D10 (NLGEOM)",
            };
            plot.series.push(Series {
                label: label.into(),
                points: c.curve.clone(),
                style: SeriesStyle::Dashed,
            });
        }
        plot
    }

    /// Writes `manta_curve.csv` and (when CalculiX ran) `calculix_curve.csv` into `out`.
    fn write_curves(&self, manta: &Side, calculix: Option<&Side>) -> Result<(), CcxError> {
        for (name, s) in [("manta", Some(manta)), ("calculix", calculix)] {
            let Some(s) = s else { continue };
            let mut text = String::from("displacement_mm,force_N\n");
            for (x, y) in &s.curve {
                text.push_str(&format!("{x},{y}\n"));
            }
            let path = self.out.join(format!("{name}_curve.csv"));
            manta_output::write_file_atomic(&path, text.as_bytes()).map_err(|source| {
                CcxError::Write {
                    what: format!("writing {}", self.shown(&path)),
                    source,
                }
            })?;
        }
        Ok(())
    }
}
