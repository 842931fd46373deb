//! The `octolink batch` command line (docs/batch.md): clap arguments and what each form does.
//! `main.rs` only forwards to [`run`], so the CLI file stays small.
//!
//! - `octolink batch SPEC.toml [--out DIR] [--jobs N]`: the whole campaign on this machine.
//! - `octolink batch plan SPEC.toml [--shards N] [--out DIR]`: the task list, JSON lines.
//! - `octolink batch run SPEC.toml --shard i/n --out DIR [--jobs N]`: one shard.
//! - `octolink batch merge DIR... --out DIR`: shards into what a single run writes.
//! - `octolink batch replay SPEC.toml --index K [--out DIR]`: sample K alone, as `octolink run`.
//!
//! Exit codes: 0 done; 1 running or writing failed; 2 bad input (the campaign file, its keys, the
//! shards), with nothing written.
//!
//! May use `clap` and the siblings only.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::report::{write_full, write_shard};
use super::results::header;
use super::run::run_range;
use super::shard::{merge, plan_lines, Meta, Shard};
use super::spec::Spec;
use super::{BatchError, Campaign};
use crate::headless::progress::Progress;

/// `octolink batch`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BatchArgs {
    /// What to do; without one, run SPEC whole.
    #[command(subcommand)]
    pub action: Option<BatchAction>,
    /// Campaign file (TOML, docs/batch.md).
    pub spec: Option<PathBuf>,
    /// Output directory [default: out/<spec file stem>].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Worker threads [default: one per core].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
}

/// The forms of `octolink batch`.
#[derive(Debug, Subcommand)]
pub enum BatchAction {
    /// Print the task list as JSON lines: one per sample, or one per shard with --shards.
    Plan {
        /// Campaign file.
        spec: PathBuf,
        /// One line per shard of this many (with its `batch run` command).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        shards: Option<u32>,
        /// Directory the shard commands write under (OUT/shard-i) [default: out/<stem>].
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Run one shard (i of n, 0-based) into DIR: results.csv and batch.json.
    Run {
        /// Campaign file.
        spec: PathBuf,
        /// i/n, 0 <= i < n [default: 0/1, the whole campaign].
        #[arg(long, value_parser = Shard::parse)]
        shard: Option<Shard>,
        /// Output directory.
        #[arg(long, short)]
        out: PathBuf,
        /// Worker threads [default: one per core].
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
        jobs: Option<u16>,
    },
    /// Merge shard directories into DIR: the bytes a single run of the campaign writes.
    Merge {
        /// Shard directories (any order).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Run sample K alone and write it as `octolink run` does (plus scenario.toml).
    Replay {
        /// Campaign file.
        spec: PathBuf,
        /// Sample index.
        #[arg(long)]
        index: usize,
        /// Output directory [default: out/replay-K].
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
}

fn default_out(spec: &Path) -> PathBuf {
    let stem = spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "batch".into());
    Path::new("out").join(stem)
}

/// Print `line` on stdout; a closed pipe (`| head`) is not an error of the command.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

fn fail(e: &BatchError) -> ExitCode {
    eprintln!("octolink: error: batch: {e}");
    ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
}

/// Run `octolink batch` with `args`.
pub fn run(args: &BatchArgs) -> ExitCode {
    let result = match &args.action {
        None => match &args.spec {
            Some(spec) => {
                let out = args.out.clone().unwrap_or_else(|| default_out(spec));
                run_campaign(spec, Shard::ALL, &out, args.jobs, true)
            }
            None => Err(BatchError::Spec {
                key: "SPEC".into(),
                message: "is needed (octolink batch SPEC.toml, or plan/run/merge/replay)".into(),
            }),
        },
        Some(BatchAction::Plan { spec, shards, out }) => plan(spec, *shards, out.as_deref()),
        Some(BatchAction::Run {
            spec,
            shard,
            out,
            jobs,
        }) => {
            let shard = shard.unwrap_or(Shard::ALL);
            run_campaign(spec, shard, out, *jobs, shard == Shard::ALL)
        }
        Some(BatchAction::Merge { dirs, out }) => merge_dirs(dirs, out),
        Some(BatchAction::Replay { spec, index, out }) => replay(spec, *index, out.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    }
}

fn run_campaign(
    spec: &Path,
    shard: Shard,
    out: &Path,
    jobs: Option<u16>,
    full: bool,
) -> Result<(), BatchError> {
    let c = Campaign::load(spec)?;
    let range = shard.range(c.spec.total());
    let n = range.len();
    let started = Instant::now();
    let progress = Progress::new("batch", n);
    let rows = run_range(&c, range, jobs.map(usize::from), &progress)?;
    let wall = started.elapsed().as_secs_f64();
    let meta = Meta::of(&c, shard);
    let head = header(&c.spec);
    if full {
        write_full(out, &meta, &c.spec, &head, &rows)?;
    } else {
        write_shard(out, &meta, &head, &rows)?;
    }
    let pass_col = head.iter().position(|h| h == "pass");
    let passed = rows
        .iter()
        .filter(|r| {
            pass_col
                .and_then(|c| r.fields.get(c))
                .is_some_and(|f| f == "true")
        })
        .count();
    eprintln!("batch: {n} samples of shard {shard} in {wall:.2} s wall time");
    say(&format!(
        "{n} samples, {passed} pass; wrote {}{}",
        out.display(),
        if full {
            " (results.csv, report.md, PNGs)"
        } else {
            " (results.csv, batch.json)"
        }
    ));
    Ok(())
}

fn plan(spec: &Path, shards: Option<u32>, out: Option<&Path>) -> Result<(), BatchError> {
    let c = Campaign::load(spec)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out(spec));
    let mut stdout = std::io::stdout().lock();
    // A closed pipe (`| head`) ends the listing, not the process with a panic.
    plan_lines(
        &c,
        shards.map(|s| s as usize),
        &out.display().to_string(),
        &mut |line| {
            use std::io::Write;
            writeln!(stdout, "{line}").is_ok()
        },
    );
    Ok(())
}

fn merge_dirs(dirs: &[PathBuf], out: &Path) -> Result<(), BatchError> {
    let m = merge(dirs)?;
    let stem = Path::new(&m.meta.spec)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let spec = Spec::parse(&m.meta.spec_text, &stem)?;
    write_full(out, &m.meta, &spec, &m.header, &m.rows)?;
    say(&format!(
        "merged {} shards, {} samples; wrote {}",
        dirs.len(),
        m.rows.len(),
        out.display()
    ));
    Ok(())
}

fn replay(spec: &Path, index: usize, out: Option<&Path>) -> Result<(), BatchError> {
    let c = Campaign::load(spec)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new("out").join(format!("replay-{index}")));
    let summary = super::replay::replay(&c, index, &out)?;
    say(&summary.to_json_pretty());
    Ok(())
}
