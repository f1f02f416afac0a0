//! The `psc` command line: parses arguments (clap) and dispatches to `run`, `batch` (optionally
//! one shard of it), `merge` and `identify`. Exit codes: 0 success, 2 bad input or usage
//! (clap's own code for usage errors; also the environment's faults: an output folder that
//! cannot be written, with the path and the OS error), 1 an internal failure of psc. Messages
//! go to stderr, one line per
//! problem, then detail.

use crate::batch::{self, Failure, Loaded, Outcome, Tally};
use crate::report;
use crate::shard::Selection;
use clap::builder::TypedValueParser;
use clap::{Args, Parser, Subcommand};
use std::ffi::OsStr;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Most worker threads `--threads` may ask for.
pub const MAX_THREADS: usize = 256;

/// Exit status of the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Every problem done.
    Ok = 0,
    /// psc is at fault (a panic, a file it cannot render).
    Internal = 1,
    /// The input or the environment is at fault (usage, a bad problem file, an output folder
    /// that cannot be written).
    BadInput = 2,
}

type Failed = (Exit, String);

#[derive(Parser, Debug)]
#[command(
    name = "psc",
    version,
    about = "Polynomial shaped commands: rest-to-rest jib accelerations with zero residual vibration",
    after_help = "Exit codes: 0 success, 2 bad input or usage, 1 an internal failure of psc."
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Design, simulate and print the result JSON of one problem file.
    Run {
        /// The problem file (JSON).
        problem: PathBuf,
        /// Write DIR/<name>.json, .md, .csv and the SVG figures instead of printing.
        #[arg(long, value_name = "DIR", value_parser = non_empty_path())]
        out: Option<PathBuf>,
        /// Add clarabel's wall-clock solve times (makes runs differ).
        #[arg(long)]
        timings: bool,
        #[command(flatten)]
        threads: Threads,
    },
    /// Run every problem file (a folder means its *.json) in parallel.
    Batch {
        /// Problem files or folders.
        #[arg(required = true, value_name = "PATH")]
        inputs: Vec<PathBuf>,
        #[command(flatten)]
        common: Common,
        #[command(flatten)]
        threads: Threads,
        /// Only the K-th of N parts of the work, written to DIR/SHARD-K-of-N.json for `psc merge`.
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
    },
    /// Print the JSON Schema of problem files (for editors; validation stays stricter).
    Schema,
    /// Identify modes (free decay) or, with --plant, tank parameters from a measured record.
    Identify(IdentifyArgs),
    /// Join a complete shard set into the files an unsharded batch writes.
    Merge {
        /// Shard folders or SHARD-K-of-N.json files.
        #[arg(required = true, value_name = "SHARD_DIR")]
        inputs: Vec<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
}

#[derive(Args, Debug)]
struct Threads {
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS as i64))]
    threads: Option<u32>,
}

#[derive(Args, Debug)]
struct IdentifyArgs {
    /// The record (CSV with t_s and signal columns).
    record: PathBuf,
    /// A signal column to fit (repeatable; default every column but t_s and the u columns).
    #[arg(long = "signal", value_name = "COLUMN")]
    signals: Vec<String>,
    /// Keep rows from this time on (s).
    #[arg(long, value_name = "SECONDS")]
    from: Option<f64>,
    /// Keep rows up to this time (s).
    #[arg(long, value_name = "SECONDS")]
    to: Option<f64>,
    /// Number of modes K (default: chosen by BIC).
    #[arg(long, value_name = "K")]
    modes: Option<usize>,
    /// Grey-box: the problem whose suspended_tank plant is fitted.
    #[arg(long, value_name = "PROBLEM.json", requires = "fit")]
    plant: Option<PathBuf>,
    /// Grey-box: the parameters to fit (depth, cable_length, damping_ratio).
    #[arg(long, value_name = "NAMES", value_delimiter = ',', requires = "plant")]
    fit: Vec<String>,
    /// Grey-box: the problem's design whose command was run (or torb), when the record has no u_ddot_m_per_s2.
    #[arg(long, value_name = "LABEL", requires = "plant")]
    design: Option<String>,
    /// Write DIR/<record>-identify.json, .md, .svg (and the identified problem) instead of printing.
    #[arg(long, value_name = "DIR", value_parser = non_empty_path())]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct Common {
    /// The output folder.
    #[arg(long, value_name = "DIR", required = true, value_parser = non_empty_path())]
    out: PathBuf,
    /// No per-problem lines and no progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Add clarabel's wall-clock solve times (makes runs differ).
    #[arg(long)]
    timings: bool,
}

