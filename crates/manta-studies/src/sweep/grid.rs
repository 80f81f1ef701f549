//! The grid of a sweep: one or two fields of [`FinDesign`], each over a list of values, their
//! Cartesian product in a fixed order, and the deterministic shards of it.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::fin::FinDesign;
use crate::StudyError;

/// Most values of one swept field.
const MAX_VALUES: usize = 1000;

/// Values of a range closer than this (relative to the step) to `stop` still count.
const RANGE_SLACK: f64 = 1e-9;

/// `text` in double quotes, shortened if long.
fn quoted(text: &str) -> String {
    format!("\"{}\"", manta_output::shorten(text))
}

/// One swept field of the fin design and its values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepParam {
    /// A field of [`FinDesign`] (`uc` is accepted for `cell`).
    pub field: String,
    pub values: Vec<f64>,
}

/// The unit of a numeric field of [`FinDesign`], `""` for a count or a ratio.
fn unit(field: &str) -> &'static str {
    match field {
        "youngs" => "MPa",
        "density" => "t_per_mm3",
        "poisson" | "zone_split" | "p1_span_fraction" | "p2_span_fraction"
        | "sheet_size_factor" | "rows" | "bistable_rows" => "",
        _ => "mm",
    }
}

/// `v` to 12 significant digits, so that `5 + 0.5 k` is 5.5 and not 5.499999999999999, at any
/// scale (a density in t/mm^3 as well as a length in mm).
fn significant(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// `start:stop:step` (inclusive of `stop`) or a comma-separated list.
fn parse_values(field: &str, text: &str) -> Result<Vec<f64>, StudyError> {
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                StudyError::invalid(
                    &format!("sweep value of {field}"),
                    quoted(s),
                    "a finite number",
                )
            })
    };
    let parts: Vec<&str> = text.split(':').collect();
    let values = match parts.as_slice() {
        [start, stop, step] => {
            let (a, b, h) = (number(start)?, number(stop)?, number(step)?);
            if !(h > 0.0 && b >= a) {
                return Err(StudyError::invalid(
                    &format!("sweep range of {field}"),
                    text,
                    "start:stop:step with stop >= start and step > 0",
                ));
            }
            let n = ((b - a) / h + RANGE_SLACK).floor();
            if n >= MAX_VALUES as f64 {
                return Err(StudyError::invalid(
                    &format!("sweep range of {field}"),
                    text,
                    &format!("at most {MAX_VALUES} values"),
                ));
            }
            (0..=n as usize)
                .map(|k| significant(a + k as f64 * h))
                .collect()
        }
        [_] => text.split(',').map(number).collect::<Result<Vec<_>, _>>()?,
        _ => {
            return Err(StudyError::invalid(
                &format!("sweep values of {field}"),
                quoted(text),
                "start:stop:step or a comma-separated list",
            ))
        }
    };
    if let Some(w) = values
        .iter()
        .enumerate()
        .find(|(k, v)| values[..*k].contains(v))
    {
        return Err(StudyError::invalid(
            &format!("sweep values of {field}"),
            w.1,
            "distinct values (this one is given twice)",
        ));
    }
    if values.is_empty() || values.len() > MAX_VALUES {
        return Err(StudyError::invalid(
            &format!("sweep values of {field}"),
            values.len(),
            &format!("1 to {MAX_VALUES} values"),
        ));
    }
    Ok(values)
}

impl SweepParam {
    /// `name=start:stop:step` or `name=v1,v2,...`; `name` a numeric field of the fin design.
    pub fn parse(text: &str) -> Result<SweepParam, StudyError> {
        Self::parse_flag(text, "--param")
    }

    /// As [`SweepParam::parse`], errors naming `flag` (`--param`, `--set`).
    pub fn parse_flag(text: &str, flag: &str) -> Result<SweepParam, StudyError> {
        let Some((name, values)) = text.split_once('=') else {
            return Err(StudyError::invalid(
                flag,
                quoted(text),
                "name=start:stop:step or name=v1,v2,...",
            ));
        };
        let field = match name.trim() {
            "uc" => "cell".to_string(),
            other => other.replace('-', "_"),
        };
        let values = parse_values(&field, values)?;
        let p = SweepParam { field, values };
        p.check_field(flag)?;
        Ok(p)
    }

    /// The field is a number of the fin design.
    fn check_field(&self, flag: &str) -> Result<(), StudyError> {
        let base = serde_json::to_value(FinDesign::default()).expect("a design serialises");
        match base.get(&self.field) {
            Some(Value::Number(_)) => Ok(()),
            _ => Err(StudyError::invalid(
                &format!("{flag} field"),
                quoted(&self.field),
                "a numeric field of the fin design (uc or cell, h1, h2_offset, zone_split, \
                 metastable_height, thickness, radius, root_chord, span, mesh_size, ...)",
            )),
        }
    }

