//! The manta fin of the paper (its section IV, Fig. 3a, 3b, 3d): a half manta, a thin TPU sheet
//! with a manta-like outline whose root edge is clamped to the body, domes with their chambers
//! on a square UC grid in rows counted from the leading edge, each row one row actuator on its
//! own inlet: the first rows bistable (zone 1 of height `h1` on the root side of the span,
//! zone 2 of height `h2 = h1 + offset` outboard), the last ones metastable.
//!
//! Choices where the paper is silent (each a field of [`FinDesign`]):
//! * the outline: [`planform::default_outline`], root chord 140 mm and span 150 mm (a half
//!   disc 1.07 root chords across, with a swept leading edge and a rounded tip);
//! * the grid: along each span band of one cell the rows start `margin` (2 mm) behind the
//!   leading edge, so that the rows follow its sweep; a cell whose square leaves the outline
//!   ends its row. The default has 20 domes: 6, 5, 5 in the bistable rows, 3 and 1 in the
//!   metastable ones (UC = 24 mm);
//! * the zones: zone 1 holds the cells whose centre lies within `zone_split` (half) of the
//!   span from the root; `h2 = h1 + 1` (the paper's text; its caption's `h1 > h2` is a
//!   negative `h2_offset`);
//! * P1 and P2 on the leading edge at half the span and at the span (the tip), their vertical
//!   displacements read at the nearest outline nodes; `RS = 2 span + body width`, body width
//!   80 mm, so `RS = 380 mm`.
//!
//! The study ([`run`]): for every subset of active bistable rows (the empty set included), the
//! active inlets are inflated together from the as-made fin, held and vented
//! ([`crate::protocols::inflate_and_vent`]); the vented state is certified. A design is fully
//! multistable when every subset leaves exactly the domes of its rows inverted and stable.
//! The criterion of the all-active state is reported both ways,
//! `F = ((0.3 RS - P2) + (0.15 RS - P1)) / RS` (the paper's, where overshooting scores below
//! meeting the targets) and `F_distance = (|0.3 RS - P2| + |0.15 RS - P1|) / RS`.

pub mod burst;
pub mod burst_report;
mod design;
pub mod planform;
pub mod report;
mod study;

pub use burst::{FinBurst, FinBurstOptions};
pub use burst_report::write_fin_burst;
pub use design::{FinDesign, FinDome};
pub use report::{write_fin, FinSummary};
pub use study::{all_subsets, criterion, run, FinOptions, FinResult, FinState};
