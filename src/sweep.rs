//! `dexl sweep FILE` (`--json`, `--plot`, `--shard K/N`, `--resweep`, `--threads`),
//! `dexl sweep merge PARTS…`, and the derived areas of `dexl run`: the sweeps of a
//! script run through `dexl_runtime::sweep`, their results cached by the script's
//! key ([`cache_dir`]), the areas printed with the samples that set their bounds
//! and the runs that failed.

use crate::out;
use dexl_lang::program::{ForceAreaId, OffsetAxis, Program};
use dexl_lang::run_error::{RunCode, RunError};
use dexl_runtime::interp::StopFlag;
use dexl_runtime::sweep::{self, AreaRuns, DerivedArea, Shard, SweepRuns, COMPONENTS};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

/// The dexl version in cache keys and result files.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Where derived areas are cached: `$DEXL_CACHE_DIR` if set, else the user's cache
/// directory's `dexl/sweeps` (`~/.cache/dexl/sweeps` on Linux). One file per
/// script key, `KEY.json`.
pub fn cache_dir() -> Option<PathBuf> {
    match std::env::var_os("DEXL_CACHE_DIR") {
        Some(d) if !d.is_empty() => Some(PathBuf::from(d)),
        _ => dirs::cache_dir().map(|d| d.join("dexl").join("sweeps")),
    }
}

fn file_error(what: String) -> RunError {
    RunError::new(
        RunCode::SweepFile,
        what,
        "check the path and its permissions (the cache: $DEXL_CACHE_DIR)",
    )
}

/// The cached runs of the script with `key`, if any (a stale or unreadable entry
/// is no entry).
pub fn cached(key: &str) -> Option<SweepRuns> {
    let path = cache_dir()?.join(format!("{key}.json"));
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str::<SweepRuns>(&text)
        .ok()
        .filter(|r| r.key == key && r.dexl == VERSION && r.shard == Shard::ALL)
}

/// Stores the runs of a whole sweep in the cache.
pub fn store(runs: &SweepRuns) -> Result<PathBuf, RunError> {
    let dir = cache_dir().ok_or_else(|| file_error("no cache directory is known".into()))?;
    std::fs::create_dir_all(&dir)
        .map_err(|e| file_error(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join(format!("{}.json", runs.key));
    write_json(&path, runs)?;
    Ok(path)
}

fn write_json(path: &Path, runs: &SweepRuns) -> Result<(), RunError> {
    let text = serde_json::to_string(runs)
        .map_err(|e| file_error(format!("cannot serialise the runs: {e}")))?;
    // Written beside and renamed: a reader never sees half a file.
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text + "\n")
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| file_error(format!("cannot write {}: {e}", path.display())))
}

/// Fills area `id` of `program` with `d`'s bounds.
pub fn apply(program: &mut Program, id: ForceAreaId, d: &DerivedArea) {
    let (f, m) = d.as_area();
    let a = &mut program.force_areas[id.index()];
    a.force_n = f;
    a.moment_n_m = m;
    if let Some(s) = a.sweep.as_mut() {
        s.derived = true;
    }
}

/// `program` with the areas the cache holds for it filled in (what `dexl run`
/// would use), for `dexl check`'s feasibility pass; areas not cached stay pending.
/// A program without swept areas is shared, not copied.
pub fn with_cached(program: &Arc<Program>, bytes: &[u8]) -> Arc<Program> {
    let ids = sweep::swept_areas(program);
    if ids.is_empty() {
        return Arc::clone(program);
    }
    let key = sweep::cache_key(program, bytes, VERSION);
    let Some(c) = cached(&key) else {
        return Arc::clone(program);
    };
    let mut p = Program::clone(program);
    for (id, a) in ids.into_iter().zip(&c.areas) {
        if let Ok(d) = sweep::reduce(a) {
            apply(&mut p, id, &d);
        }
    }
    Arc::new(p)
}

/// A progress bar over the runs of a sweep, on stderr only when it is a terminal.
struct Bar(Option<indicatif::ProgressBar>);

