//! `phrod sweep`: every point of a sweep file in parallel, resumable and shardable, and
//! `phrod sweep merge` to join the folders of shards.
//!
//! An output folder holds `sweep.toml` and `base.toml` (copies of the sweep file and its base
//! scenario, so that the folder alone can be merged or resumed), `points.jsonl` (a record per
//! finished point, appended as points finish), `results.csv`, `timing.csv`, `sweep.json` and
//! the plots in `plots/`.

mod plots;

use crate::output::write_json;
use anyhow::{bail, Context, Result};
use phrod::sweep::results::{self, Store};
use phrod::sweep::{PointStatus, Record, Sweep, SweepError};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A deterministic slice of the points: those with index % count == index_1 - 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 1-based.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// Parse `K/N` (1 <= K <= N).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            anyhow::anyhow!(
                "--shard {text:?}: expected K/N with 1 <= K <= N (shard K of N, e.g. 2/8)"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm job-array task: SLURM_ARRAY_TASK_ID counted from
    /// SLURM_ARRAY_TASK_MIN (0 if unset) in steps of SLURM_ARRAY_TASK_STEP (1 if unset: an
    /// array `--array=0-10:2` has the ids 0, 2, .., 10), of SLURM_ARRAY_TASK_COUNT.
    pub fn from_slurm(get: impl Fn(&str) -> Option<String>) -> Result<Shard> {
        let read = |name: &str| -> Result<Option<usize>> {
            match get(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| anyhow::anyhow!("{name} = {v:?}: expected a whole number")),
            }
        };
        let (Some(id), Some(count)) = (
            read("SLURM_ARRAY_TASK_ID")?,
            read("SLURM_ARRAY_TASK_COUNT")?,
        ) else {
            bail!("--shard without K/N reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, which are not set: give --shard K/N or run inside a Slurm job array");
        };
        let min = read("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = read("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if step == 0 {
            bail!("SLURM_ARRAY_TASK_STEP = 0: expected a step of 1 or more");
        }
        let index = id
            .checked_sub(min)
            .filter(|offset| offset % step == 0)
            .map(|offset| offset / step + 1)
            .filter(|i| (1..=count).contains(i))
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "SLURM_ARRAY_TASK_ID = {id} with SLURM_ARRAY_TASK_MIN = {min}, SLURM_ARRAY_TASK_STEP = {step} and SLURM_ARRAY_TASK_COUNT = {count}: not a task of the array (an array of evenly spaced ids, e.g. --array=0-9 or 0-18:2)"
                )
            })?;
        Ok(Shard { index, count })
    }

    fn holds(&self, point: usize) -> bool {
        point % self.count == self.index - 1
    }
}

/// Options of one `phrod sweep` run.
pub struct Options {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (all cores if none).
    pub threads: Option<usize>,
    /// The slice of points to run.
    pub shard: Option<Shard>,
    /// Write every point's full outputs under `points/`.
    pub save_points: bool,
    /// Skip the plots.
    pub plots: bool,
}

/// What `sweep.json` records of a folder.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Info {
    name: String,
    phrod_version: String,
    fingerprint: String,
    task: String,
    spec_file: String,
    base_scenario: String,
    /// Folder of the base scenario (files it names are read there).
    base_dir: String,
    points_total: usize,
    shard: Option<Shard>,
    threads: usize,
    done: usize,
    pending: usize,
    ok: usize,
    /// Runs that completed with a diverging loop or a limit cycle.
    #[serde(default)]
    warned: usize,
    failed: usize,
    invalid: usize,
    wall_s: f64,
    parameters: Vec<String>,
    metrics: Vec<String>,
    metric_stats: Vec<results::MetricStats>,
    spec: serde_json::Value,
}

const SPEC_COPY: &str = "sweep.toml";
const BASE_COPY: &str = "base.toml";
const STORE: &str = "points.jsonl";