    /// Column name in `sweep.csv`, with the unit (`uc_mm` for the cell size).
    pub fn column(&self) -> String {
        let name = if self.field == "cell" {
            "uc"
        } else {
            &self.field
        };
        match unit(&self.field) {
            "" => name.to_string(),
            u => format!("{name}_{u}"),
        }
    }
}

/// The design of `base` with the swept fields set to `values`; a value the field cannot hold
/// (a fraction for a count) is an error naming it.
pub fn design_at(
    base: &FinDesign,
    params: &[SweepParam],
    values: &[f64],
) -> Result<FinDesign, StudyError> {
    let mut v = serde_json::to_value(base).expect("a design serialises");
    for (p, &x) in params.iter().zip(values) {
        let number =
            if unit(&p.field).is_empty() && matches!(p.field.as_str(), "rows" | "bistable_rows") {
                if x.fract() != 0.0 || x < 0.0 {
                    return Err(StudyError::invalid(&p.field, x, "a whole number >= 0"));
                }
                Value::from(x as u64)
            } else {
                Value::from(x)
            };
        v[&p.field] = number;
    }
    serde_json::from_value(v).map_err(|e| StudyError::Invalid(format!("sweep design: {e}")))
}

/// Every point of the grid (the first field outermost), in a fixed order.
pub fn grid_points(params: &[SweepParam]) -> Vec<Vec<f64>> {
    params.iter().fold(vec![vec![]], |points, p| {
        points
            .iter()
            .flat_map(|pt| {
                p.values.iter().map(move |&x| {
                    let mut q = pt.clone();
                    q.push(x);
                    q
                })
            })
            .collect()
    })
}

/// Part `index` of `count` of a sweep (`--shard i/n`): points `k` with `k mod n = i`, so that
/// the parts are disjoint, cover the grid and mix cheap and costly designs alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl Shard {
    /// `i/n` with `0 <= i < n`.
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let bad = || {
            StudyError::invalid(
                "--shard",
                quoted(text),
                "i/n with 0 <= i < n (e.g. 0/4: the first of four parts)",
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    pub fn holds(&self, point: usize) -> bool {
        point % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_their_end_and_print_round() {
        let p = SweepParam::parse("h1=5:7:0.5").unwrap();
        assert_eq!(p.values, vec![5.0, 5.5, 6.0, 6.5, 7.0]);
        assert_eq!(SweepParam::parse("uc=20:24:1").unwrap().column(), "uc_mm");
        assert_eq!(
            SweepParam::parse("zone-split=0.3,0.5").unwrap().column(),
            "zone_split"
        );
        let p = SweepParam::parse("h1=0.1:0.3:0.1").unwrap();
        assert_eq!(p.values, vec![0.1, 0.2, 0.3]);
        // a density in t/mm^3: steps far below 1e-9 stay distinct
        let p = SweepParam::parse("density=1.1e-9:1.3e-9:1e-10").unwrap();
        assert_eq!(p.values, vec![1.1e-9, 1.2e-9, 1.3e-9]);
    }

    #[test]
    fn bad_params_name_what_is_wrong() {
        for (text, needle) in [
            ("h1", "name=start"),
            ("wingspan=1:2:1", "wingspan"),
            ("outline=1,2", "outline"),
            ("h1=7:5:1", "stop >= start"),
            ("h1=5:7:0", "step > 0"),
            ("h1=0:1e9:1", "at most 1000"),
            ("h1=5,x", "\"x\""),
            ("h1=5,6,5", "given twice"),
        ] {
            let e = SweepParam::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }

    #[test]
    fn designs_take_the_grid_values_and_counts_stay_whole() {
        let params = vec![
            SweepParam::parse("uc=20,24").unwrap(),
            SweepParam::parse("rows=4,5").unwrap(),
        ];
        let pts = grid_points(&params);
        assert_eq!(
            pts,
            vec![
                vec![20.0, 4.0],
                vec![20.0, 5.0],
                vec![24.0, 4.0],
                vec![24.0, 5.0]
            ]
        );
        let d = design_at(&FinDesign::default(), &params, &pts[1]).unwrap();
        assert_eq!((d.cell, d.rows), (20.0, 5));
        let e = design_at(&FinDesign::default(), &params, &[20.0, 4.5]).unwrap_err();
        assert!(e.to_string().contains("rows = 4.5"), "{e}");
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_grid() {
        let n = 3;
        let shards: Vec<Shard> = (0..n)
            .map(|i| Shard::parse(&format!("{i}/{n}")).unwrap())
            .collect();
        for k in 0..25 {
            assert_eq!(shards.iter().filter(|s| s.holds(k)).count(), 1);
        }
        for bad in ["3/3", "1", "a/2", "0/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
