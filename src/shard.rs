//! The shard protocol: which robustness work units a shard computes, the shard file, and the
//! integrity checks `psc merge` makes before it assembles anything.
//!
//! Every shard file carries a **fingerprint** of exactly what it was computed from: the psc
//! version, the number of shards N, and every problem of the batch (its file name and its
//! canonical contents, or its input error). `merge` refuses a set whose fingerprints, versions
//! or N differ, a shard that appears twice and a missing shard, naming the shard file and what
//! differs; so shards of different problem files can never be mixed.

use crate::problem::Problem;
use crate::robustness::UnitValue;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Which robustness work units a run computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Every unit: the ordinary run.
    All,
    /// Shard k of n (1-based): unit u of the problem with batch index i is computed when
    /// (i + u) mod n = k − 1, where units count over the studies' commands in order
    /// ([`crate::study`]): the robustness block's (designs with a solution, then baselines) ×
    /// the sweep layout ([`crate::robustness::SweepShape`]), then the frontier's commanded
    /// points × the 1-D sweep units of that layout.
    Shard {
        /// This shard, 1 ≤ k ≤ n.
        k: usize,
        /// Number of shards.
        n: usize,
    },
    /// None: designs and baselines only (what `psc merge` recomputes).
    Nothing,
}

impl Selection {
    /// Whether unit `unit` (counted over all commands) of problem `index` is computed.
    ///
    /// ```
    /// use psc::internals::shard::Selection;
    /// // Every unit of every problem is taken by exactly one of N shards.
    /// for (index, unit) in [(0, 0), (0, 5), (3, 7)] {
    ///     let takers = (1..=3).filter(|&k| Selection::Shard { k, n: 3 }.takes(index, unit)).count();
    ///     assert_eq!(takers, 1);
    /// }
    /// assert!(Selection::Shard { k: 2, n: 3 }.takes(0, 1));
    /// assert!(Selection::All.takes(0, 1) && !Selection::Nothing.takes(0, 1));
    /// ```
    pub fn takes(self, index: usize, unit: usize) -> bool {
        match self {
            Selection::All => true,
            Selection::Shard { k, n } => (index + unit) % n == k - 1,
            Selection::Nothing => false,
        }
    }
}

/// One problem of a shard: what it was computed from and its unit values.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardProblem {
    /// Batch index of the problem.
    pub index: usize,
    /// Its file name.
    pub file: String,
    /// The validated problem (None when the file was bad input).
    pub problem: Option<Problem>,
    /// Why the file is bad input.
    pub error: Option<String>,
    /// (command, unit, value).
    pub units: Vec<(usize, usize, UnitValue)>,
}

/// What one shard writes: the problems (so that merge needs nothing else) and its unit values.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile {
    /// psc's version (merge refuses shards of another version).
    pub psc_version: String,
    /// [k, n]: this is shard k of n.
    pub shard: [usize; 2],
    /// FNV-1a 64 of the canonical batch description ([`fingerprint`]), in hex.
    pub fingerprint: String,
    /// FNV-1a 64 of the shard's payload (every problem's unit values, [`payload_digest`]), in
    /// hex: against accidents (a hand edit, a damaged copy), not a security boundary — whoever
    /// can edit a shard can recompute it; merge checks every unit value itself.
    pub payload_digest: String,
    /// Every problem of the batch, in batch order.
    pub problems: Vec<ShardProblem>,
}

/// One loaded problem of a batch: its file label and the problem or the error.
pub type Source<'a> = (&'a str, Result<&'a Problem, String>);

/// The canonical description of what a shard set computes: version, N and every problem.
fn canonical(n: usize, sources: &[Source]) -> String {
    let problems: Vec<serde_json::Value> = sources
        .iter()
        .map(|(file, p)| match p {
            Ok(p) => serde_json::json!({"file": file, "problem": p}),
            Err(e) => serde_json::json!({"file": file, "error": e}),
        })
        .collect();
    serde_json::json!({
        "psc_version": env!("CARGO_PKG_VERSION"),
        "n": n,
        "problems": problems,
    })
    .to_string()
}

