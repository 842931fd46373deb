//! Beyond one machine: shards, the plan and the merge (docs/batch.md).
//!
//! Shard i of n (0 <= i < n) holds the contiguous samples `[i N / n, (i + 1) N / n)`. A shard's
//! directory holds `results.csv` (its rows) and `batch.json` ([`Meta`]: the spec path and text,
//! N, the shard and its range). [`merge`] checks that the shards come from one spec and cover
//! every sample exactly once, then writes what a single run writes, byte for byte: a single run
//! is shard 0/1.
//!
//! May use `serde_json` and the siblings only.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::results::{read_csv, ResultRow};
use super::{BatchError, Campaign};

/// Shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0 <= index < count.
    pub index: usize,
    /// >= 1.
    pub count: usize,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `i/n`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("expected i/n (0 <= i < n), got {s:?}"))?;
        let (i, n) = match (i.trim().parse::<usize>(), n.trim().parse::<usize>()) {
            (Ok(i), Ok(n)) => (i, n),
            _ => return Err(format!("expected i/n with whole numbers, got {s:?}")),
        };
        if n == 0 || i >= n {
            return Err(format!("need 0 <= i < n and n >= 1, got {s:?}"));
        }
        Ok(Self { index: i, count: n })
    }

    /// The samples of this shard out of `total`.
    pub fn range(&self, total: usize) -> Range<usize> {
        let at = |i: usize| ((i as u128 * total as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `batch.json`: what a results directory holds.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Format version (1).
    pub format: u32,
    /// The spec path as given to `octolink batch` (the replay commands use it).
    pub spec: String,
    /// The spec file's text.
    pub spec_text: String,
    /// Samples in the campaign.
    pub total: usize,
    /// `i/n`.
    pub shard: String,
    /// First sample of this directory.
    pub first: usize,
    /// One past the last sample.
    pub end: usize,
}

/// File names in a results directory.
pub const RESULTS_FILE: &str = "results.csv";
/// See [`Meta`].
pub const META_FILE: &str = "batch.json";

impl Meta {
    /// The meta of `shard` of campaign `c`.
    pub fn of(c: &Campaign, shard: Shard) -> Self {
        let r = shard.range(c.spec.total());
        Self {
            format: 1,
            spec: c.spec_path.clone(),
            spec_text: c.spec_text.clone(),
            total: c.spec.total(),
            shard: shard.to_string(),
            first: r.start,
            end: r.end,
        }
    }

    /// Pretty JSON plus a newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }
}

/// The plan: one JSON line per sample (`index`, `values`, `replay` command), or with `shards`
/// one per shard (`shard`, `first`, `end`, `command`; each writes `OUT/shard-i`), handed to
/// `emit` one at a time (a campaign may have millions of samples); `emit` returns false to stop.
pub fn plan_lines(
    c: &Campaign,
    shards: Option<usize>,
    out: &str,
    emit: &mut dyn FnMut(String) -> bool,
) {
    let spec = shell_quote(&c.spec_path);
    match shards {
        Some(n) => {
            for i in 0..n {
                let s = Shard { index: i, count: n };
                let r = s.range(c.spec.total());
                let dir = shell_quote(&format!("{out}/shard-{i}"));
                let line = serde_json::json!({
                    "shard": s.to_string(),
                    "first": r.start,
                    "end": r.end,
                    "command": format!("octolink batch run {spec} --shard {s} --out {dir}"),
                });
                if !emit(line.to_string()) {
                    return;
                }
            }
        }
        None => {
            for k in 0..c.spec.total() {
                let values: serde_json::Map<String, serde_json::Value> = c
                    .values(k)
                    .into_iter()
                    .map(|(key, v)| (key, serde_json::to_value(v).unwrap_or_default()))
                    .collect();
                let line = serde_json::json!({
                    "index": k,
                    "values": values,
                    "replay": replay_command(&c.spec_path, k),
                });
                if !emit(line.to_string()) {
                    return;
                }
            }
        }
    }
}

/// The command that replays sample `index` of the spec at `spec_path` alone.
pub fn replay_command(spec_path: &str, index: usize) -> String {
    format!(
        "octolink batch replay {} --index {index} --out out/replay-{index}",
        shell_quote(spec_path)
    )
}

/// `s` quoted for a POSIX shell when it needs it.
pub fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn read_meta(dir: &Path) -> Result<Meta, BatchError> {
    let p = dir.join(META_FILE);
    let text = std::fs::read_to_string(&p)
        .map_err(|e| BatchError::Merge(format!("{}: {e} (not a shard directory?)", p.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| BatchError::Merge(format!("{}: not a batch.json: {e}", p.display())))
}

/// The merged campaign: the meta of the whole (shard 0/1), the header and every row by index.
pub struct Merged {
    /// Meta of the whole campaign.
    pub meta: Meta,
    /// `results.csv` header.
    pub header: Vec<String>,
    /// Every row, ordered by index.
    pub rows: Vec<ResultRow>,
}

/// Read the shard directories `dirs` and check they make one campaign (nothing is written).
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, BatchError> {
    let first_dir = dirs
        .first()
        .ok_or_else(|| BatchError::Merge("no shard directories given".into()))?;
    let mut parts = Vec::new();
    for d in dirs {
        let meta = read_meta(d)?;
        // A shard whose results.csv cannot be read is bad input to merge, not a failure of it.
        let (header, rows) =
            read_csv(&d.join(RESULTS_FILE)).map_err(|e| BatchError::Merge(e.to_string()))?;
        parts.push((d, meta, header, rows));
    }
    let (_, m0, h0, _) = &parts[0];
    let (m0, h0) = (m0.clone(), h0.clone());
    let mut rows: Vec<ResultRow> = Vec::with_capacity(m0.total);
    for (d, m, h, r) in parts {
        let same = m.spec == m0.spec && m.spec_text == m0.spec_text && m.total == m0.total;
        if !same || m.format != 1 {
            return Err(BatchError::Merge(format!(
                "{} is from another campaign than {} (spec, its text or N differ)",
                d.display(),
                first_dir.display()
            )));
        }
        if h != h0 {
            return Err(BatchError::Merge(format!(
                "{}: results.csv columns differ from {}",
                d.display(),
                first_dir.display()
            )));
        }
        let declared: Vec<usize> = (m.first..m.end).collect();
        let got: Vec<usize> = r.iter().map(|x| x.index).collect();
        if got != declared {
            return Err(BatchError::Merge(format!(
                "{}: rows are not samples {}..{} in order",
                d.display(),
                m.first,
                m.end
            )));
        }
        rows.extend(r);
    }
    rows.sort_by_key(|r| r.index);
    for (k, r) in rows.iter().enumerate() {
        if r.index != k {
            let what = if r.index < k { "twice" } else { "missing" };
            let idx = if r.index < k { r.index } else { k };
            return Err(BatchError::Merge(format!("sample {idx} is {what}")));
        }
    }
    if rows.len() != m0.total {
        return Err(BatchError::Merge(format!(
            "samples {}..{} are missing",
            rows.len(),
            m0.total
        )));
    }
    let meta = Meta {
        shard: Shard::ALL.to_string(),
        first: 0,
        end: m0.total,
        ..m0
    };
    Ok(Merged {
        meta,
        header: h0,
        rows,
    })
}
