//! `report.md` and a self-contained `index.html` (plots beside it, no network) of a
//! reproduction.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use super::run::{Reproduction, NOT_YET};
use super::section::Section;
use crate::StudyError;

const PAPER: &str = "Multistable soft robot inspired by manta rays (the paper in \
                     shared/reference)";

fn header(r: &Reproduction) -> Vec<String> {
    let mut lines = vec![format!(
        "Meshes: cells {} mm, rows {} mm, actuator {} mm. Computed now: {}; read from an \
         earlier run: {}. Wall time of this run: {:.0} s.",
        r.meshes.cells,
        r.meshes.rows,
        r.meshes.actuator,
        list(&r.computed),
        list(&r.resumed),
        r.wall_s
    )];
    if r.quick {
        lines.insert(
            0,
            "QUICK RUN: coarse meshes, a first look only. At mesh 2.4 a row can vent to \
             another state than at 1.6; run `manta reproduce` without --quick for the numbers."
                .into(),
        );
    }
    for (name, why) in &r.failed {
        lines.push(format!("FAILED: section {name}: {why}"));
    }
    lines
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

fn markdown_section(s: &Section, md: &mut String) {
    let _ = writeln!(md, "## {}: {}\n\n{}\n", s.figure, s.title, s.setup);
    let _ = writeln!(md, "| quantity | paper | manta | verdict | note |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for c in &s.comparisons {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            c.quantity,
            c.paper,
            c.manta,
            c.verdict.as_str(),
            c.note
        );
    }
    let _ = writeln!(md);
    for p in &s.plots {
        let _ = writeln!(md, "![{}]({p})", s.figure);
    }
    let _ = writeln!(md, "\nSection wall time: {:.0} s.\n", s.wall_s);
}

/// The report as Markdown.
pub fn markdown(r: &Reproduction) -> String {
    let mut md = format!("# manta reproduce\n\n{PAPER}.\n\n");
    for line in header(r) {
        let _ = writeln!(md, "{line}\n");
    }
    for s in &r.sections {
        markdown_section(s, &mut md);
    }
    let _ = writeln!(md, "## Not reproduced yet\n");
    for (figure, why) in NOT_YET {
        let _ = writeln!(md, "- {figure}: {why}");
    }
    md
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn html_section(s: &Section, html: &mut String) {
    let _ = writeln!(
        html,
        "<h2>{}: {}</h2>\n<p>{}</p>\n<table>\n<tr><th>quantity</th><th>paper</th>\
         <th>manta</th><th>verdict</th><th>note</th></tr>",
        escape(&s.figure),
        escape(&s.title),
        escape(&s.setup)
    );
    for c in &s.comparisons {
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{v}\">{v}</td><td>{}</td></tr>",
            escape(&c.quantity),
            escape(&c.paper),
            escape(&c.manta),
            escape(&c.note),
            v = c.verdict.as_str()
        );
    }
    let _ = writeln!(html, "</table>");
    for p in &s.plots {
        let _ = writeln!(html, "<img src=\"{}\" alt=\"{}\">", escape(p), escape(p));
    }
    let _ = writeln!(
        html,
        "<p class=\"wall\">Section wall time: {:.0} s.</p>",
        s.wall_s
    );
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:2em auto;\
padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0}\
td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top;font-size:14px}\
th{background:#eee}.agree{background:#d8f0d8}.differ{background:#f6d5d0}\
.reported{background:#eef}img{max-width:100%;margin:.5em 0;border:1px solid #ddd}\
.banner{background:#fff3c4;padding:.5em 1em;border:1px solid #e0c060}.wall{color:#666}";

/// The report as one HTML page (the plots are files beside it).
pub fn html(r: &Reproduction) -> String {
    let mut html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>manta reproduce</title>\
         <style>{STYLE}</style></head><body>\n<h1>manta reproduce</h1>\n<p>{}.</p>\n",
        escape(PAPER)
    );
    for line in header(r) {
        let _ = writeln!(html, "<p class=\"banner\">{}</p>", escape(&line));
    }
    for s in &r.sections {
        html_section(s, &mut html);
    }
    let _ = writeln!(html, "<h2>Not reproduced yet</h2>\n<ul>");
    for (figure, why) in NOT_YET {
        let _ = writeln!(html, "<li>{}: {}</li>", escape(figure), escape(why));
    }
    let _ = writeln!(html, "</ul>\n</body></html>");
    html
}

/// Writes `report.md`, `index.html` and `reproduce.json` into `dir` (each atomically).
pub fn write_report(r: &Reproduction, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let files = [
        ("report.md", markdown(r)),
        ("index.html", html(r)),
        ("reproduce.json", manta_output::try_to_json_pretty(r)?),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        manta_output::write_file_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{Comparison, ReproduceOptions, Verdict};

    #[test]
    fn the_report_tables_every_comparison_and_escapes_html() {
        let section = Section {
            name: "cells".into(),
            figure: "Fig. 2b(i)".into(),
            title: "cells".into(),
            setup: "mesh <0.8> mm".into(),
            comparisons: vec![Comparison::new(
                "class",
                "bistable",
                "metastable & more".into(),
                Verdict::Differ,
                "why",
            )],
            plots: vec!["cells/cells_force.png".into()],
            wall_s: 1.0,
            key: serde_json::Value::Null,
        };
        let r = Reproduction {
            quick: true,
            meshes: ReproduceOptions { quick: true }.meshes(),
            sections: vec![section],
            computed: vec!["cells".into()],
            resumed: Vec::new(),
            failed: vec![("rows".into(), "no convergence".into())],
            wall_s: 2.0,
        };
        let md = markdown(&r);
        assert!(md.contains("| class | bistable | metastable & more | differ | why |"));
        assert!(md.contains("QUICK RUN") && md.contains("FAILED: section rows"));
        assert!(md.contains("![Fig. 2b(i)](cells/cells_force.png)"));
        for (figure, _) in NOT_YET {
            assert!(md.contains(figure), "{figure}");
        }
        let html = html(&r);
        assert!(html.contains("mesh &lt;0.8&gt; mm") && html.contains("metastable &amp; more"));
        assert!(html.contains("<td class=\"differ\">differ</td>"));
        assert!(html.contains("<img src=\"cells/cells_force.png\""));
    }
}
