//! `results.csv`: one row per sample, ordered by index. Columns: `index`, the grid and dispersion
//! keys (their values), `status` (`ok`, `invalid`: the draws make an invalid scenario, `error`:
//! the run could not start), `stable`, `pass` (ok, stable and every threshold met), the
//! [`METRICS`] (the sample's `summary.json` figures; arrays as `name[i]`) and `error`.
//!
//! Deterministic: no wall time, no real-time factor, no timestamp; numbers in Rust's shortest
//! round-trip form; an absent value is an empty field. Written with the `csv` crate (RFC 4180
//! quoting), so `merge` can read shards back and write the same bytes a single run does.
//!
//! May use [`crate::headless::output`], `csv`, `toml` and the siblings only.

use std::path::Path;

use super::spec::Spec;
use super::BatchError;
use crate::headless::output::Summary;

/// The metric columns, in order: `summary.json` keys without the wall-clock ones.
pub const METRICS: [&str; 20] = [
    "max_position_error_m",
    "rms_position_error_m",
    "final_position_error_m",
    "max_attitude_error",
    "max_velocity_error_m_s",
    "max_angular_velocity_error_rad_s",
    "hover_thrust_n",
    "final_thrust_n",
    "estimated_mass_kg",
    "estimator_settling_time_s",
    "estimated_force_n[0]",
    "estimated_force_n[1]",
    "estimated_force_n[2]",
    "estimated_torque_nm[0]",
    "estimated_torque_nm[1]",
    "estimated_torque_nm[2]",
    "final_position_ned_m[0]",
    "final_position_ned_m[1]",
    "final_position_ned_m[2]",
    "sim_time_s",
];

/// The metric values of a summary, in [`METRICS`] order.
pub fn metric_values(s: &Summary) -> [Option<f64>; 20] {
    let f = s.estimated_force_n;
    let t = s.estimated_torque_nm;
    let p = s.final_position_ned_m;
    [
        Some(s.max_position_error_m),
        Some(s.rms_position_error_m),
        Some(s.final_position_error_m),
        Some(s.max_attitude_error),
        Some(s.max_velocity_error_m_s),
        Some(s.max_angular_velocity_error_rad_s),
        Some(s.hover_thrust_n),
        Some(s.final_thrust_n),
        s.estimated_mass_kg,
        s.estimator_settling_time_s,
        f.map(|v| v[0]),
        f.map(|v| v[1]),
        f.map(|v| v[2]),
        t.map(|v| v[0]),
        t.map(|v| v[1]),
        t.map(|v| v[2]),
        Some(p[0]),
        Some(p[1]),
        Some(p[2]),
        Some(s.sim_time_s),
    ]
}

/// A value as a CSV field: numbers in shortest round-trip form, strings as they are.
pub fn format_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format_f64(*f),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// f64 in Rust's shortest round-trip form (`NaN`, `inf`, `-inf` as Rust prints them).
pub fn format_f64(f: f64) -> String {
    format!("{f}")
}

/// The header of a campaign's `results.csv`.
pub fn header(spec: &Spec) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(spec.value_keys());
    h.extend(["status", "stable", "pass"].map(String::from));
    h.extend(METRICS.iter().map(|m| m.to_string()));
    h.push("error".to_string());
    h
}

/// One row of `results.csv`: the sample index and every field (index included), as written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResultRow {
    /// Sample index.
    pub index: usize,
    /// The fields, in [`header`] order.
    pub fields: Vec<String>,
}

/// How a sample ended.
pub enum Outcome<'a> {
    /// It ran (perhaps diverging: `summary.stable` false); `failure` = why it stopped early.
    Ran {
        /// Its summary.
        summary: &'a Summary,
        /// The runner's reason for stopping early, if any.
        failure: Option<&'a str>,
    },
    /// Its draws make an invalid scenario.
    Invalid(&'a str),
    /// The run could not start.
    Error(&'a str),
}

/// The row of sample `index` with `values` (in [`Spec::value_keys`] order).
pub fn make_row(
    spec: &Spec,
    index: usize,
    values: &[(String, toml::Value)],
    outcome: Outcome<'_>,
) -> ResultRow {
    let mut f = vec![index.to_string()];
    f.extend(values.iter().map(|(_, v)| format_value(v)));
    let empty = || std::iter::repeat_n(String::new(), METRICS.len());
    match outcome {
        Outcome::Ran { summary, failure } => {
            let m = metric_values(summary);
            let pass = summary.stable
                && spec.thresholds.iter().all(|t| {
                    let k = METRICS.iter().position(|n| *n == t.metric);
                    t.passes(k.and_then(|k| m[k]))
                });
            f.push("ok".into());
            f.push(summary.stable.to_string());
            f.push(pass.to_string());
            f.extend(m.iter().map(|v| v.map(format_f64).unwrap_or_default()));
            f.push(failure.unwrap_or("").to_string());
        }
        Outcome::Invalid(msg) | Outcome::Error(msg) => {
            let status = if matches!(outcome, Outcome::Invalid(_)) {
                "invalid"
            } else {
                "error"
            };
            f.extend([status.to_string(), "false".into(), "false".into()]);
            f.extend(empty());
            f.push(msg.to_string());
        }
    }
    ResultRow { index, fields: f }
}

/// Write `header` and `rows` (already ordered) to `path`.
pub fn write_csv(path: &Path, header: &[String], rows: &[ResultRow]) -> Result<(), BatchError> {
    let io = |e: csv::Error| BatchError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_path(path)
        .map_err(io)?;
    w.write_record(header).map_err(io)?;
    for r in rows {
        w.write_record(&r.fields).map_err(io)?;
    }
    w.flush().map_err(|e| BatchError::io(path, e))
}

/// Read a `results.csv` back: its header and rows (the index parsed from the first field).
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<ResultRow>), BatchError> {
    let bad = |message: String| BatchError::Csv {
        path: path.to_path_buf(),
        message,
    };
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| bad(e.to_string()))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    if header.first().map(String::as_str) != Some("index") {
        return Err(bad("the first column is not `index`".into()));
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let fields: Vec<String> = rec.iter().map(String::from).collect();
        let index = fields[0]
            .parse::<usize>()
            .map_err(|_| bad(format!("row index {:?} is not a number", fields[0])))?;
        rows.push(ResultRow { index, fields });
    }
    Ok((header, rows))
}