/// FNV-1a, 64 bits: a fingerprint, not a security measure (merge also compares the problems).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The fingerprint of a shard set of `n` shards over these problems.
pub fn fingerprint(n: usize, sources: &[Source]) -> String {
    format!("{:016x}", fnv1a(&canonical(n, sources)))
}

/// The digest of a shard's payload: FNV-1a 64 of the JSON of every problem's units, in order.
pub fn payload_digest<'a>(
    units: impl Iterator<Item = &'a Vec<(usize, usize, UnitValue)>>,
) -> String {
    let text: Vec<String> = units
        .map(|u| serde_json::to_string(u).unwrap_or_default())
        .collect();
    format!("{:016x}", fnv1a(&text.join("\n")))
}

/// Largest Vib% a shard's unit may hold (a computed Vib% is far below it; the bound keeps the
/// Monte Carlo statistics of merged values finite).
pub const MAX_UNIT_VIB_PCT: f64 = 1e12;

/// Most shards in a set: the command line's `--shard K/N` rule (N ≤ 10⁶).
pub const MAX_SHARDS: usize = 1_000_000;

impl ShardFile {
    /// Shard k of n of the batch `sources`, with each problem's unit values.
    pub fn new(
        k: usize,
        n: usize,
        sources: &[Source],
        units: Vec<Vec<(usize, usize, UnitValue)>>,
    ) -> ShardFile {
        ShardFile {
            psc_version: env!("CARGO_PKG_VERSION").to_string(),
            shard: [k, n],
            fingerprint: fingerprint(n, sources),
            payload_digest: payload_digest(units.iter()),
            problems: sources
                .iter()
                .zip(units)
                .enumerate()
                .map(|(index, ((file, p), units))| ShardProblem {
                    index,
                    file: file.to_string(),
                    problem: p.as_ref().ok().map(|p| (*p).clone()),
                    error: p.as_ref().err().cloned(),
                    units,
                })
                .collect(),
        }
    }

    /// The sources this shard says it was computed from.
    fn sources(&self) -> Vec<Source<'_>> {
        self.problems
            .iter()
            .map(|p| {
                let src = match (&p.problem, &p.error) {
                    (Some(pr), _) => Ok(pr),
                    (None, e) => Err(e.clone().unwrap_or_default()),
                };
                (p.file.as_str(), src)
            })
            .collect()
    }

    /// The shard file's name: `SHARD-K-of-N.json`.
    pub fn file_name(k: usize, n: usize) -> String {
        format!("SHARD-{k}-of-{n}.json")
    }
}

/// A shard file named on the command line or found in a folder.
pub(crate) struct ReadShard {
    pub path: PathBuf,
    pub file: ShardFile,
}

/// The `SHARD-*` files of the named folders (sorted) and the named files.
pub(crate) fn shard_paths(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let inner = crate::files::list_folder(p, |f| {
                f.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("SHARD-"))
            })
            .map_err(|e| e.to_string())?;
            if inner.is_empty() {
                return Err(format!("{}: holds no SHARD-*.json file", p.display()));
            }
            out.extend(inner);
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(format!("{}: no such shard file or folder", p.display()));
        }
    }
    if out.is_empty() {
        return Err("no shard files found".into());
    }
    Ok(out)
}

/// Reads and parses shard files (at most 64 × [`crate::problem::MAX_FILE_BYTES`] each).
pub(crate) fn read_shards(paths: &[PathBuf]) -> Result<Vec<ReadShard>, String> {
    paths
        .iter()
        .map(|path| {
            let text = crate::files::read_capped(path, 64 * crate::problem::MAX_FILE_BYTES)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let file: ShardFile = serde_json::from_str(&text).map_err(|e| {
                format!(
                    "{}: not a psc shard file of this version: {e}",
                    path.display()
                )
            })?;
            Ok(ReadShard {
                path: path.clone(),
                file,
            })
        })
        .collect()
}