/// A path that is not empty or blank; any bytes otherwise (non-UTF-8 names included).
fn non_empty_path() -> impl TypedValueParser<Value = PathBuf> {
    clap::builder::OsStringValueParser::new().try_map(|s| {
        if s.to_string_lossy().trim().is_empty() {
            Err("must name a folder (an empty path is not the current folder)")
        } else {
            Ok(PathBuf::from(s))
        }
    })
}

fn parse_shard(v: &str) -> Result<(usize, usize), String> {
    let parsed = v.split_once('/').and_then(|(k, n)| {
        Some((
            k.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((k, n)) if k >= 1 && k <= n && n <= 1_000_000 => Ok((k, n)),
        _ => Err("must be K/N with whole numbers 1 ≤ K ≤ N ≤ 1000000".into()),
    }
}

/// Entry point used by `main`; returns the exit code.
///
/// ```
/// use psc::internals::cli::{Exit, main_with_args};
/// assert_eq!(main_with_args(&["schema"]), Exit::Ok as i32);
/// assert_eq!(main_with_args(&["run", "no-such-file.json"]), Exit::BadInput as i32);
/// assert_eq!(main_with_args(&["frobnicate"]), Exit::BadInput as i32);
/// ```
///
/// Arguments are OS strings: a path that is not UTF-8 is a path like any other.
pub fn main_with_args<S: AsRef<OsStr>>(args: &[S]) -> i32 {
    let argv = std::iter::once(OsStr::new("psc")).chain(args.iter().map(AsRef::as_ref));
    let cli = match Cli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            // Through print!/eprint! (not clap's own writer) so that a test harness captures
            // it: the CLI fuzz test's hundreds of usage errors stay out of CI's log.
            use std::io::IsTerminal;
            let text = e.render();
            let (to_err, styled) = if e.use_stderr() {
                (true, std::io::stderr().is_terminal())
            } else {
                (false, std::io::stdout().is_terminal())
            };
            let text = if styled {
                text.ansi().to_string()
            } else {
                text.to_string()
            };
            if to_err {
                eprint!("{text}");
            } else {
                print!("{text}");
            }
            return if e.use_stderr() {
                Exit::BadInput
            } else {
                Exit::Ok
            } as i32;
        }
    };
    let outcome = match cli.command {
        Cmd::Run {
            problem,
            out,
            timings,
            threads,
        } => run_cmd(problem, out, timings, threads.threads),
        Cmd::Batch {
            inputs,
            common,
            threads,
            shard,
        } => batch_cmd(&inputs, &common, threads.threads, shard),
        Cmd::Merge { inputs, common } => merge_cmd(&inputs, &common),
        Cmd::Identify(a) => identify_cmd(&a),
        Cmd::Schema => {
            println!("{}", crate::problem::json_schema());
            Ok(Exit::Ok)
        }
    };
    match outcome {
        Ok(code) => code as i32,
        Err((code, msg)) => {
            eprintln!("{msg}");
            code as i32
        }
    }
}

fn internal(m: impl std::fmt::Display) -> Failed {
    (Exit::Internal, format!("psc: {m}"))
}

fn bad(m: impl std::fmt::Display) -> Failed {
    (Exit::BadInput, format!("psc: {m}"))
}

/// A pool of `threads` workers (default: one per core).
fn pool(threads: Option<u32>) -> Result<rayon::ThreadPool, Failed> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.map_or(0, |t| t as usize))
        .build()
        .map_err(|e| internal(format!("cannot start threads: {e}")))
}