/// Run the points of `spec_path` not yet in `opts.out`.
pub fn run(spec_path: &Path, opts: &Options) -> Result<()> {
    let sweep = Sweep::load(spec_path)?;
    let out = &opts.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // one writer per folder: the lock is the operating system's, released however the
    // process ends (SIGKILL included)
    let _lock = lock_folder(out)?;
    check_folder(out, &sweep)?;
    write_copies(out, &sweep)?;
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if !(1..=MAX_THREADS).contains(&threads) {
        bail!(
            "--threads {threads}: expected the number of worker threads, 1 to {MAX_THREADS} (each point runs on one; more threads than cores only wait)"
        );
    }
    let provenance = |threads: usize, wall: f64| Provenance {
        spec_file: spec_path,
        base_scenario: sweep.base_path().unwrap_or(Path::new(&sweep.spec.base)),
        base_dir: sweep.base_dir(),
        shard: opts.shard,
        threads,
        wall,
    };
    if !out.join("sweep.json").is_file() {
        // the sweep's identity on disk before its store and its first point: a folder killed
        // at any moment (SIGKILL, an OOM kill, a dead node) is recognized and resumed
        finish(&sweep, out, &[], provenance(threads, 0.0), false)?;
    }
    let (mut store, mut records) = Store::open(&out.join(STORE))?;
    check_store(&records, &sweep, &out.join(STORE))?;
    let done: std::collections::HashSet<usize> = records.iter().map(|r| r.index).collect();
    let todo: Vec<usize> = (0..sweep.len())
        .filter(|i| opts.shard.is_none_or(|s| s.holds(*i)) && !done.contains(i))
        .collect();
    // (no more workers than points to run)
    let threads = threads.min(todo.len().max(1));
    let in_shard = (0..sweep.len())
        .filter(|i| opts.shard.is_none_or(|s| s.holds(*i)))
        .count();
    crate::ui::status(&format!(
        "{}: {} points{}, {} done before, {} to run on {threads} thread{}",
        sweep.spec.name,
        sweep.len(),
        opts.shard.map_or(String::new(), |s| format!(
            " (shard {}/{}: {in_shard})",
            s.index, s.count
        )),
        in_shard - todo.len(),
        todo.len(),
        if threads == 1 { "" } else { "s" }
    ));
    warn_first_point(&sweep);
    let start = Instant::now();
    let outcome = execute(&sweep, &todo, threads, opts, &mut store, &mut records);
    let wall = start.elapsed().as_secs_f64();
    let summary = finish(
        &sweep,
        out,
        &records,
        provenance(threads, wall),
        opts.plots && outcome.is_ok(),
    )?;
    outcome?;
    if let Some(sig) = crate::interrupt::requested() {
        bail!(
            "interrupted by {}: {} of {} points done (results so far in {}); run the same command again to go on",
            crate::interrupt::name(sig),
            summary.done,
            summary.points_total,
            out.display()
        );
    }
    crate::ui::status(&format!(
        "{}: {} points done ({} ok, {} warned, {} failed, {} invalid) in {wall:.1} s; results in {}",
        sweep.spec.name,
        summary.done,
        summary.ok,
        summary.warned,
        summary.failed,
        summary.invalid,
        out.join("results.csv").display()
    ));
    Ok(())
}

/// Hold `out`'s lock (`.lock`, an advisory file lock) for the life of the returned file: a
/// second `phrod sweep` into the same folder is refused instead of running every point again.
fn lock_folder(out: &Path) -> Result<std::fs::File> {
    let path = out.join(".lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("opening {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => bail!(
            "another phrod sweep is writing {}: wait for it to end, or choose another --out",
            out.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("locking {}", path.display()))
        }
    }
}