impl Bar {
    fn new(runs: usize, label: &str, enabled: bool) -> Bar {
        Bar(enabled.then(|| {
            let b = indicatif::ProgressBar::new(runs as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:30}] {pos}/{len} runs · {elapsed} · ETA {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message(label.to_string());
            b
        }))
    }
    fn inc(&self) {
        if let Some(b) = &self.0 {
            b.inc(1);
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// How the sweeps of one script are run.
pub struct Runner<'a> {
    /// Threads (0: one per core).
    pub threads: usize,
    /// Ctrl-C.
    pub stop: Option<StopFlag>,
    /// Whether a progress bar may be drawn (a terminal, no `--json`, no `--quiet`).
    pub bar: bool,
    /// The script's name.
    pub script: &'a str,
}

impl Runner<'_> {
    /// Runs `shard` of every sweep of `program`, area after area: a later sweep's
    /// runs plan over the earlier areas as derived (from the runs of a whole
    /// sweep; a shard plans over earlier areas only as the cache holds them).
    pub fn run(&self, program: &Program, key: &str, shard: Shard) -> Result<SweepRuns, RunError> {
        let mut p = program.clone();
        let earlier = if shard == Shard::ALL {
            None
        } else {
            cached(key)
        };
        let mut areas = Vec::new();
        for id in sweep::swept_areas(program) {
            let a = &program.force_areas[id.index()];
            let total = a.sweep.as_ref().map_or(0, |s| s.samples);
            let indices = shard.indices(total);
            let bar = Bar::new(indices.len(), &format!("sweep {}", a.name), self.bar);
            let runs =
                sweep::run_samples(&p, id, &indices, self.threads, self.stop.clone(), &|_| {
                    bar.inc()
                });
            bar.finish();
            if let Some(e) = interrupted(&runs, &self.stop) {
                return Err(e);
            }
            if shard == Shard::ALL {
                apply(&mut p, id, &sweep::reduce(&runs)?);
            } else if let Some(d) = earlier
                .as_ref()
                .and_then(|c| c.areas.iter().find(|c| c.area == a.name))
                .and_then(|c| sweep::reduce(c).ok())
            {
                apply(&mut p, id, &d);
            }
            areas.push(runs);
        }
        Ok(SweepRuns {
            dexl: VERSION.to_string(),
            key: key.to_string(),
            script: self.script.to_string(),
            shard,
            areas,
        })
    }
}

/// Ctrl-C during a sweep: its runs are not a result.
fn interrupted(runs: &AreaRuns, stop: &Option<StopFlag>) -> Option<RunError> {
    let hit = stop.as_ref().is_some_and(StopFlag::is_set)
        && runs.results.iter().any(|r| {
            r.failure
                .as_ref()
                .is_some_and(|f| f.code == RunCode::Interrupted.as_str())
        });
    hit.then(|| {
        RunError::new(
            RunCode::Interrupted,
            format!("the sweep of `{}` was interrupted", runs.area),
            "run it again; nothing was cached",
        )
    })
}

/// How an area came to be: from the cache, or swept now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source {
    /// Read from the cache.
    Cache,
    /// Swept now, taking this long (s) on this many threads.
    Swept(f64, usize),
    /// Merged from shards.
    Merged(usize),
}

/// The derived areas of `program`: from the cache unless `resweep`, else swept now
/// and cached. Returns the runs and where they came from.
pub fn derive(
    program: &Program,
    key: &str,
    runner: &Runner<'_>,
    resweep: bool,
) -> Result<(SweepRuns, Source), RunError> {
    if !resweep {
        if let Some(c) = cached(key) {
            return Ok((c, Source::Cache));
        }
    }
    let start = Instant::now();
    let runs = runner.run(program, key, Shard::ALL)?;
    let threads = if runner.threads == 0 {
        rayon::current_num_threads()
    } else {
        runner.threads
    };
    let src = Source::Swept(start.elapsed().as_secs_f64(), threads);
    if let Err(e) = store(&runs) {
        out::errln!("dexl: warning: the sweep is not cached: {}", e.message);
    }
    Ok((runs, src))
}

