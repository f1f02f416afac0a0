//! The output folder is a trust boundary, and a merge checks what it merges (issue 24): planted
//! symlinks, inputs in the output folder, concurrent writers, the environment's faults, stale
//! temporary files, non-UTF-8 paths, tampered shard values and shard counts. Each test failed
//! on the code before the fix.

use psc::internals::shard::ShardFile;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

mod common;
use common::{BIN, code, stderr, tmp};

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// A small tank problem with a depth sweep (cheap).
fn small(name: &str) -> String {
    format!(
        r#"{{"name": "{name}",
  "plant": {{"kind": "suspended_tank",
            "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
            "liquid": {{"depth": 0.025, "density": 1000.0}}, "cable_length": 0.3, "modes": 1}},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "designs": [{{"label": "smooth", "smoothness": "smooth", "tau": 1.6}}],
  "robustness": {{"depth": {{"range": [-0.3, 0.3], "points": 5}}}}}}"#
    )
}

/// A folder holding `p.json` (problem name `p`).
fn input(tag: &str) -> PathBuf {
    let d = tmp(tag);
    std::fs::write(d.join("p.json"), small("p")).unwrap();
    d
}

fn psc<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn batch(input: &Path, out: &Path) -> Output {
    psc(&[
        "batch".as_ref(),
        input.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ])
}