fn run_cmd(
    file: PathBuf,
    out: Option<PathBuf>,
    timings: bool,
    threads: Option<u32>,
) -> Result<Exit, Failed> {
    let problem = batch::load_file(&file).map_err(|e| {
        (
            Exit::BadInput,
            format!("{}: bad input\n  {e}", file.display()),
        )
    })?;
    if let Some(dir) = &out {
        let outputs = crate::study::output_files(&problem);
        batch::check_out(dir, &outputs, std::slice::from_ref(&file)).map_err(bad)?;
    }
    // Without --out no trajectory file is written, so its simulation at the export rate is
    // skipped (time and memory: up to 10⁶ rows per design); the printed JSON does not depend
    // on `export` (tests/cli.rs).
    let to_run = if out.is_none() {
        problem.without_exports()
    } else {
        problem.clone()
    };
    let run = match pool(threads)?.install(|| batch::run_isolated(&to_run, 0, Selection::All)) {
        Outcome::Done(run) => run,
        Outcome::Failed(Failure::BadInput(e)) => {
            return Err((
                Exit::BadInput,
                format!("{}: bad input\n  {e}", file.display()),
            ));
        }
        Outcome::Failed(f @ Failure::Simulation(_)) => {
            return Err((
                Exit::BadInput,
                format!("{}: {}", file.display(), f.message()),
            ));
        }
        Outcome::Failed(Failure::Internal(e)) => {
            return Err((Exit::Internal, format!("{}: {e}", file.display())));
        }
    };
    match out {
        None => {
            let exports: Vec<&str> = run
                .result
                .designs
                .iter()
                .zip(&problem.designs)
                .filter(|(_, spec)| crate::problem::export_of(&problem, spec).is_some())
                .map(|(d, _)| d.label.as_str())
                .collect();
            if !exports.is_empty() {
                eprintln!(
                    "psc: note: `export` of {} is written only with --out DIR (the trajectory CSV is a file, not part of the printed JSON)",
                    exports.join(", ")
                );
            }
            print!(
                "{}",
                report::to_json(&run.result, timings).map_err(internal)?
            );
            Ok(Exit::Ok)
        }
        Some(dir) => {
            let _lock = crate::files::lock_folder(&dir).map_err(bad)?;
            report::write_problem(&dir, &run, timings).map_err(|e| match e {
                report::WriteError::Render(e) => internal(e),
                report::WriteError::Io(e) => bad(e),
            })?;
            eprintln!(
                "{}: ok ({} designs) → {}",
                file.display(),
                run.result.designs.len(),
                dir.display()
            );
            Ok(Exit::Ok)
        }
    }
}

fn identify_cmd(a: &IdentifyArgs) -> Result<Exit, Failed> {
    use crate::identify::{self, Identified};
    let shown = a.record.display();
    let input = |e: &dyn std::fmt::Display| (Exit::BadInput, format!("{shown}: bad input\n  {e}"));
    let text = crate::files::read_capped(&a.record, identify::record::MAX_RECORD_BYTES)
        .map_err(|e| input(&e))?;
    let found = match &a.plant {
        None => {
            let opts = identify::DecayOptions {
                signals: a.signals.clone(),
                from: a.from,
                to: a.to,
                modes: a.modes,
            };
            Identified::FreeDecay(
                identify::identify_free_decay(&text, &opts).map_err(|e| input(&e))?,
            )
        }
        Some(p) => {
            let bad_problem = |e: &dyn std::fmt::Display| {
                (Exit::BadInput, format!("{}: bad input\n  {e}", p.display()))
            };
            let ptext = crate::files::read_capped(p, crate::problem::MAX_FILE_BYTES)
                .map_err(|e| bad_problem(&e))?;
            let problem = crate::problem::load_problem(&ptext).map_err(|e| bad_problem(&e))?;
            let json: serde_json::Value =
                serde_json::from_str(&ptext).map_err(|e| bad_problem(&e))?;
            if a.from.is_some() || a.modes.is_some() || !a.signals.is_empty() {
                return Err(bad(
                    "--from, --modes and --signal are for free decays; a grey-box record starts at t = 0 and fits theta_rad and sum_q_m",
                ));
            }
            Identified::GreyBox(
                identify::greybox::identify_grey_box(
                    &text,
                    &problem,
                    &json,
                    &a.fit,
                    a.to,
                    a.design.as_deref(),
                )
                .map_err(|e| input(&e))?,
            )
        }
    };
    match &a.out {
        None => print!(
            "{}",
            report::identify::identify_json(&found).map_err(internal)?
        ),
        Some(dir) => {
            let stem = a
                .record
                .file_stem()
                .map_or("record".into(), |s| s.to_string_lossy());
            let names =
                report::identify::write_identification(dir, &stem, &found).map_err(internal)?;
            eprintln!(
                "{shown}: identified → {} ({})",
                dir.display(),
                names.join(", ")
            );
        }
    }
    Ok(Exit::Ok)
}

