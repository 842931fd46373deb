//! The outputs of a campaign: [`write_shard`] (`results.csv`, `batch.json`) and [`write_full`]
//! (those plus `report.md` and the PNGs: a histogram per reported metric, `hist_<metric>.png`,
//! and the ranking metric against each numeric key, `scatter_<key>.png`). Everything is built
//! from the header and the rows alone, so a merge and a single run write the same bytes.
//!
//! May use [`crate::headless::plot`] and the siblings only.

use std::fmt::Write as _;
use std::path::Path;

use plotters::style::RGBColor;

use super::results::{write_csv, ResultRow};
use super::shard::{replay_command, Meta, META_FILE, RESULTS_FILE};
use super::spec::{Dispersion, Spec};
use super::BatchError;
use crate::headless::plot::{draw_grid, Chart, Line};

/// Failed samples listed in the report, at most.
const FAILED_LISTED: usize = 10;

/// Write `results.csv` and `batch.json` into `dir` (created).
pub fn write_shard(
    dir: &Path,
    meta: &Meta,
    header: &[String],
    rows: &[ResultRow],
) -> Result<(), BatchError> {
    std::fs::create_dir_all(dir).map_err(|e| BatchError::io(dir, e))?;
    write_csv(&dir.join(RESULTS_FILE), header, rows)?;
    let p = dir.join(META_FILE);
    std::fs::write(&p, meta.to_json()).map_err(|e| BatchError::io(&p, e))
}

/// [`write_shard`] plus `report.md` and the PNGs.
pub fn write_full(
    dir: &Path,
    meta: &Meta,
    spec: &Spec,
    header: &[String],
    rows: &[ResultRow],
) -> Result<(), BatchError> {
    write_shard(dir, meta, header, rows)?;
    let table = Table { header, rows };
    let figures = write_figures(dir, spec, &table)?;
    let md = report_markdown(meta, spec, &table, &figures);
    let p = dir.join("report.md");
    std::fs::write(&p, md).map_err(|e| BatchError::io(&p, e))
}

struct Table<'a> {
    header: &'a [String],
    rows: &'a [ResultRow],
}

impl Table<'_> {
    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
    fn field<'r>(&self, r: &'r ResultRow, name: &str) -> &'r str {
        self.col(name)
            .and_then(|c| r.fields.get(c))
            .map_or("", String::as_str)
    }
    fn num(&self, r: &ResultRow, name: &str) -> Option<f64> {
        self.field(r, name).parse().ok()
    }
    fn ok(&self) -> impl Iterator<Item = &ResultRow> {
        self.rows.iter().filter(|r| self.field(r, "status") == "ok")
    }
    /// The samples that ran and stayed stable: a diverged run's figures (1 km errors) say only
    /// that it diverged, and would squash every histogram.
    fn stable(&self) -> impl Iterator<Item = &ResultRow> {
        self.ok().filter(|r| self.field(r, "stable") == "true")
    }
}

/// A number for the report: 4 decimals, or 4 significant digits in exponent form when small.
fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-2..1e6).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn reported_metrics(spec: &Spec) -> Vec<String> {
    let mut m = vec![spec.worst_by.clone()];
    m.extend(spec.thresholds.iter().map(|t| t.metric.clone()));
    m.extend(["max_position_error_m", "max_attitude_error"].map(String::from));
    let mut out: Vec<String> = Vec::new();
    for x in m {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let pad = 0.02 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let w = if lo == 0.0 { 1.0 } else { 0.5 * lo.abs() };
        (lo - w, hi + w)
    }
}

const THRESHOLD_COLOR: RGBColor = RGBColor(214, 39, 40);
const DATA_COLOR: RGBColor = RGBColor(31, 119, 180);