/// The line `dexl run` prints for a derived area.
pub fn source_line(d: &DerivedArea, src: Source) -> String {
    let failed = match d.failed.len() {
        0 => String::new(),
        n => format!(", {n} failed"),
    };
    match src {
        Source::Cache => format!(
            "force area `{}` from the sweep cache ({} runs{failed})",
            d.area, d.runs
        ),
        Source::Swept(s, th) => format!(
            "force area `{}` swept now ({} runs{failed}, {s:.1} s on {th} threads; cached)",
            d.area, d.runs
        ),
        Source::Merged(n) => format!(
            "force area `{}` merged from {n} shards ({} runs{failed}; cached)",
            d.area, d.runs
        ),
    }
}

/// Offsets in the units of a script: mm and deg.
fn offset_text(program: &Program, id: ForceAreaId, o: &[f64; 6]) -> String {
    let Some(sw) = program.force_areas[id.index()].sweep.as_ref() else {
        return String::new();
    };
    sw.axes
        .iter()
        .map(|a| {
            let v = o[a.axis.index()];
            if a.axis.is_rotation() {
                format!("{} = {:.3} deg", a.axis.name(), v.to_degrees())
            } else {
                format!("{} = {:.3} mm", a.axis.name(), v * 1e3)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The text of a derived area: header, one line per component, the failed runs.
pub fn area_text(program: &Program, id: ForceAreaId, d: &DerivedArea, src: Source) -> String {
    let a = &program.force_areas[id.index()];
    let counted = a.sweep.as_ref().is_some_and(|s| s.count_failed);
    let mut s = String::new();
    if let Some(sw) = &a.sweep {
        let axes: Vec<String> = sw
            .axes
            .iter()
            .map(|x| {
                if x.axis.is_rotation() {
                    format!(
                        "{} in [{}, {}] deg",
                        x.axis.name(),
                        x.lo.to_degrees(),
                        x.hi.to_degrees()
                    )
                } else {
                    format!("{} in [{}, {}] mm", x.axis.name(), x.lo * 1e3, x.hi * 1e3)
                }
            })
            .collect();
        s.push_str(&format!(
            "forces {}: sweep of {} on {} over {} ({} runs, {} steps; margin {})\n",
            a.name,
            sw.task,
            sw.backend.name(),
            axes.join(", "),
            d.runs,
            d.steps,
            sw.margin
        ));
    }
    s.push_str(&format!("  {}\n", source_line(d, src)));
    for (k, c) in COMPONENTS.iter().enumerate() {
        let (scale, unit) = if k < 3 { (1e3, "mN") } else { (1e6, "mN*mm") };
        let [lo, hi] = d.bounds[k];
        s.push_str(&format!(
            "  {c} in [{:.3}, {:.3}] {unit}   low: sample {} ({}) at t = {:.3} s   high: sample {} ({}) at t = {:.3} s\n",
            lo.value * scale,
            hi.value * scale,
            lo.sample,
            offset_text(program, id, &sample_offset(program, id, lo.sample)),
            lo.t,
            hi.sample,
            offset_text(program, id, &sample_offset(program, id, hi.sample)),
            hi.t,
        ));
    }
    if d.failed.is_empty() {
        s.push_str("  no run failed\n");
    } else {
        s.push_str(&format!(
            "  {} failed runs ({}):\n",
            d.failed.len(),
            if counted {
                "`failed = include`: their steps up to the failure count toward the box"
            } else {
                "left out of the box; `failed = include` counts their steps"
            }
        ));
        for (i, o, f) in &d.failed {
            let at = f.t.map(|t| format!(" at t = {t:.3} s")).unwrap_or_default();
            s.push_str(&format!(
                "    sample {i} ({}): {}: {}{at}\n",
                offset_text(program, id, o),
                f.code,
                f.message
            ));
        }
    }
    s
}

fn sample_offset(program: &Program, id: ForceAreaId, i: usize) -> [f64; 6] {
    program.force_areas[id.index()]
        .sweep
        .as_ref()
        .and_then(|sw| sweep::samples(sw).get(i).copied())
        .unwrap_or([0.0; 6])
}

/// The JSON of a derived area.
pub fn area_json(d: &DerivedArea, src: Source) -> serde_json::Value {
    let mut v = serde_json::to_value(d).unwrap_or_default();
    let source = match src {
        Source::Cache => "cache",
        Source::Swept(..) => "swept",
        Source::Merged(_) => "merged",
    };
    v["source"] = source.into();
    v["components"] = serde_json::json!(COMPONENTS);
    v
}

/// The settings of one `dexl sweep FILE`.
pub struct SweepConfig<'a> {
    /// Script.
    pub file: &'a Path,
    /// `--json`.
    pub json: bool,
    /// `--plot FILE`.
    pub plot: Option<&'a Path>,
    /// `--shard K/N`.
    pub shard: Option<Shard>,
    /// `--output FILE` for a shard's part.
    pub output: Option<&'a Path>,
    /// `--resweep`.
    pub resweep: bool,
    /// `--threads N`.
    pub threads: usize,
    /// Whether diagnostics are coloured.
    pub color: bool,
}

/// Parses `K/N` (1 ≤ K ≤ N).
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}` is not K/N (e.g. 1/4)"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("`{k}` is not a shard number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` is not a shard count"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {k}/{n}: K must be 1 … N"));
    }
    Ok(Shard { k, n })
}