/// Every stored point must belong to `sweep` and appear once: a store that was edited, or
/// written by two runs at once, is refused with the line's point named.
fn check_store(records: &[Record], sweep: &Sweep, path: &Path) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for r in records {
        if r.index >= sweep.len() {
            bail!(
                "{}: point {} is not in the sweep (it has {} points): the file was edited or belongs to another sweep",
                path.display(),
                r.index,
                sweep.len()
            );
        }
        if !seen.insert(r.index) {
            bail!(
                "{}: point {} is stored twice (two runs wrote the folder at once?): keep one line of it",
                path.display(),
                r.index
            );
        }
    }
    Ok(())
}

/// The copies of the sweep file and its base scenario that make a folder self-contained.
fn write_copies(out: &Path, sweep: &Sweep) -> Result<()> {
    for (name, text) in [
        (SPEC_COPY, sweep.spec_text()),
        (BASE_COPY, sweep.base_text()),
    ] {
        std::fs::write(out.join(name), text)
            .with_context(|| format!("writing {}", out.join(name).display()))?;
    }
    Ok(())
}

/// A folder that holds another sweep's results is refused rather than mixed.
fn check_folder(out: &Path, sweep: &Sweep) -> Result<()> {
    let info = out.join("sweep.json");
    if info.is_file() {
        let text = std::fs::read_to_string(&info)?;
        let old: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("reading {}", info.display()))?;
        let print = old.get("fingerprint").and_then(|f| f.as_str());
        if print != Some(sweep.fingerprint()) {
            bail!(
                "{} holds the results of another sweep (fingerprint {} against {} of this sweep file and base scenario): choose another --out, or delete the folder to start over",
                out.display(),
                print.unwrap_or("none"),
                sweep.fingerprint()
            );
        }
    } else if out.join(STORE).is_file() {
        bail!(
            "{} has {STORE} but no sweep.json: not a folder this command wrote; choose another --out",
            out.display()
        );
    }
    Ok(())
}

/// The time-step check of the first point, once (every point of a run sweep shares its dt).
fn warn_first_point(sweep: &Sweep) {
    if sweep.spec.task == phrod::sweep::spec::Task::Run {
        if let Ok(s) = sweep.scenario(0) {
            for w in phrod::analysis::step_accuracy(&s).warnings {
                crate::ui::warn(&format!("point 0: {w}"));
            }
        }
    }
}

/// Most worker threads a sweep may start (`--threads`).
pub const MAX_THREADS: usize = 1024;

/// Run `todo` on `threads` workers, appending every record to the store as it comes.
fn execute(
    sweep: &Sweep,
    todo: &[usize],
    threads: usize,
    opts: &Options,
    store: &mut Store,
    records: &mut Vec<Record>,
) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    let stop = crate::interrupt::stop_flag();
    let abort = AtomicBool::new(false);
    let halted = || stop.load(Ordering::Relaxed) || abort.load(Ordering::Relaxed);
    let progress = Progress::new(todo.len());
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Record, SweepError>>(4 * threads);
    let mut first_error: Option<anyhow::Error> = None;
    std::thread::scope(|scope| {
        scope.spawn(|| {
            pool.install(|| {
                todo.par_iter().with_max_len(1).for_each_with(tx, |tx, &i| {
                    if halted() {
                        return;
                    }
                    let result = evaluate(sweep, i, opts, stop);
                    if matches!(result, Err(SweepError::Metric { .. })) {
                        abort.store(true, Ordering::Relaxed);
                    }
                    // the receiver lives until every sender is dropped
                    let _ = tx.send(result);
                });
            });
        });
        for result in rx {
            match result {
                Ok(record) => {
                    if let Err(e) = store.append(&record) {
                        abort.store(true, Ordering::Relaxed);
                        first_error.get_or_insert(e.into());
                    }
                    progress.tick(&record);
                    records.push(record);
                }
                Err(SweepError::Interrupted) => {}
                Err(e) => {
                    first_error.get_or_insert(e.into());
                }
            }
        }
    });
    progress.finish();
    match first_error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// One point: the built-in evaluation, or with `--save-points` the full outputs of the task
