//! The campaign file of `octolink batch` (docs/batch.md): base scenario, fixed overrides,
//! dispersions, grid, thresholds. [`Spec::parse`] reads the text alone (no file access: `merge`
//! rebuilds the report from the copy kept in `batch.json`); [`Spec::load`] also loads the base
//! scenario and checks every key against the scenario schema ([`super::sample`]).
//!
//! May use `serde`, `toml` and the siblings only.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::results::METRICS;
use super::BatchError;

/// Most samples a campaign may ask for (N x grid cells), a bound on memory and disk.
pub const MAX_TASKS: usize = 10_000_000;

/// How one key is drawn for each sample.
#[derive(Clone, Debug, PartialEq)]
pub enum Dispersion {
    /// Uniform on [min, max] (min <= max, both finite).
    Uniform {
        /// Lower bound, the key's unit.
        min: f64,
        /// Upper bound, the key's unit.
        max: f64,
    },
    /// Normal N(mean, sigma^2) (sigma >= 0, both finite).
    Normal {
        /// Mean, the key's unit.
        mean: f64,
        /// Standard deviation, the key's unit.
        sigma: f64,
    },
    /// One of the values, each with the same probability (at least one value).
    List(Vec<toml::Value>),
}

/// A pass criterion on one result metric: `min <= metric <= max` (either bound may be absent).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// A metric column of `results.csv` ([`METRICS`]).
    pub metric: String,
    /// Largest passing value, the metric's unit.
    #[serde(default)]
    pub max: Option<f64>,
    /// Smallest passing value, the metric's unit.
    #[serde(default)]
    pub min: Option<f64>,
}

impl Threshold {
    /// Whether `v` passes (NaN or a missing value never does).
    pub fn passes(&self, v: Option<f64>) -> bool {
        match v {
            Some(v) if !v.is_nan() => {
                self.max.is_none_or(|m| v <= m) && self.min.is_none_or(|m| v >= m)
            }
            _ => false,
        }
    }

    /// `metric <= max` / `min <= metric` / both, for the report.
    pub fn describe(&self) -> String {
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("{lo} <= {} <= {hi}", self.metric),
            (None, Some(hi)) => format!("{} <= {hi}", self.metric),
            (Some(lo), None) => format!("{} >= {lo}", self.metric),
            (None, None) => format!("{} (no bound)", self.metric),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    name: Option<String>,
    scenario: String,
    samples: i64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    dispersion: toml::Table,
    #[serde(default)]
    grid: toml::Table,
    #[serde(default)]
    threshold: Vec<Threshold>,
    worst_by: Option<String>,
    #[serde(default = "default_worst")]
    worst_cases: usize,
}

fn default_worst() -> usize {
    5
}

/// A parsed and checked campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Campaign name (report title); default the spec file's stem or "batch".
    pub name: String,
    /// Base scenario path as written (relative = relative to the spec file's directory).
    pub scenario: String,
    /// Samples per grid cell, >= 1.
    pub samples: usize,
    /// Master seed.
    pub seed: u64,
    /// Fixed values applied to the base before any draw, dotted key -> value, sorted by key.
    pub set: BTreeMap<String, toml::Value>,
    /// Dispersions, dotted key -> how it is drawn, sorted by key.
    pub dispersion: BTreeMap<String, Dispersion>,
    /// Grid, dotted key -> values (every combination is a cell), sorted by key.
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// Pass criteria.
    pub thresholds: Vec<Threshold>,
    /// Metric that ranks the worst cases (largest first).
    pub worst_by: String,
    /// How many worst cases the report lists.
    pub worst_cases: usize,
}

fn bad(key: &str, message: impl Into<String>) -> BatchError {
    BatchError::Spec {
        key: key.to_string(),
        message: message.into(),
    }
}

/// Flatten nested tables to dotted keys: `[dispersion.plant] mass_kg = {...}` and
/// `[dispersion] "plant.mass_kg" = {...}` are the same key. `leaf` says where to stop.
fn flatten(
    prefix: &str,
    table: &toml::Table,
    leaf: &dyn Fn(&toml::Value) -> bool,
    out: &mut BTreeMap<String, toml::Value>,
) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) if !leaf(v) => flatten(&key, t, leaf, out),
            _ => {
                out.insert(key, v.clone());
            }
        }
    }
}

fn is_dispersion(v: &toml::Value) -> bool {
    match v {
        toml::Value::Table(t) => {
            !t.is_empty()
                && t.keys()
                    .all(|k| matches!(k.as_str(), "uniform" | "normal" | "list"))
        }
        _ => true,
    }
}

fn number(key: &str, t: &toml::Table, field: &str) -> Result<f64, BatchError> {
    let v = t
        .get(field)
        .ok_or_else(|| bad(key, format!("needs `{field}`")))?;
    let x = match v {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        other => return Err(bad(key, format!("`{field}` must be a number, got {other}"))),
    };
    if !x.is_finite() {
        return Err(bad(key, format!("`{field}` must be finite, got {x}")));
    }
    Ok(x)
}