fn fail(e: &RunError) -> ExitCode {
    out::errln!("dexl: error[{}]: {}", e.code, e.message);
    out::errln!("  help: {}", e.help);
    ExitCode::from(match e.code {
        RunCode::SweepFile => 2,
        // 128 + SIGINT, as `dexl run` exits when Ctrl-C stopped it.
        RunCode::Interrupted => 130,
        _ => 1,
    })
}

/// Reads and checks a script for a sweep; `Err` is the exit code after printing
/// its diagnostics.
fn checked(file: &Path, color: bool) -> Result<(Program, Vec<u8>, String), ExitCode> {
    let bytes = std::fs::read(file).map_err(|e| {
        out::errln!("dexl: cannot read {}: {e}", file.display());
        ExitCode::from(2)
    })?;
    let name = file.display().to_string();
    match dexl_lang::check_bytes(&name, &bytes) {
        Ok(p) => Ok((p, bytes, name)),
        Err(d) => {
            out::err!("{}", d.render_with(&crate::term::handler(color)));
            out::errln!(
                "{name}: {}",
                dexl_lang::diag::count(d.len(), "error", "errors")
            );
            Err(ExitCode::from(1))
        }
    }
}

/// `dexl sweep FILE`.
pub fn command(cfg: &SweepConfig<'_>, stop: StopFlag) -> ExitCode {
    let (program, bytes, name) = match checked(cfg.file, cfg.color) {
        Ok(c) => c,
        Err(code) => return code,
    };
    if sweep::swept_areas(&program).is_empty() {
        out::errln!("dexl: {name} has no `forces NAME from sweep …` area");
        return ExitCode::from(1);
    }
    let key = sweep::cache_key(&program, &bytes, VERSION);
    let runner = Runner {
        threads: cfg.threads,
        stop: Some(stop),
        bar: crate::term::Progress::wanted(cfg.json, false),
        script: &name,
    };
    if let Some(shard) = cfg.shard.filter(|s| *s != Shard::ALL) {
        let runs = match runner.run(&program, &key, shard) {
            Ok(r) => r,
            Err(e) => return fail(&e),
        };
        let default = PathBuf::from(format!(
            "{}.sweep-{}-of-{}.json",
            cfg.file
                .file_stem()
                .map_or("script".into(), |s| s.to_string_lossy()),
            shard.k,
            shard.n
        ));
        let path = cfg.output.map_or(default, Path::to_path_buf);
        if let Err(e) = write_json(&path, &runs) {
            return fail(&e);
        }
        let n: usize = runs.areas.iter().map(|a| a.results.len()).sum();
        let failed: usize = runs
            .areas
            .iter()
            .flat_map(|a| &a.results)
            .filter(|r| r.failure.is_some())
            .count();
        out::stdout(&format!(
            "{name}: shard {}/{} wrote {n} runs ({failed} failed) to {}; merge the shards with `dexl sweep merge`\n",
            shard.k,
            shard.n,
            path.display()
        ));
        return ExitCode::SUCCESS;
    }
    let (runs, src) = match derive(&program, &key, &runner, cfg.resweep) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    report(&program, &runs, src, cfg.json, cfg.plot)
}

