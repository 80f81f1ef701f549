//! One section of the report: a figure of the paper, its statements beside manta's numbers.

use serde::{Deserialize, Serialize};

/// Whether manta's number agrees with the paper's statement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Agree,
    Differ,
    /// The paper prints no number to compare with (a plot only): manta's value is reported.
    Reported,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Agree => "agree",
            Verdict::Differ => "differ",
            Verdict::Reported => "reported",
        }
    }

    /// `Agree` when `same`, else `Differ`.
    pub fn of(same: bool) -> Self {
        if same {
            Verdict::Agree
        } else {
            Verdict::Differ
        }
    }
}

/// One line of a section's table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub quantity: String,
    pub paper: String,
    pub manta: String,
    pub verdict: Verdict,
    /// Where they differ: the modelling choice that moves it, or what the number means.
    pub note: String,
}

impl Comparison {
    pub fn new(quantity: &str, paper: &str, manta: String, verdict: Verdict, note: &str) -> Self {
        Comparison {
            quantity: quantity.into(),
            paper: paper.into(),
            manta,
            verdict,
            note: note.into(),
        }
    }
}

/// A finished section, kept as `NAME/section.json` in the report directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Directory name inside the report.
    pub name: String,
    /// The paper's figure, e.g. "Fig. 2b(i)".
    pub figure: String,
    pub title: String,
    /// What was run (meshes, designs), in words.
    pub setup: String,
    pub comparisons: Vec<Comparison>,
    /// Plots (PNG) relative to the report directory.
    pub plots: Vec<String>,
    pub wall_s: f64,
    /// The parameters the section was computed with; a rerun with others recomputes it.
    pub key: serde_json::Value,
}