fn dispersion_of(key: &str, v: &toml::Value) -> Result<Dispersion, BatchError> {
    let t = match v {
        toml::Value::Table(t) if t.len() == 1 => t,
        _ => {
            return Err(bad(
                key,
                "must be one of { uniform = { min, max } }, { normal = { mean, sigma } }, \
                 { list = [...] }",
            ))
        }
    };
    let (kind, body) = t.iter().next().ok_or_else(|| bad(key, "is empty"))?;
    let fields = |allowed: &[&str]| -> Result<&toml::Table, BatchError> {
        let b = body
            .as_table()
            .ok_or_else(|| bad(key, format!("`{kind}` must be a table")))?;
        if let Some(extra) = b.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(bad(key, format!("`{kind}` has an unknown field `{extra}`")));
        }
        Ok(b)
    };
    match kind.as_str() {
        "uniform" => {
            let b = fields(&["min", "max"])?;
            let (min, max) = (number(key, b, "min")?, number(key, b, "max")?);
            if min > max {
                return Err(bad(
                    key,
                    format!("uniform needs min <= max, got {min} > {max}"),
                ));
            }
            Ok(Dispersion::Uniform { min, max })
        }
        "normal" => {
            let b = fields(&["mean", "sigma"])?;
            let (mean, sigma) = (number(key, b, "mean")?, number(key, b, "sigma")?);
            if sigma < 0.0 {
                return Err(bad(key, format!("normal needs sigma >= 0, got {sigma}")));
            }
            Ok(Dispersion::Normal { mean, sigma })
        }
        "list" => match body {
            toml::Value::Array(a) if !a.is_empty() => Ok(Dispersion::List(a.clone())),
            _ => Err(bad(key, "list must be a non-empty array of values")),
        },
        other => Err(bad(key, format!("unknown dispersion `{other}`"))),
    }
}

impl Spec {
    /// Parse and check the campaign text (not the base scenario: see [`super::sample::Campaign`]).
    /// `stem` names the campaign when the file has no `name`.
    pub fn parse(text: &str, stem: &str) -> Result<Self, BatchError> {
        let f: SpecFile = toml::from_str(text).map_err(|e| BatchError::Parse(e.to_string()))?;
        if f.samples <= 0 {
            return Err(bad("samples", format!("must be >= 1, got {}", f.samples)));
        }
        let samples = f.samples as usize;
        let mut set = BTreeMap::new();
        flatten("", &f.set, &|_| false, &mut set);
        let mut raw = BTreeMap::new();
        flatten("", &f.dispersion, &is_dispersion, &mut raw);
        let mut dispersion = BTreeMap::new();
        for (k, v) in &raw {
            dispersion.insert(k.clone(), dispersion_of(&format!("dispersion.{k}"), v)?);
        }
        let mut raw_grid = BTreeMap::new();
        flatten("", &f.grid, &|_| false, &mut raw_grid);
        let mut grid = BTreeMap::new();
        let mut cells = 1usize;
        for (k, v) in raw_grid {
            match v {
                toml::Value::Array(a) if !a.is_empty() => {
                    cells = cells.saturating_mul(a.len());
                    grid.insert(k, a);
                }
                _ => return Err(bad(&format!("grid.{k}"), "must be a non-empty array")),
            }
        }
        for k in dispersion.keys() {
            if grid.contains_key(k) {
                return Err(bad(k, "is both dispersed and on the grid"));
            }
        }
        if samples.saturating_mul(cells) > MAX_TASKS {
            return Err(bad(
                "samples",
                format!(
                    "samples x grid cells = {} x {cells} exceeds {MAX_TASKS}",
                    samples
                ),
            ));
        }
        for (i, t) in f.threshold.iter().enumerate() {
            let key = format!("threshold[{i}]");
            if !METRICS.contains(&t.metric.as_str()) {
                return Err(bad(
                    &key,
                    format!(
                        "unknown metric `{}` (one of {})",
                        t.metric,
                        METRICS.join(", ")
                    ),
                ));
            }
            for b in [t.min, t.max].into_iter().flatten() {
                if !b.is_finite() {
                    return Err(bad(&key, format!("bound must be finite, got {b}")));
                }
            }
            if t.min.is_none() && t.max.is_none() {
                return Err(bad(&key, "needs `min`, `max` or both"));
            }
        }
        let worst_by = f
            .worst_by
            .or_else(|| {
                f.threshold
                    .iter()
                    .find(|t| t.max.is_some())
                    .map(|t| t.metric.clone())
            })
            .unwrap_or_else(|| "max_position_error_m".to_string());
        if !METRICS.contains(&worst_by.as_str()) {
            return Err(bad("worst_by", format!("unknown metric `{worst_by}`")));
        }
        Ok(Self {
            name: f
                .name
                .unwrap_or_else(|| if stem.is_empty() { "batch" } else { stem }.to_string()),
            scenario: f.scenario,
            samples,
            seed: f.seed,
            set,
            dispersion,
            grid,
            thresholds: f.threshold,
            worst_by,
            worst_cases: f.worst_cases,
        })
    }

    /// Grid cells (the product of the grid's list lengths; 1 without a grid).
    pub fn cells(&self) -> usize {
        self.grid.values().map(Vec::len).product()
    }

    /// Samples in the campaign: `samples` x [`Spec::cells`].
    pub fn total(&self) -> usize {
        self.samples * self.cells()
    }

    /// The drawn or gridded keys, in column order: grid keys, then dispersion keys (each sorted).
    pub fn value_keys(&self) -> Vec<String> {
        self.grid
            .keys()
            .chain(self.dispersion.keys())
            .cloned()
            .collect()
    }
}
