//! The file system, in one place: capped reads of input files, durable atomic writes, and the
//! manifest of an output folder.
//!
//! - Reads refuse anything that is not a regular file (`/dev/zero`, a pipe) and anything larger
//!   than its cap, before reading it whole.
//! - Writes go to a temporary file in the same folder, which is flushed to disk (`fsync`),
//!   renamed into place, and the folder itself is synced, so a power cut leaves either the old
//!   or the new file, never an empty one; the temporary file is removed on every error.
//! - `MANIFEST.txt` lists the files a batch wrote into its folder. A later batch into the same
//!   folder removes the files the old manifest lists and the new run does not write (never any
//!   other file), so no stale result survives beside a new SUMMARY.md.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Name of the manifest of an output folder.
pub const MANIFEST: &str = "MANIFEST.txt";

/// Reads a regular file of at most `cap` bytes as UTF-8 text.
pub(crate) fn read_capped(path: &Path, cap: u64) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot be read: {e}"))?;
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    if meta.len() > cap {
        return Err(format!(
            "is {} bytes, more than the {cap} allowed",
            meta.len()
        ));
    }
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|f| f.take(cap + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot be read: {e}"))?;
    if bytes.len() as u64 > cap {
        return Err(format!("is more than the {cap} bytes allowed"));
    }
    String::from_utf8(bytes).map_err(|e| format!("is not UTF-8 text: {e}"))
}

/// The files of a folder whose name `keep` accepts, sorted (not recursive).
pub fn list_folder(dir: &Path, keep: impl Fn(&Path) -> bool) -> Result<Vec<PathBuf>, String> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: cannot list folder: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|f| f.is_file() && keep(f))
        .collect();
    found.sort();
    Ok(found)
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    // Folders can be opened for reading and synced on Unix; elsewhere this is a no-op.
    match File::open(dir) {
        Ok(d) => d.sync_all().or(Ok(())),
        Err(_) => Ok(()),
    }
}

/// Writes `text` to `path` atomically and durably.
///
/// ```
/// let dir = std::env::temp_dir().join(format!("psc-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// psc::files::write_atomic(&dir.join("a.txt"), "one").unwrap();
/// psc::files::write_atomic(&dir.join("a.txt"), "two").unwrap(); // replaces it whole
/// assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "two");
/// let listed = psc::files::list_folder(&dir, |_| true).unwrap();
/// assert_eq!(listed, vec![dir.join("a.txt")], "no temporary file left behind");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create folder: {e}", dir.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let written = File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(text.as_bytes())?;
            f.sync_all()
        })
        .map_err(|e| format!("{}: cannot write: {e}", tmp.display()))
        .and_then(|_| {
            std::fs::rename(&tmp, path)
                .map_err(|e| format!("{}: cannot rename into place: {e}", path.display()))
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    sync_dir(dir).map_err(|e| format!("{}: cannot sync folder: {e}", dir.display()))
}

/// The files an earlier manifest in `dir` lists (empty if there is none).
fn manifest_entries(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join(MANIFEST))
        .map(|t| {
            t.lines()
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// A plain file name (no folder part, not `.`/`..`): what a manifest may name.
fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains('/')
        && !name.contains('\\')
        && Path::new(name).file_name().is_some_and(|n| n == name)
}

/// Removes the files the old manifest of `dir` lists that are not in `written`, then writes
/// the new manifest (sorted). Returns the removed files.
pub(crate) fn replace_manifest(dir: &Path, written: &[String]) -> Result<Vec<PathBuf>, String> {
    let mut removed = Vec::new();
    for old in manifest_entries(dir) {
        if plain_name(&old) && !written.contains(&old) && old != MANIFEST {
            let p = dir.join(&old);
            if p.is_file() {
                std::fs::remove_file(&p)
                    .map_err(|e| format!("{}: cannot remove stale file: {e}", p.display()))?;
                removed.push(p);
            }
        }
    }
    let mut names = written.to_vec();
    names.sort();
    names.dedup();
    let mut text = String::from("# files written by the last psc batch into this folder\n");
    for n in names {
        text.push_str(&n);
        text.push('\n');
    }
    write_atomic(&dir.join(MANIFEST), &text)?;
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("psc-files-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn capped_reads_refuse_devices_and_large_files() {
        assert_eq!(
            read_capped(Path::new("/dev/zero"), 10).unwrap_err(),
            "is not a regular file"
        );
        let d = tmp("cap");
        let f = d.join("a.json");
        std::fs::write(&f, "0123456789A").unwrap();
        assert!(read_capped(&f, 10).unwrap_err().contains("11 bytes"));
        assert_eq!(read_capped(&f, 11).unwrap(), "0123456789A");
    }

    #[test]
    fn atomic_writes_leave_no_temporary_file() {
        let d = tmp("atomic");
        write_atomic(&d.join("x.txt"), "one").unwrap();
        write_atomic(&d.join("x.txt"), "two").unwrap();
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("x.txt")]);
        assert_eq!(std::fs::read_to_string(d.join("x.txt")).unwrap(), "two");
        // A folder where the file should go: the rename fails, the temporary file is removed.
        std::fs::create_dir_all(d.join("y.txt")).unwrap();
        assert!(write_atomic(&d.join("y.txt"), "z").is_err());
        assert!(
            !std::fs::read_dir(&d)
                .unwrap()
                .any(|e| { e.unwrap().file_name().to_string_lossy().contains(".tmp-") })
        );
    }

    #[test]
    fn manifest_removes_only_its_own_stale_files() {
        let d = tmp("manifest");
        for f in ["a.json", "b.json", "mine.txt"] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        replace_manifest(&d, &["a.json".into(), "b.json".into()]).unwrap();
        let removed = replace_manifest(&d, &["a.json".into()]).unwrap();
        assert_eq!(removed, vec![d.join("b.json")]);
        assert!(d.join("a.json").exists() && d.join("mine.txt").exists());
        // A manifest that names a path outside the folder removes nothing.
        std::fs::write(d.join(MANIFEST), "../mine.txt\n/etc/passwd\n").unwrap();
        assert!(replace_manifest(&d, &[]).unwrap().is_empty());
    }
}