/// The names MANIFEST.txt lists.
fn manifest(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("MANIFEST.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(str::to_string)
        .collect()
}

#[cfg(unix)]
#[test]
fn planted_symlinks_are_replaced_never_written_through() {
    use std::os::unix::fs::symlink;
    let inp = input("sym-in");
    let base = tmp("sym-base");
    let out = base.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let victims: Vec<PathBuf> = (0..4).map(|i| base.join(format!("victim{i}"))).collect();
    for v in &victims {
        std::fs::write(v, "precious").unwrap();
    }
    // At a destination name, at psc's temporary pattern, and at the old pid-named pattern.
    symlink(&victims[0], out.join("SUMMARY.md")).unwrap();
    symlink(&victims[1], out.join("p.json")).unwrap();
    symlink(&victims[2], out.join(".psc-tmp-abcdef")).unwrap();
    symlink(&victims[3], out.join(".SUMMARY.md.tmp-4242")).unwrap();
    let r = batch(&inp, &out);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    for v in &victims {
        assert_eq!(std::fs::read_to_string(v).unwrap(), "precious", "{v:?}");
    }
    for f in ["SUMMARY.md", "p.json"] {
        let m = std::fs::symlink_metadata(out.join(f)).unwrap();
        assert!(m.file_type().is_file(), "{f} is a regular file now");
    }
    assert!(
        std::fs::read_to_string(out.join("SUMMARY.md"))
            .unwrap()
            .contains("| p |")
    );
    let left: Vec<String> = names(&out)
        .into_iter()
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

#[test]
fn an_input_in_the_output_folder_is_never_overwritten() {
    let d = input("in-is-out");
    let before = std::fs::read(d.join("p.json")).unwrap();
    let r = batch(&d, &d);
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert!(
        stderr(&r).contains("p.json") && stderr(&r).contains("is an input"),
        "{}",
        stderr(&r)
    );
    let r = psc(&[
        "run".as_ref(),
        d.join("p.json").as_os_str(),
        "--out".as_ref(),
        d.as_os_str(),
    ]);
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert_eq!(std::fs::read(d.join("p.json")).unwrap(), before);
    assert_eq!(names(&d), ["p.json"], "nothing written");

    // An input that an old manifest of the folder lists would be removed as stale: refused too.
    let other = tmp("in-is-out-other");
    std::fs::write(other.join("q.json"), small("q")).unwrap();
    std::fs::write(d.join("MANIFEST.txt"), "# old\np.json\n").unwrap();
    let r = psc(&[
        "batch".as_ref(),
        other.as_os_str(),
        d.join("p.json").as_os_str(),
        "--out".as_ref(),
        d.as_os_str(),
    ]);
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert_eq!(std::fs::read(d.join("p.json")).unwrap(), before);
}

#[cfg(unix)]
#[test]
fn a_second_writer_waits_for_the_folder_lock() {
    let inp = input("lock-in");
    let out = tmp("lock-out");
    let held = std::fs::File::open(&out).unwrap();
    held.lock().unwrap();
    let child = Command::new(BIN)
        .arg("batch")
        .arg(&inp)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough for the batch to finish if it did not wait (it takes well under a second).
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        !out.join("SUMMARY.md").exists(),
        "nothing is written while another writer holds the folder"
    );
    held.unlock().unwrap();
    let r = child.wait_with_output().unwrap();
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(stderr(&r).contains("waiting"), "{}", stderr(&r));
    assert!(out.join("SUMMARY.md").exists());
}

#[test]
fn concurrent_batches_leave_one_consistent_folder() {
    let (a, b) = (tmp("conc-a"), tmp("conc-b"));
    for i in 0..3 {
        std::fs::write(a.join(format!("a{i}.json")), small(&format!("a{i}"))).unwrap();
        std::fs::write(b.join(format!("b{i}.json")), small(&format!("b{i}"))).unwrap();
    }
    let out = tmp("conc-out");
    for _ in 0..3 {
        let spawn = |inp: &Path| {
            Command::new(BIN)
                .arg("batch")
                .arg(inp)
                .arg("--out")
                .arg(&out)
                .arg("--quiet")
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (ca, cb) = (spawn(&a), spawn(&b));
        for c in [ca, cb] {
            let r = c.wait_with_output().unwrap();
            assert_eq!(code(&r), 0, "{}", stderr(&r));
        }
        // The folder holds exactly the files its manifest lists: one batch's, complete.
        let listed = manifest(&out);
        assert_eq!(names(&out), listed);
        let from_a = listed.iter().filter(|n| n.starts_with('a')).count();
        let from_b = listed.iter().filter(|n| n.starts_with('b')).count();
        assert!(from_a == 0 || from_b == 0, "{listed:?}");
        assert_eq!(from_a + from_b, 3 * 6, "{listed:?}");
    }
}

#[test]
fn environment_faults_are_exit_2_with_the_path_and_the_os_error() {
    let inp = input("env-in");
    let base = tmp("env");
    let file = base.join("plain-file");
    std::fs::write(&file, "x").unwrap();
    for out in [file.clone(), file.join("below"), PathBuf::from("/dev/null")] {
        let r = batch(&inp, &out);
        assert_eq!(code(&r), 2, "{out:?}: {}", stderr(&r));
        assert!(
            stderr(&r).contains(&out.display().to_string()),
            "{}",
            stderr(&r)
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");

    // A write that fails half way (here a folder where SUMMARY.md goes): exit 2 naming the
    // file and the OS error, and the manifest already lists what the batch wrote.
    let out = base.join("out");
    std::fs::create_dir_all(out.join("SUMMARY.md")).unwrap();
    let r = batch(&inp, &out);
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    let e = stderr(&r);
    assert!(e.contains("SUMMARY.md") && e.contains("os error"), "{e}");
    let listed = manifest(&out);
    for n in names(&out) {
        assert!(
            n == "SUMMARY.md" || listed.contains(&n),
            "{n} in no manifest"
        );
    }
    assert!(listed.contains(&"p.json".to_string()), "{listed:?}");
    std::fs::remove_dir(out.join("SUMMARY.md")).unwrap();
    // The next batch into the folder cleans up after it.
    let q = tmp("env-q");
    std::fs::write(q.join("q.json"), small("q")).unwrap();
    let r = batch(&q, &out);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert_eq!(names(&out), manifest(&out));
    assert!(
        !names(&out).iter().any(|n| n.starts_with("p")),
        "{:?}",
        names(&out)
    );
}

#[test]
fn stale_temporaries_of_a_killed_run_are_swept() {
    let inp = input("sweep-in");
    let out = tmp("sweep-out");
    std::fs::write(out.join(".psc-tmp-Xy12Zq"), vec![b'x'; 1000]).unwrap();
    std::fs::write(out.join(".p.json.tmp-12345"), "partial").unwrap();
    std::fs::write(out.join(".notes.tmp-draft"), "mine").unwrap(); // not psc's pattern
    let r = batch(&inp, &out);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let n = names(&out);
    assert!(
        !n.iter()
            .any(|f| f.starts_with(".psc-tmp-") || f == ".p.json.tmp-12345"),
        "{n:?}"
    );
    assert!(n.contains(&".notes.tmp-draft".to_string()));
}

#[cfg(unix)]
#[test]
fn non_utf8_paths_are_paths_not_panics() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let base = tmp("non-utf8");
    let odd = base.join(OsStr::from_bytes(b"caf\xe9"));
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::write(odd.join("p.json"), small("p")).unwrap();
    let out = base.join(OsStr::from_bytes(b"out-\xff"));
    let r = batch(&odd, &out);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(out.join("SUMMARY.md").is_file());
    let r = psc(&[
        "run".as_ref(),
        base.join(OsStr::from_bytes(b"no-\xff.json")).as_os_str(),
    ]);
    assert_eq!(code(&r), 2, "{}", stderr(&r));
}

#[test]
fn the_same_file_named_twice_runs_once() {
    let d = input("twice");
    let out = tmp("twice-out");
    let p = d.join("p.json");
    let dotted = d.join(".").join("p.json");
    let r = psc(&[
        "batch".as_ref(),
        p.as_os_str(),
        p.as_os_str(),
        dotted.as_os_str(),
        d.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    assert!(stderr(&r).contains("runs once"), "{}", stderr(&r));
    let summary = std::fs::read_to_string(out.join("SUMMARY.md")).unwrap();
    assert_eq!(summary.matches("| p |").count(), 1, "{summary}");
}

/// Shards 1/2 and 2/2 of `small("p")`, as parsed files.
fn shard_pair(tag: &str) -> (PathBuf, Vec<(PathBuf, ShardFile)>) {
    let inp = input(&format!("{tag}-in"));
    let dir = tmp(&format!("{tag}-shards"));
    let mut files = Vec::new();
    for k in 1..=2 {
        let r = psc(&[
            "batch".as_ref(),
            inp.as_os_str(),
            "--out".as_ref(),
            dir.as_os_str(),
            "--shard".as_ref(),
            format!("{k}/2").as_ref(),
            "--quiet".as_ref(),
        ]);
        assert_eq!(code(&r), 0, "{}", stderr(&r));
        let f = dir.join(format!("SHARD-{k}-of-2.json"));
        let parsed: ShardFile =
            serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        files.push((f, parsed));
    }
    (dir, files)
}

fn merge(dir: &Path, tag: &str) -> (Output, PathBuf) {
    let out = tmp(tag);
    let r = psc(&[
        "merge".as_ref(),
        dir.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ]);
    (r, out)
}

/// Rewrites a shard file; `digest`: recompute its payload digest and fingerprint (as one who
/// edits a shard on purpose would).
fn rewrite(path: &Path, mut f: ShardFile, digest: bool) {
    if digest {
        f.payload_digest =
            psc::internals::shard::payload_digest(f.problems.iter().map(|p| &p.units));
        let sources: Vec<psc::internals::shard::Source> = f
            .problems
            .iter()
            .map(|p| (p.file.as_str(), Ok(p.problem.as_ref().unwrap())))
            .collect();
        f.fingerprint = psc::internals::shard::fingerprint(f.shard[1], &sources);
    }
    std::fs::write(path, serde_json::to_string(&f).unwrap()).unwrap();
}

#[test]
fn merge_checks_every_unit_value() {
    let (dir, files) = shard_pair("vals");
    let (r, _) = merge(&dir, "vals-ok");
    assert_eq!(code(&r), 0, "{}", stderr(&r));
    let (path, original) = files[1].clone();
    assert!(!original.problems[0].units.is_empty());

    // A hand edit: the digest no longer matches.
    let mut f = original.clone();
    f.problems[0].units[0].2.vib_pct = 3.0;
    rewrite(&path, f, false);
    let (r, out) = merge(&dir, "vals-digest");
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert!(stderr(&r).contains("payload digest"), "{}", stderr(&r));
    assert!(names(&out).is_empty());

    // A deliberate edit with a recomputed digest: the values themselves are checked.
    for bad in [-1e308, -1e-3, 1.7e308, 1e13] {
        let mut f = original.clone();
        for u in &mut f.problems[0].units {
            u.2.vib_pct = bad;
        }
        rewrite(&path, f, true);
        let (r, out) = merge(&dir, "vals-bad");
        assert_eq!(code(&r), 2, "{bad}: {}", stderr(&r));
        assert!(stderr(&r).contains("vib_pct"), "{}", stderr(&r));
        assert!(names(&out).is_empty());
    }

    // A unit that belongs to the other shard, moved here.
    let mut f = original.clone();
    let other = files[0].1.problems[0].units[0];
    f.problems[0].units.push(other);
    rewrite(&path, f, true);
    let (r, _) = merge(&dir, "vals-moved");
    assert_eq!(code(&r), 2, "{}", stderr(&r));
    assert!(
        stderr(&r).contains("another shard") || stderr(&r).contains("given twice"),
        "{}",
        stderr(&r)
    );
}

#[test]
fn merge_applies_the_shard_count_rule_before_allocating() {
    let (dir, files) = shard_pair("huge");
    for n in [1_000_001usize, 1 << 62, 0] {
        for (path, f) in &files {
            let mut f = f.clone();
            f.shard[1] = n;
            rewrite(path, f, true);
        }
        let (r, _) = merge(&dir, "huge-out");
        assert_eq!(code(&r), 2, "N = {n}: {}", stderr(&r));
        assert!(stderr(&r).contains("N ≤ 1000000"), "{}", stderr(&r));
    }
}

/// `small(name)` with `edit` applied to its JSON.
fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&small("m")).unwrap();
    edit(&mut v);
    v.to_string()
}

fn refusal(text: &str) -> psc::internals::error::InputError {
    psc::internals::problem::load_problem(text).expect_err("refused")
}

#[test]
fn a_tau_grid_coarser_than_the_search_range_says_so() {
    // d / v_f = 2 s: the search runs to 1.5 d/v_f = 3 s, a 10 s grid has no point in it.
    let text = edited(|v| {
        v["designs"][0]["tau"] = "min".into();
        v["designs"][0]["tau_grid"] = 10.0.into();
    });
    let p = psc::internals::problem::load_problem(&text).unwrap();
    let r = psc::internals::run::run_problem(&p).unwrap();
    let reason = r.designs[0].reason.clone().unwrap_or_default();
    assert!(reason.contains("coarser than the range"), "{reason}");
    assert!(
        !reason.contains("; ;") && !reason.ends_with(": "),
        "{reason}"
    );
}

#[test]
fn a_pair_of_the_wrong_length_is_called_a_pair() {
    for bad in [vec![0.2], vec![0.0, 0.01, 0.02]] {
        let text = edited(|v| {
            v["robustness"]["monte_carlo"] = serde_json::json!({
                "samples": 10, "seed": 1, "damping_ratio": {"uniform": bad}
            });
        });
        let e = refusal(&text).to_string();
        assert!(e.contains("damping_ratio.uniform"), "{e}");
        assert!(
            e.contains("exactly 2 numbers") && !e.contains("JSON object"),
            "{e}"
        );
    }
}

#[test]
fn a_frontier_narrower_than_its_resolution_is_refused() {
    let frontier = |range: [f64; 2], points: usize| {
        edited(|v| v["frontier"] = serde_json::json!({"tau": {"range": range, "points": points}}))
    };
    let e = refusal(&frontier([1.6, 1.6 + 1e-10], 201)).to_string();
    assert!(
        e.contains("frontier.tau.range") && e.contains("resolution"),
        "{e}"
    );
    // 200 steps of 1.5e-6 s: above the resolution, accepted; 201 distinct τ.
    let ok = psc::internals::problem::load_problem(&frontier([1.6, 1.6003], 201)).unwrap();
    let mut taus = ok.frontier.as_ref().unwrap().tau.taus();
    taus.dedup();
    assert_eq!(taus.len(), 201);
    assert!(psc::internals::problem::load_problem(&frontier([1.6, 1.6 + 1.9e-4], 201)).is_err());
}

#[test]
fn labels_that_break_tables_or_columns_are_refused() {
    for label in [
        "sample",
        "Depth_Factor",
        "damping_ratio",
        "zv (shaper)",
        "a|b",
        "a\nb",
        "tab\there",
    ] {
        let text = edited(|v| v["designs"][0]["label"] = label.into());
        let e = refusal(&text);
        assert!(e.to_string().contains("designs[0].label"), "{label:?}: {e}");
    }
    let text = edited(|v| v["designs"][0]["label"] = "sample size 3 (shaped)".into());
    assert!(psc::internals::problem::load_problem(&text).is_ok());
}

#[test]
fn summary_says_bad_input_once_and_run_takes_threads() {
    let d = tmp("summary-bad");
    std::fs::write(d.join("bad.json"), "{}").unwrap();
    std::fs::write(d.join("p.json"), small("p")).unwrap();
    let out = tmp("summary-bad-out");
    let r = batch(&d, &out);
    assert_eq!(code(&r), 2);
    let s = std::fs::read_to_string(out.join("SUMMARY.md")).unwrap();
    assert_eq!(s.matches("bad input").count(), 1, "{s}");
    let p = d.join("p.json");
    let one = psc(&[
        "run".as_ref(),
        p.as_os_str(),
        "--threads".as_ref(),
        "1".as_ref(),
    ]);
    let many = psc(&[
        "run".as_ref(),
        p.as_os_str(),
        "--threads".as_ref(),
        "3".as_ref(),
    ]);
    assert_eq!(code(&one), 0, "{}", stderr(&one));
    assert_eq!(
        one.stdout, many.stdout,
        "byte-identical for any thread count"
    );
    let r = psc(&[
        "run".as_ref(),
        p.as_os_str(),
        "--threads".as_ref(),
        "0".as_ref(),
    ]);
    assert_eq!(code(&r), 2);
}

/// A tiny tmpfs mounted on a fresh folder (`opts`: e.g. `size=12k`), unmounted on drop; `None`
/// where mounting is not permitted (not root, or a container without CAP_SYS_ADMIN): the
/// cases that need a real full or read-only file system are skipped there.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(tag: &str, opts: &str) -> Option<Tmpfs> {
        let d = tmp(tag);
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
            .arg(&d)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: cannot mount a tmpfs on {}", d.display());
        }
        ok.then_some(Tmpfs(d))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn run_out(file: &Path, out: &Path) -> Output {
    psc(&[
        "run".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

/// A refusal by the file system: exit 2, the message names `path` and the OS error, and
/// never one of psc's temporary files (removed on the way out, so never the user's business).
fn refused_naming(r: &Output, path: &Path, os: &str) {
    let e = stderr(r);
    assert_eq!(code(r), 2, "{e}");
    assert!(e.contains(&path.display().to_string()), "{e}");
    assert!(e.contains(os), "{e}");
    assert!(!e.contains(".psc-tmp"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

/// A full disk, for `psc run --out` and `psc batch`: exit 2 naming the file and "No space left
/// on device", no temporary file left, and no half-written problem: `run` leaves none of its
/// files, a batch only files its manifest lists.
#[test]
fn a_full_disk_is_exit_2_naming_the_path_and_leaves_no_partial_problem() {
    let Some(fs) = Tmpfs::mount("full-disk", "size=12k") else {
        return;
    };
    let inp = input("full-in");
    let out = fs.0.join("run");
    let r = run_out(&inp.join("p.json"), &out);
    refused_naming(&r, &out, "No space left on device");
    assert_eq!(
        names(&out),
        Vec::<String>::new(),
        "all of a problem or none"
    );

    let out = fs.0.join("batch");
    let r = batch(&inp, &out);
    refused_naming(&r, &out, "No space left on device");
    let listed = manifest(&out);
    for n in names(&out) {
        assert!(
            n == "MANIFEST.txt" || listed.contains(&n),
            "{n} in no manifest"
        );
    }
    assert!(
        !names(&out).iter().any(|n| n.starts_with("p")),
        "{:?}",
        names(&out)
    );
    assert_eq!(
        std::fs::read_to_string(inp.join("p.json")).unwrap(),
        small("p")
    );
}

/// A read-only output folder: a read-only file system (a tmpfs remounted `ro`, where mounting
/// is permitted) and a folder without write permission (where the permission bits bind: not
/// for root). Exit 2 naming the folder, nothing written.
#[test]
fn a_read_only_output_folder_is_exit_2_naming_it() {
    let inp = input("ro-in");
    if let Some(fs) = Tmpfs::mount("ro-fs", "size=1m") {
        std::fs::create_dir(fs.0.join("out")).unwrap();
        let remounted = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&fs.0)
            .status()
            .is_ok_and(|s| s.success());
        assert!(remounted, "a tmpfs we mounted can be remounted read-only");
        let out = fs.0.join("out");
        refused_naming(
            &run_out(&inp.join("p.json"), &out),
            &out,
            "Read-only file system",
        );
        refused_naming(&batch(&inp, &out), &out, "Read-only file system");
        let new = fs.0.join("new");
        refused_naming(&batch(&inp, &new), &new, "Read-only file system");
        assert_eq!(names(&out), Vec::<String>::new());
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let out = tmp("ro-perm");
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o555)).unwrap();
        let binding = std::fs::write(out.join("probe"), "x").is_err();
        if binding {
            refused_naming(
                &run_out(&inp.join("p.json"), &out),
                &out,
                "Permission denied",
            );
            refused_naming(&batch(&inp, &out), &out, "Permission denied");
            assert_eq!(names(&out), Vec::<String>::new());
        } else {
            eprintln!("skipped: permission bits do not bind here (root)");
        }
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

/// One design on `modes` tank modes, simulated on as many, with `samples` Monte Carlo samples.
fn monte_carlo_on(modes: usize, samples: usize) -> psc::internals::problem::ValidProblem {
    let text = edited(|v| {
        v["plant"]["modes"] = modes.into();
        v["simulation"] = serde_json::json!({"modes": modes});
        v["robustness"] = serde_json::json!({"monte_carlo":
            {"samples": samples, "seed": 7, "depth": {"normal": 0.1}}});
    });
    psc::internals::problem::load_problem(&text).expect("valid by the file's own rules")
}

/// The robustness block's time is bounded by its simulations weighted by the simulated
/// coordinates (README: (commands + 1) × units × N ≤ 2.4·10⁶): one design (+ TORB's reference
/// on each sample) on n = 20 (N = 21) accepts ⌊2.4·10⁶ / (2 · 21)⌋ = 57 142 samples and refuses
/// one more and the 10⁵ that took ~110 s, naming `samples`; on n = 5 (N = 6) 10⁵ samples,
/// 1.2·10⁶ coordinate simulations, are accepted. Each failed before (only the count, 10⁵, was
/// capped).
#[test]
fn monte_carlo_time_is_capped_by_simulated_coordinates() {
    let cap = 2.4e6_f64;
    let most = (cap / (2.0 * 21.0)).floor() as usize;
    assert_eq!(most, 57_142);
    for samples in [most + 1, 100_000] {
        let Some(psc::internals::error::Error::Input(e)) =
            psc::internals::run::prepare(&monte_carlo_on(20, samples)).err()
        else {
            panic!("not refused as bad input")
        };
        assert_eq!(e.path, "robustness.monte_carlo.samples", "{e}");
        assert_eq!(e.value, samples.to_string());
        assert!(e.allowed.contains("21 simulated coordinates"), "{e}");
    }
    assert!(psc::internals::run::prepare(&monte_carlo_on(20, most)).is_ok());
    assert!(psc::internals::run::prepare(&monte_carlo_on(5, 100_000)).is_ok());
}

/// `width_target`'s band simulations count in the design work (README: each candidate of the
/// τ search adds points × simulated coordinates × 6 solve units to its solve): on n = 20
/// (N = 21) with the default 61-point band, a 1e-4 s grid gives
/// about (2 − 1/3)/1e-4 ≈ 16 700 candidates × (21 + 61 · 21 · 6) ≈ 1.28·10⁸ units > 1.5·10⁷,
/// refused naming the grid; the same search without `width_target` (3.5·10⁵ units) and with
/// it on the default 0.01 s grid (1.3·10⁶) are accepted. The band was in no cap before.
#[test]
fn width_target_band_simulations_count_in_the_design_work() {
    let on = |grid: f64, target: bool| {
        let text = edited(|v| {
            v["plant"]["modes"] = 20.into();
            v["simulation"] = serde_json::json!({"modes": 20});
            v["robustness"] = serde_json::Value::Null;
            v["designs"][0]["tau"] = "min".into();
            v["designs"][0]["tau_grid"] = grid.into();
            if target {
                v["designs"][0]["width_target"] = 0.2.into();
            }
        });
        let text = text.replace(",\"robustness\":null", "");
        psc::internals::run::prepare(&psc::internals::problem::load_problem(&text).expect("valid"))
    };
    let candidates = ((2.0 - 1.0 / 3.0) / 1e-4_f64).floor() + 1.0;
    assert!(candidates * (21.0 + 61.0 * 21.0 * 6.0) > 1.5e7);
    let Some(psc::internals::error::Error::Input(e)) = on(1e-4, true).err() else {
        panic!("not refused as bad input")
    };
    assert_eq!(e.path, "designs[0].tau_grid", "{e}");
    assert!(e.allowed.contains("width_target's band"), "{e}");
    assert!(on(1e-4, false).is_ok());
    assert!(on(0.01, true).is_ok());
}
