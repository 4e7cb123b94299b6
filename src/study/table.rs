//! Sweep results as a table: one row per case, the coefficients and everything
//! `simulate --json` reports, flattened with the same names (`fourier.phi.amplitude_deg.1` is
//! the first harmonic). Formatting and parsing only; the CLI does the file I/O.

use super::regions;
use super::sweep::SweepRow;
use crate::analysis::RunSummary;
use serde_json::Value;
use std::collections::BTreeMap;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum TableError {
    #[error("{origin}: empty file (no header)")]
    Empty { origin: String },
    #[error("{origin}: header differs from {first}'s")]
    Header { origin: String, first: String },
    #[error("{origin}, line {line}: {message}")]
    Row {
        origin: String,
        line: usize,
        message: String,
    },
    #[error("case {index} appears in both {a} and {b}")]
    Duplicate { index: usize, a: String, b: String },
}

fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}.{}", i + 1), x, out);
            }
        }
        Value::Null => {
            out.insert(prefix.to_string(), String::new());
        }
        Value::String(s) => {
            out.insert(prefix.to_string(), s.clone());
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// The flattened fields of one summary. The outcome becomes three fixed columns.
pub fn summary_fields(s: &RunSummary) -> BTreeMap<String, String> {
    let mut v = serde_json::to_value(s).unwrap_or(Value::Null);
    let mut out = BTreeMap::new();
    let outcome = v.as_object_mut().and_then(|m| m.remove("outcome"));
    flatten("", &v, &mut out);
    let (kind, time, detail) = match &outcome {
        Some(Value::Object(m)) => (
            m.get("kind")
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string(),
            m.get("t").map(|t| t.to_string()).unwrap_or_default(),
            m.iter()
                .filter(|(k, _)| k.as_str() != "kind" && k.as_str() != "t")
                .map(|(k, x)| {
                    format!(
                        "{k}={}",
                        x.as_str().map(str::to_string).unwrap_or(x.to_string())
                    )
                })
                .collect::<Vec<_>>()
                .join(" "),
        ),
        _ => (String::new(), String::new(), String::new()),
    };
    out.insert("outcome".into(), kind);
    out.insert("outcome_time_s".into(), time);
    out.insert("outcome_detail".into(), detail);
    out
}

/// Columns that lead every row, in this order; the rest follow alphabetically.
const LEADING: &[&str] = &[
    "index",
    "coefficients.k_phi",
    "coefficients.k_theta",
    "coefficients.k_psi",
    "coefficients.m_max",
    "thesis_region",
    "region_agrees",
    "outcome",
    "pattern",
    "lift_to_weight",
    "power_loading_s_per_m",
];

/// The header: fixed, whatever the results (derived from the shape of a summary).
pub fn header() -> Vec<String> {
    let probe = crate::analysis::summary::empty_summary();
    let mut rest: Vec<String> = summary_fields(&probe)
        .into_keys()
        .filter(|k| !LEADING.contains(&k.as_str()))
        .collect();
    rest.sort();
    LEADING.iter().map(|s| s.to_string()).chain(rest).collect()
}

fn csv_escape(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One CSV line (no newline) for a row, in `header` order.
pub fn format_row(header: &[String], row: &SweepRow) -> String {
    let c = row.coefficients;
    let mut f = match &row.result {
        Ok(s) => summary_fields(s),
        Err(e) => {
            let mut m = BTreeMap::new();
            m.insert("outcome".into(), "error".into());
            m.insert("outcome_detail".into(), e.to_string());
            m
        }
    };
    f.insert("index".into(), row.index.to_string());
    for (k, v) in c.fields() {
        f.insert(format!("coefficients.{k}"), v.to_string());
    }
    let region = regions::thesis_region(c.k_theta, c.k_psi);
    f.insert(
        "thesis_region".into(),
        region.map(|r| r.to_string()).unwrap_or_default(),
    );
    let agrees = match (&row.result, region) {
        (Ok(s), Some(r)) => regions::check(r, s).agrees.to_string(),
        _ => String::new(),
    };
    f.insert("region_agrees".into(), agrees);
    header
        .iter()
        .map(|h| csv_escape(f.get(h).map(String::as_str).unwrap_or("")))
        .collect::<Vec<_>>()
        .join(",")
}

/// Splits one CSV line into fields (RFC 4180 quoting).
pub fn split_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A parsed sweep file: its header and its rows keyed by case index (the raw lines are kept,
/// so merging rewrites nothing).
#[derive(Debug, Clone)]
pub struct SweepTable {
    pub header: String,
    pub rows: BTreeMap<usize, String>,
}

/// Parses the text of a sweep CSV; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<SweepTable, TableError> {
    let mut lines = text.lines().enumerate();
    let header = match lines.next() {
        Some((_, h)) if !h.trim().is_empty() => h.to_string(),
        _ => {
            return Err(TableError::Empty {
                origin: origin.into(),
            });
        }
    };
    let cols = split_line(&header).len();
    if split_line(&header).first().map(String::as_str) != Some("index") {
        return Err(TableError::Row {
            origin: origin.into(),
            line: 1,
            message: "not a flapwing sweep file (first column must be `index`)".into(),
        });
    }
    let mut rows = BTreeMap::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields = split_line(line);
        let err = |message: String| TableError::Row {
            origin: origin.into(),
            line: i + 1,
            message,
        };
        if fields.len() != cols {
            return Err(err(format!("{} fields, header has {cols}", fields.len())));
        }
        let index: usize = fields[0]
            .parse()
            .map_err(|_| err(format!("bad index `{}`", fields[0])))?;
        if rows.insert(index, line.to_string()).is_some() {
            return Err(err(format!("case {index} appears twice")));
        }
    }
    Ok(SweepTable { header, rows })
}

/// Joins shard tables: same header, disjoint cases; rows come out in case order.
pub fn merge(tables: &[(String, SweepTable)]) -> Result<SweepTable, TableError> {
    let mut out = SweepTable {
        header: String::new(),
        rows: BTreeMap::new(),
    };
    let mut owner: BTreeMap<usize, &str> = BTreeMap::new();
    for (i, (origin, t)) in tables.iter().enumerate() {
        if i == 0 {
            out.header = t.header.clone();
        } else if t.header != out.header {
            return Err(TableError::Header {
                origin: origin.clone(),
                first: tables[0].0.clone(),
            });
        }
        for (&index, line) in &t.rows {
            if let Some(a) = owner.insert(index, origin) {
                return Err(TableError::Duplicate {
                    index,
                    a: a.to_string(),
                    b: origin.clone(),
                });
            }
            out.rows.insert(index, line.clone());
        }
    }
    Ok(out)
}

impl SweepTable {
    /// The file text: header, then rows in case order.
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(self.rows.len() * 512);
        s.push_str(&self.header);
        s.push('\n');
        for line in self.rows.values() {
            s.push_str(line);
            s.push('\n');
        }
        s
    }

    /// Case indices missing below the largest one seen (a lost shard shows here).
    pub fn gaps(&self, expected: Option<usize>) -> Vec<usize> {
        let n = expected.unwrap_or_else(|| self.rows.keys().next_back().map_or(0, |m| m + 1));
        (0..n).filter(|i| !self.rows.contains_key(i)).collect()
    }
}