fn write_figures(dir: &Path, spec: &Spec, t: &Table<'_>) -> Result<Vec<String>, BatchError> {
    let out = |e: crate::headless::plot::PlotError| {
        BatchError::Output(format!("{}: {}", e.path.display(), e.message))
    };
    let mut files = Vec::new();
    for m in reported_metrics(spec) {
        let mut v: Vec<f64> = t
            .stable()
            .filter_map(|r| t.num(r, &m))
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let bounds: Vec<f64> = spec
            .thresholds
            .iter()
            .filter(|th| th.metric == m)
            .flat_map(|th| [th.min, th.max].into_iter().flatten())
            .collect();
        let lo = bounds.iter().fold(v[0], |a, b| a.min(*b));
        let hi = bounds.iter().fold(v[v.len() - 1], |a, b| a.max(*b));
        let (lo, hi) = padded(lo, hi);
        let bins = ((v.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
        let w = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        for x in &v {
            counts[(((x - lo) / w) as usize).min(bins - 1)] += 1;
        }
        let mut pts = vec![(lo, 0.0)];
        for (i, c) in counts.iter().enumerate() {
            let x0 = lo + i as f64 * w;
            pts.push((x0, *c as f64));
            pts.push((x0 + w, *c as f64));
        }
        pts.push((hi, 0.0));
        let top = counts.iter().copied().max().unwrap_or(1) as f64;
        let mut lines = vec![Line {
            label: format!("{} stable samples", v.len()),
            points: pts,
            color: Some(DATA_COLOR),
            markers: false,
        }];
        for b in bounds {
            lines.push(Line {
                label: format!("threshold {b}"),
                points: vec![(b, 0.0), (b, top)],
                color: Some(THRESHOLD_COLOR),
                markers: false,
            });
        }
        let chart = Chart {
            title: format!("{}: {m}", spec.name),
            y_label: "samples".into(),
            lines,
            y_range: Some((0.0, top * 1.1)),
        };
        let name = format!("hist_{}.png", file_safe(&m));
        draw_grid(&dir.join(&name), &[chart], 1, (lo, hi), &m).map_err(out)?;
        files.push(name);
    }
    let by = &spec.worst_by;
    for key in spec.value_keys() {
        let pts: Vec<(f64, f64)> = t
            .stable()
            .filter_map(|r| Some((t.num(r, &key)?, t.num(r, by)?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        if pts.is_empty() {
            continue;
        }
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let chart = Chart {
            title: format!("{}: {by} against {key}", spec.name),
            y_label: by.clone(),
            lines: vec![Line {
                label: format!("{} stable samples", pts.len()),
                points: pts,
                color: Some(DATA_COLOR),
                markers: true,
            }],
            y_range: None,
        };
        let name = format!("scatter_{}.png", file_safe(&key));
        draw_grid(&dir.join(&name), &[chart], 1, padded(lo, hi), &key).map_err(out)?;
        files.push(name);
    }
    Ok(files)
}

fn describe(d: &Dispersion) -> String {
    match d {
        Dispersion::Uniform { min, max } => format!("uniform on [{min}, {max}]"),
        Dispersion::Normal { mean, sigma } => format!("normal, mean {mean}, sigma {sigma}"),
        Dispersion::List(v) => format!(
            "one of {}",
            v.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn report_markdown(meta: &Meta, spec: &Spec, t: &Table<'_>, figures: &[String]) -> String {
    let mut s = String::new();
    let n = t.rows.len();
    let pct = |k: usize| {
        if n == 0 {
            0.0
        } else {
            100.0 * k as f64 / n as f64
        }
    };
    let count = |col: &str, val: &str| t.rows.iter().filter(|r| t.field(r, col) == val).count();
    // Writing into a String cannot fail.
    let _ = writeln!(s, "# Batch `{}`\n", spec.name);
    let _ = writeln!(
        s,
        "Spec `{}`, base scenario `{}`: {} samples ({} per grid cell x {} cells), master seed {}. \
         Sample k is reproducible from (seed, k); replay one alone with the command in the \
         worst-case table. Every figure below is computed from `results.csv`.\n",
        meta.spec,
        spec.scenario,
        n,
        spec.samples,
        spec.cells(),
        spec.seed
    );
    if !spec.set.is_empty() || !spec.dispersion.is_empty() || !spec.grid.is_empty() {
        let _ = writeln!(s, "| key | value |\n|---|---|");
        for (k, v) in &spec.set {
            let _ = writeln!(s, "| `{k}` | set to {v} |");
        }
        for (k, v) in &spec.grid {
            let vals: Vec<String> = v.iter().map(ToString::to_string).collect();
            let _ = writeln!(s, "| `{k}` | grid: {} |", vals.join(", "));
        }
        for (k, d) in &spec.dispersion {
            let _ = writeln!(s, "| `{k}` | {} |", describe(d));
        }
        s.push('\n');
    }
    let passed = count("pass", "true");
    let _ = writeln!(s, "## Pass rate\n");
    let _ = writeln!(
        s,
        "**{passed} of {n} samples pass ({:.1} %)**: status ok, stable, and every threshold met. \
         Status: {} ok, {} invalid (the draws make an invalid scenario), {} error; {} stable.\n",
        pct(passed),
        count("status", "ok"),
        count("status", "invalid"),
        count("status", "error"),
        count("stable", "true")
    );
    if !spec.thresholds.is_empty() {
        let _ = writeln!(
            s,
            "| threshold | samples meeting it | rate |\n|---|---|---|"
        );
        for th in &spec.thresholds {
            let k = t
                .stable()
                .filter(|r| th.passes(t.num(r, &th.metric)))
                .count();
            let _ = writeln!(s, "| `{}` | {k} | {:.1} % |", th.describe(), pct(k));
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "## Statistics over the {} stable samples\n\nDiverged samples are left out here and in \
         the figures (their errors only say they diverged); they rank first among the worst \
         cases.\n",
        t.stable().count()
    );
    let _ = writeln!(
        s,
        "| metric | min | median | p95 | max | mean |\n|---|---|---|---|---|---|"
    );
    for m in reported_metrics(spec) {
        let mut v: Vec<f64> = t
            .stable()
            .filter_map(|r| t.num(r, &m))
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let _ = writeln!(
            s,
            "| `{m}` | {} | {} | {} | {} | {} |",
            fmt_num(v[0]),
            fmt_num(quantile(&v, 0.5)),
            fmt_num(quantile(&v, 0.95)),
            fmt_num(v[v.len() - 1]),
            fmt_num(mean)
        );
    }
    s.push('\n');
    let by = &spec.worst_by;
    let mut ranked: Vec<&ResultRow> = t.ok().collect();
    // Largest first; NaN (diverged) counts as the worst; ties by index.
    // Unstable runs first (largest error first among them), then the stable ones by the metric.
    let key = |r: &ResultRow| {
        let v = t
            .num(r, by)
            .filter(|v| !v.is_nan())
            .unwrap_or(f64::INFINITY);
        (t.field(r, "stable") != "true", v)
    };
    ranked.sort_by(|a, b| {
        let (ua, va) = key(a);
        let (ub, vb) = key(b);
        ub.cmp(&ua)
            .then(vb.total_cmp(&va))
            .then(a.index.cmp(&b.index))
    });
    let keys = spec.value_keys();
    let _ = writeln!(s, "## Worst cases by `{by}`\n");
    let mut head = format!("| rank | index | `{by}` | stable |");
    let mut rule = String::from("|---|---|---|---|");
    for k in &keys {
        let _ = write!(head, " `{k}` |");
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head} replay alone |\n{rule}---|");
    for (i, r) in ranked.iter().take(spec.worst_cases).enumerate() {
        let mut line = format!(
            "| {} | {} | {} | {} |",
            i + 1,
            r.index,
            t.num(r, by).map_or_else(|| "-".into(), fmt_num),
            t.field(r, "stable")
        );
        for k in &keys {
            let v = t.field(r, k);
            let _ = write!(
                line,
                " {} |",
                v.parse::<f64>().map_or_else(|_| v.to_string(), fmt_num)
            );
        }
        let _ = writeln!(s, "{line} `{}` |", replay_command(&meta.spec, r.index));
    }
    s.push('\n');
    let failed: Vec<&ResultRow> = t
        .rows
        .iter()
        .filter(|r| t.field(r, "status") != "ok")
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(s, "## Samples that did not run ({} in all)\n", failed.len());
        let _ = writeln!(s, "| index | status | why |\n|---|---|---|");
        for r in failed.iter().take(FAILED_LISTED) {
            let why = t.field(r, "error").replace('|', "\\|");
            let _ = writeln!(s, "| {} | {} | {why} |", r.index, t.field(r, "status"));
        }
        s.push('\n');
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f})\n");
        }
    }
    s
}