/// An indicatif bar on stderr; hidden with `--quiet` or when stderr is not a terminal.
fn progress_bar(quiet: bool, total: usize) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} problems, {elapsed}")
    {
        bar.set_style(style);
    }
    bar
}

fn batch_cmd(
    inputs: &[PathBuf],
    common: &Common,
    threads: Option<u32>,
    shard: Option<(usize, usize)>,
) -> Result<Exit, Failed> {
    let loaded = batch::load_all(inputs).map_err(bad)?;
    batch::check_collisions(&loaded).map_err(bad)?;
    let outputs = match shard {
        None => batch::planned_outputs(&loaded),
        Some((k, n)) => vec![crate::shard::ShardFile::file_name(k, n)],
    };
    let paths: Vec<PathBuf> = loaded.iter().map(|l| l.path.clone()).collect();
    batch::check_out(&common.out, &outputs, &paths).map_err(bad)?;
    let pool = pool(threads)?;
    let selection = match shard {
        Some((k, n)) => Selection::Shard { k, n },
        None => Selection::All,
    };
    let bar = progress_bar(common.quiet, loaded.len());
    let mut outcomes = pool.install(|| batch::run_all(&loaded, selection, || bar.inc(1)));
    bar.finish_and_clear();
    match shard {
        None => {
            batch::write_outputs(&common.out, &loaded, &mut outcomes, common.timings)
                .map_err(bad)?;
        }
        Some((k, n)) => {
            batch::write_shard(&common.out, k, n, &loaded, &outcomes).map_err(bad)?;
        }
    }
    report_outcomes(&loaded, &outcomes, common.quiet);
    finish(batch::tally(&outcomes))
}

fn merge_cmd(inputs: &[PathBuf], common: &Common) -> Result<Exit, Failed> {
    let (loaded, mut outcomes) = batch::merge(inputs).map_err(bad)?;
    let shards = crate::shard::shard_paths(inputs).map_err(bad)?;
    batch::check_out(&common.out, &batch::planned_outputs(&loaded), &shards).map_err(bad)?;
    batch::write_outputs(&common.out, &loaded, &mut outcomes, common.timings).map_err(bad)?;
    report_outcomes(&loaded, &outcomes, common.quiet);
    finish(batch::tally(&outcomes))
}

fn report_outcomes(loaded: &[Loaded], outcomes: &[Outcome], quiet: bool) {
    for (l, o) in loaded.iter().zip(outcomes) {
        match o {
            Outcome::Done(r) if !quiet => {
                eprintln!("{}: ok ({} designs)", l.label, r.result.designs.len())
            }
            Outcome::Done(_) => {}
            Outcome::Failed(Failure::BadInput(e)) => eprintln!("{}: bad input\n  {e}", l.label),
            Outcome::Failed(f @ Failure::Simulation(_)) => {
                eprintln!("{}: {}", l.label, f.message())
            }
            Outcome::Failed(Failure::Internal(e)) => eprintln!("{}: {e}", l.label),
        }
    }
}

fn finish(t: Tally) -> Result<Exit, Failed> {
    if t.internal > 0 {
        Err((
            Exit::Internal,
            format!(
                "psc: {} of {} problem files failed inside psc, {} had bad input (see SUMMARY.md)",
                t.internal,
                t.total,
                t.bad_input + t.simulation
            ),
        ))
    } else if t.bad_input + t.simulation > 0 {
        Err((
            Exit::BadInput,
            format!(
                "psc: {} of {} problem files failed (see SUMMARY.md)",
                t.bad_input + t.simulation,
                t.total
            ),
        ))
    } else {
        Ok(Exit::Ok)
    }
}