/// in `points/NNNNNN/`.
fn evaluate(
    sweep: &Sweep,
    index: usize,
    opts: &Options,
    stop: &AtomicBool,
) -> Result<Record, SweepError> {
    if !opts.save_points {
        return sweep.evaluate(index, Some(stop));
    }
    let dir = opts.out.join("points").join(format!("{index:06}"));
    sweep.evaluate_with(index, |scenario| {
        std::fs::create_dir_all(&dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        let summary = if sweep.spec.task == phrod::sweep::spec::Task::Run {
            let out =
                crate::commands::run::simulate(scenario, &dir, false, crate::output::View::Quiet)
                    .map_err(|e| format!("{e:#}"))?;
            serde_json::to_value(&out.summary).map_err(|e| e.to_string())?
        } else {
            let v = sweep.summarize(scenario, Some(stop))?;
            write_json(&dir.join("summary.json"), &v).map_err(|e| format!("{e:#}"))?;
            v
        };
        Ok(summary)
    })
}

/// Progress of the points: a bar with ETA on a terminal, a line per tenth elsewhere.
struct Progress {
    bar: indicatif::ProgressBar,
    tenths: std::sync::Mutex<crate::ui::Tenths>,
    total: usize,
    counts: std::sync::Mutex<[usize; 4]>,
}

impl Progress {
    fn new(total: usize) -> Self {
        let bar = if crate::ui::interactive() {
            indicatif::ProgressBar::new(total as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} points {elapsed_precise} eta {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Progress {
            bar,
            tenths: Default::default(),
            total,
            counts: Default::default(),
        }
    }

    fn tick(&self, record: &Record) {
        let mut c = self.counts.lock().unwrap_or_else(|p| p.into_inner());
        c[match record.status {
            PointStatus::Ok => 0,
            PointStatus::Failed => 1,
            PointStatus::Invalid => 2,
            PointStatus::Warned => 3,
        }] += 1;
        let detail = format!(
            "({} ok, {} warned, {} failed, {} invalid)",
            c[0], c[3], c[1], c[2]
        );
        self.bar.inc(1);
        self.bar.set_message(detail.clone());
        let done = c.iter().sum();
        self.tenths
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .update("sweep", done, self.total, &detail);
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Where a folder's results came from.
struct Provenance<'a> {
    spec_file: &'a Path,
    base_scenario: &'a Path,
    base_dir: &'a Path,
    shard: Option<Shard>,
    threads: usize,
    wall: f64,
}

/// Write results.csv, timing.csv, sweep.json and the plots from `records`.
fn finish(
    sweep: &Sweep,
    out: &Path,
    records: &[Record],
    from: Provenance,
    plots: bool,
) -> Result<Info> {
    let write_atomic = |name: &str, bytes: &[u8]| -> Result<()> {
        let tmp = out.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, out.join(name))
            .with_context(|| format!("writing {}", out.join(name).display()))
    };
    let mut csv = Vec::new();
    results::write_csv(sweep, records, &mut csv)?;
    write_atomic("results.csv", &csv)?;
    let mut timing = Vec::new();
    results::write_timing(records, &mut timing)?;
    write_atomic("timing.csv", &timing)?;
    let count = |s: PointStatus| records.iter().filter(|r| r.status == s).count();
    let info = Info {
        name: sweep.spec.name.clone(),
        phrod_version: env!("CARGO_PKG_VERSION").to_string(),
        fingerprint: sweep.fingerprint().to_string(),
        task: sweep.spec.task.name().to_string(),
        spec_file: from.spec_file.display().to_string(),
        base_scenario: from.base_scenario.display().to_string(),
        base_dir: from.base_dir.display().to_string(),
        points_total: sweep.len(),
        shard: from.shard,
        threads: from.threads,
        done: records.len(),
        pending: sweep.len() - records.len(),
        ok: count(PointStatus::Ok),
        warned: count(PointStatus::Warned),
        failed: count(PointStatus::Failed),
        invalid: count(PointStatus::Invalid),
        wall_s: from.wall,
        parameters: sweep.parameter_columns(),
        metrics: sweep.metric_columns(),
        metric_stats: results::stats(sweep, records),
        spec: serde_json::to_value(sweep.spec_table())?,
    };
    write_json(&out.join("sweep.json"), &info)?;
    if plots {
        plots::write(sweep, records, &out.join("plots"))?;
    }
    Ok(info)
}

/// `phrod sweep merge`: join the folders of shards (or of separate runs of one sweep) into
/// `out`, checking that they ran the same sweep file and base scenario.
pub fn merge(dirs: &[PathBuf], out: &Path, plots: bool) -> Result<()> {
    if dirs.is_empty() {
        bail!("sweep merge: name the folders to merge");
    }
    let mut sweep: Option<(Sweep, Info)> = None;
    let mut by_index: BTreeMap<usize, Record> = BTreeMap::new();
    for dir in dirs {
        let info_path = dir.join("sweep.json");
        let info: Info = serde_json::from_str(
            &std::fs::read_to_string(&info_path)
                .with_context(|| format!("reading {}", info_path.display()))?,
        )
        .with_context(|| format!("reading {}", info_path.display()))?;
        match &sweep {
            None => {
                // the first folder's copies define the sweep; the others must match its
                // fingerprint
                let read = |name: &str| {
                    std::fs::read_to_string(dir.join(name))
                        .with_context(|| format!("reading {}", dir.join(name).display()))
                };
                let (spec_text, base_text) = (read(SPEC_COPY)?, read(BASE_COPY)?);
                let s = Sweep::from_texts(
                    &spec_text,
                    &dir.join(SPEC_COPY).display().to_string(),
                    &base_text,
                    Path::new(&info.base_dir),
                )?;
                sweep = Some((s, info));
            }
            Some((s, first, ..)) if s.fingerprint() != info.fingerprint => bail!(
                "{} ran another sweep than {} (fingerprint {} against {}): only shards of one sweep file and base scenario merge",
                dir.display(),
                dirs[0].display(),
                info.fingerprint,
                first.fingerprint
            ),
            Some(_) => {}
        }
        let stored = results::read_store(&dir.join(STORE))?;
        if let Some((s, _)) = &sweep {
            check_store(&stored, s, &dir.join(STORE))?;
        }
        for r in stored {
            if let Some(old) = by_index.get(&r.index) {
                if (old.status, &old.metrics) != (r.status, &r.metrics) {
                    bail!(
                        "point {} differs between the folders (status {} against {}): they did not run the same sweep",
                        r.index,
                        old.status.name(),
                        r.status.name()
                    );
                }
                continue;
            }
            by_index.insert(r.index, r);
        }
    }
    let (sweep, first) = sweep.expect("at least one folder");
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    check_folder(out, &sweep)?;
    write_copies(out, &sweep)?;
    let records: Vec<Record> = by_index.into_values().collect();
    // the merged store replaces any earlier one, so that the folder can be resumed
    results::write_store(&out.join(STORE), &records)?;
    let wall = records.iter().map(|r| r.wall_s).sum();
    let info = finish(
        &sweep,
        out,
        &records,
        Provenance {
            spec_file: Path::new(&first.spec_file),
            base_scenario: Path::new(&first.base_scenario),
            base_dir: Path::new(&first.base_dir),
            shard: None,
            threads: 0,
            wall,
        },
        plots,
    )?;
    if info.pending > 0 {
        crate::ui::warn(&format!(
            "{} of {} points are in none of the folders: the merged results are incomplete (run `phrod sweep SPEC --out {}` to compute the rest)",
            info.pending,
            info.points_total,
            out.display()
        ));
    }
    crate::ui::status(&format!(
        "merged {} folders: {} of {} points ({} ok, {} warned, {} failed, {} invalid) in {}",
        dirs.len(),
        info.done,
        info.points_total,
        info.ok,
        info.warned,
        info.failed,
        info.invalid,
        out.join("results.csv").display()
    ));
    Ok(())
}