/// What differs between two shards' sources, in words.
fn difference(a: &ShardFile, b: &ShardFile) -> String {
    let (sa, sb) = (a.sources(), b.sources());
    if sa.len() != sb.len() {
        return format!(
            "it holds {} problem files, the first shard {}",
            sb.len(),
            sa.len()
        );
    }
    for ((fa, pa), (fb, pb)) in sa.iter().zip(&sb) {
        if fa != fb {
            return format!("it was computed from problem file {fb}, the first shard from {fa}");
        }
        let ja = pa
            .as_ref()
            .map(|p| serde_json::to_string(p).unwrap_or_default());
        let jb = pb
            .as_ref()
            .map(|p| serde_json::to_string(p).unwrap_or_default());
        if ja != jb {
            return format!(
                "its copy of {fb} differs from the first shard's (a changed problem file)"
            );
        }
    }
    "its fingerprint does not match its contents (an edited shard file)".into()
}

/// Checks that the shards form one complete set: same version, same N (1 ≤ N ≤
/// [`MAX_SHARDS`], checked before anything is allocated for it), same fingerprint, each K
/// once, none missing, each fingerprint and payload digest matching the shard's own contents,
/// and every unit value finite with 0 ≤ Vib% ≤ [`MAX_UNIT_VIB_PCT`]. Returns N.
pub(crate) fn check_set(shards: &[ReadShard]) -> Result<usize, String> {
    let first = shards.first().ok_or("no shard files found")?;
    let n = first.file.shard[1];
    let show = |s: &ReadShard| s.path.display().to_string();
    for s in shards {
        let f = &s.file;
        let [k, nn] = f.shard;
        if !(1..=MAX_SHARDS).contains(&nn) || !(1..=nn).contains(&k) {
            return Err(format!(
                "{}: shard = [{k}, {nn}]: must be [K, N] with whole numbers 1 ≤ K ≤ N ≤ {MAX_SHARDS}",
                show(s)
            ));
        }
        let digest = payload_digest(f.problems.iter().map(|p| &p.units));
        if digest != f.payload_digest {
            return Err(format!(
                "{}: payload digest {} does not match its unit values ({digest}): an edited or damaged shard file",
                show(s),
                f.payload_digest
            ));
        }
        for (i, p) in f.problems.iter().enumerate() {
            if p.index != i {
                return Err(format!(
                    "{}: problems[{i}].index = {}: must be {i} (batch order)",
                    show(s),
                    p.index
                ));
            }
            if let Some((c, u, v)) = p.units.iter().find(|(_, _, v)| {
                !(v.vib_pct.is_finite() && (0.0..=MAX_UNIT_VIB_PCT).contains(&v.vib_pct))
            }) {
                return Err(format!(
                    "{}: problems[{i}] ({}) unit ({c}, {u}): vib_pct = {}: must be finite, 0 ≤ Vib% ≤ {MAX_UNIT_VIB_PCT:e}",
                    show(s),
                    p.file,
                    v.vib_pct
                ));
            }
        }
        if f.psc_version != env!("CARGO_PKG_VERSION") {
            return Err(format!(
                "{}: written by psc {}, this is psc {}: rerun the shard",
                show(s),
                f.psc_version,
                env!("CARGO_PKG_VERSION")
            ));
        }
        let own = fingerprint(f.shard[1], &f.sources());
        if own != f.fingerprint {
            return Err(format!(
                "{}: fingerprint {} does not match its contents ({own}): an edited or damaged shard file",
                show(s),
                f.fingerprint
            ));
        }
    }
    let mut seen: Vec<Option<&ReadShard>> = vec![None; n.max(1)];
    for s in shards {
        let [k, nn] = s.file.shard;
        if nn != n {
            return Err(format!(
                "{}: shard {k} of {nn}, but {} is a shard of {n}: all shards must come from one --shard K/N set",
                show(s),
                show(first)
            ));
        }
        if s.file.fingerprint != first.file.fingerprint {
            return Err(format!(
                "{}: fingerprint {} differs from {}'s {}: {}",
                show(s),
                s.file.fingerprint,
                show(first),
                first.file.fingerprint,
                difference(&first.file, &s.file)
            ));
        }
        if let Some(other) = seen[k - 1] {
            return Err(format!(
                "{}: shard {k}/{n} appears twice (also {})",
                show(s),
                show(other)
            ));
        }
        seen[k - 1] = Some(s);
    }
    if let Some(k) = seen.iter().position(|s| s.is_none()) {
        return Err(format!(
            "shard {}/{n} is missing (found {} of {n} shards)",
            k + 1,
            shards.len()
        ));
    }
    Ok(n)
}