/// Prints (and plots) the areas of a whole sweep's runs.
fn report(
    program: &Program,
    runs: &SweepRuns,
    src: Source,
    json: bool,
    plot: Option<&Path>,
) -> ExitCode {
    let mut text = String::new();
    let mut areas = Vec::new();
    let mut status = ExitCode::SUCCESS;
    for (id, a) in sweep::swept_areas(program).into_iter().zip(&runs.areas) {
        match sweep::reduce(a) {
            Ok(d) => {
                text.push_str(&area_text(program, id, &d, src));
                areas.push(area_json(&d, src));
            }
            Err(e) => {
                status = fail(&e);
            }
        }
    }
    if let Some(svg) = plot {
        if let Err(e) = crate::sweep_plot::draw(program, runs, svg) {
            out::errln!("dexl: cannot draw {}: {e}", svg.display());
            status = ExitCode::from(2);
        }
    }
    if json {
        crate::out::json(&serde_json::json!({
            "script": runs.script,
            "key": runs.key,
            "dexl": runs.dexl,
            "areas": areas,
        }));
    } else {
        out::stdout(&text);
    }
    status
}

/// `dexl sweep merge PARTS…`: the shards combined, reduced, printed and cached.
pub fn merge(parts: &[PathBuf], json: bool, plot: Option<&Path>, color: bool) -> ExitCode {
    let mut loaded = Vec::new();
    for p in parts {
        let text = match std::fs::read_to_string(p) {
            Ok(t) => t,
            Err(e) => return fail(&file_error(format!("cannot read {}: {e}", p.display()))),
        };
        match serde_json::from_str::<SweepRuns>(&text) {
            Ok(r) => loaded.push(r),
            Err(e) => {
                return fail(&RunError::new(
                    RunCode::SweepMerge,
                    format!("{} is not a sweep part: {e}", p.display()),
                    "merge the files `dexl sweep FILE --shard K/N` wrote",
                ))
            }
        }
    }
    let runs = match sweep::merge(&loaded) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    // The script as it is now must be the one the shards ran.
    let (program, bytes, _) = match checked(Path::new(&runs.script), color) {
        Ok(c) => c,
        Err(code) => return code,
    };
    if sweep::cache_key(&program, &bytes, VERSION) != runs.key || runs.dexl != VERSION {
        return fail(&RunError::new(
            RunCode::SweepMerge,
            format!(
                "{} changed since the shards ran (or another dexl ran them)",
                runs.script
            ),
            "run the shards again on the script as it is",
        ));
    }
    if let Err(e) = store(&runs) {
        out::errln!(
            "dexl: warning: the merged sweep is not cached: {}",
            e.message
        );
    }
    report(&program, &runs, Source::Merged(loaded.len()), json, plot)
}

/// Names of the swept axes of area `id` (for the plot).
pub fn axis_names(program: &Program, id: ForceAreaId) -> Vec<OffsetAxis> {
    program.force_areas[id.index()]
        .sweep
        .as_ref()
        .map(|s| s.axes.iter().map(|a| a.axis).collect())
        .unwrap_or_default()
}