/// The unit values of problem `index` over all shards, per command: `per[c]` units of command c
/// (the robustness block's commands, then the frontier's).
pub(crate) fn gather_units(
    shards: &[ReadShard],
    index: usize,
    per: &[usize],
) -> Result<Vec<Vec<UnitValue>>, String> {
    let commands = per.len();
    let firsts: Vec<usize> = per
        .iter()
        .scan(0, |at, &n| {
            let first = *at;
            *at += n;
            Some(first)
        })
        .collect();
    let mut values: Vec<Vec<Option<UnitValue>>> = per.iter().map(|&n| vec![None; n]).collect();
    for s in shards {
        let [k, n] = s.file.shard;
        let units = s.file.problems.get(index).map_or(&[][..], |p| &p.units);
        for &(c, u, v) in units {
            let slot = values
                .get_mut(c)
                .and_then(|row| row.get_mut(u))
                .ok_or_else(|| {
                    format!(
                        "{}: unit ({c}, {u}) lies outside the problem's {commands} commands' units",
                        s.path.display()
                    )
                })?;
            if !(Selection::Shard { k, n }).takes(index, firsts[c] + u) {
                return Err(format!(
                    "{}: unit ({c}, {u}) belongs to another shard than {k} of {n}",
                    s.path.display()
                ));
            }
            if slot.replace(v).is_some() {
                return Err(format!("{}: unit ({c}, {u}) given twice", s.path.display()));
            }
        }
    }
    values
        .into_iter()
        .enumerate()
        .map(|(c, row)| {
            row.into_iter()
                .enumerate()
                .map(|(u, v)| v.ok_or_else(|| format!("no shard holds unit ({c}, {u})")))
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_belongs_to_exactly_one_shard() {
        for n in 1..6 {
            for i in 0..4 {
                for u in 0..50 {
                    let owners = (1..=n)
                        .filter(|&k| Selection::Shard { k, n }.takes(i, u))
                        .count();
                    assert_eq!(owners, 1);
                }
            }
        }
        assert!(Selection::All.takes(3, 7) && !Selection::Nothing.takes(3, 7));
    }

    #[test]
    fn fingerprint_depends_on_every_problem_and_n() {
        let p: Problem =
            crate::problem::load_problem(include_str!("../problems/paper-table3.json"))
                .unwrap()
                .into_inner();
        let mut q = p.clone();
        q.limits.distance = 0.61;
        let a = fingerprint(2, &[("a.json", Ok(&p))]);
        assert_eq!(a, fingerprint(2, &[("a.json", Ok(&p))]));
        assert_ne!(a, fingerprint(3, &[("a.json", Ok(&p))]));
        assert_ne!(a, fingerprint(2, &[("a.json", Ok(&q))]));
        assert_ne!(a, fingerprint(2, &[("b.json", Ok(&p))]));
        assert_ne!(a, fingerprint(2, &[("a.json", Err("bad".into()))]));
    }
}
