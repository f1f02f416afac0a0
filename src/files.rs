//! The file system, in one place: capped reads of input files, durable atomic writes, and the
//! manifest of an output folder.
//!
//! - Reads refuse anything that is not a regular file (`/dev/zero`, a pipe) and anything larger
//!   than its cap, before reading it whole.
//! - Writes go to a temporary file in the same folder (`O_CREAT | O_EXCL`, an unpredictable
//!   `.psc-tmp-*` name), which is flushed to disk (`fsync`), renamed into place (replacing a
//!   symlink at the destination, never writing through it), and the folder itself is synced,
//!   so a power cut leaves either the old or the new file, never an empty one; the temporary
//!   file is removed on every error.
//! - [`lock_folder`]: every writer of an output folder holds an advisory lock on it (a second
//!   one waits) and, under it, sweeps psc's own stale temporary files.
//! - `MANIFEST.txt` lists the files a batch wrote into its folder. A later batch into the same
//!   folder removes the files the old manifest lists and the new run does not write (never any
//!   other file), so no stale result survives beside a new SUMMARY.md.

use crate::error::Error;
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
pub fn list_folder(dir: &Path, keep: impl Fn(&Path) -> bool) -> Result<Vec<PathBuf>, Error> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, "cannot list folder", &e))?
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

/// The name prefix of psc's temporary files (`.psc-tmp-` and random characters).
pub const TEMP_PREFIX: &str = ".psc-tmp-";

/// Whether `name` is one of psc's own temporary files: today's `.psc-tmp-*`, or the
/// `.NAME.tmp-PID` of psc versions before it.
fn temporary_name(name: &str) -> bool {
    if name.starts_with(TEMP_PREFIX) {
        return true;
    }
    name.starts_with('.')
        && name.rsplit_once(".tmp-").is_some_and(|(head, pid)| {
            head.len() > 1 && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
        })
}

/// Creates `dir` (with its parents), naming the folder and the OS error when it cannot.
fn create_folder(dir: &Path) -> Result<(), Error> {
    if let Ok(meta) = std::fs::metadata(dir)
        && !meta.is_dir()
    {
        return Err(Error::Io {
            path: dir.to_path_buf(),
            message: "is not a folder (the output must be a folder)".into(),
            kind: None,
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", &e))
}

/// Writes `text` to `path` atomically and durably.
///
/// The temporary file is created beside `path` with `O_CREAT | O_EXCL` and an unpredictable
/// name (`tempfile`), so no planted file or symlink is ever written through; the rename then
/// replaces whatever is at `path` — a symlink there is replaced, its target never touched.
///
/// ```
/// let dir = std::env::temp_dir().join(format!("psc-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// psc::internals::files::write_atomic(&dir.join("a.txt"), "one").unwrap();
/// psc::internals::files::write_atomic(&dir.join("a.txt"), "two").unwrap(); // replaces it whole
/// assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "two");
/// let listed = psc::internals::files::list_folder(&dir, |_| true).unwrap();
/// assert_eq!(listed, vec![dir.join("a.txt")], "no temporary file left behind");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, text: &str) -> Result<(), Error> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    create_folder(dir)?;
    // Dropping the temporary file on any error below removes it.
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX);
    #[cfg(unix)]
    {
        // The mode of a plain `File::create` (0666 less the umask), not tempfile's 0600.
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            message: format!("cannot create a file: {}", os_error(&e)),
            kind: Some(e.kind()),
        })?;
    // Through the plain file: `NamedTempFile`'s own writes name the temporary file in their
    // errors, a name the user never sees (it is removed on the way out).
    tmp.as_file_mut()
        .write_all(text.as_bytes())
        .and_then(|_| tmp.as_file().sync_all())
        .map_err(|e| Error::io(path, "cannot write", &e))?;
    tmp.persist(path)
        .map_err(|e| Error::io(path, "cannot rename into place", &e.error))?;
    sync_dir(dir).map_err(|e| Error::io(dir, "cannot sync folder", &e))
}

/// The OS error of a `tempfile` error, without the temporary file's name that `tempfile`
/// appends (`… at path ".psc-tmp-…"`): the message names the folder or file instead.
fn os_error(e: &std::io::Error) -> String {
    let text = e.to_string();
    match text.find(" at path ") {
        Some(i) => text[..i].to_string(),
        None => text,
    }
}

/// An advisory lock on an output folder (`flock` on the folder itself, so no lock file is
/// created), held until dropped. Every psc writer of a folder takes it: a second writer waits.
pub struct FolderLock {
    _handle: File,
}

/// Creates `dir` if needed and locks it for writing. When another psc (another process, or
/// another thread of the Python binding) holds the lock, says so on stderr and waits for it.
/// Under the lock, removes psc's own stale temporary files left in `dir` by a killed run.
pub fn lock_folder(dir: &Path) -> Result<FolderLock, Error> {
    create_folder(dir)?;
    let handle = File::open(dir).map_err(|e| Error::io(dir, "cannot open folder", &e))?;
    match handle.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            eprintln!(
                "psc: {}: another psc is writing into this folder; waiting for it to finish",
                dir.display()
            );
            handle
                .lock()
                .map_err(|e| Error::io(dir, "cannot lock folder", &e))?;
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(Error::io(dir, "cannot lock folder", &e));
        }
    }
    sweep_temporaries(dir)?;
    Ok(FolderLock { _handle: handle })
}

/// Removes psc's own temporary files (or symlinks of that name) from `dir`: only called
/// under the folder's lock, when no psc is writing there.
fn sweep_temporaries(dir: &Path) -> Result<(), Error> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, "cannot list folder", &e))?;
    for e in entries.flatten() {
        let name = e.file_name();
        let is_temp = name.to_str().is_some_and(temporary_name);
        let plain = e.file_type().is_ok_and(|t| t.is_file() || t.is_symlink());
        if is_temp && plain {
            let p = e.path();
            std::fs::remove_file(&p)
                .map_err(|e| Error::io(&p, "cannot remove stale temporary file", &e))?;
        }
    }
    Ok(())
}

/// The files an earlier manifest in `dir` lists (empty if there is none, or if MANIFEST.txt is
/// a symlink: only a manifest psc wrote into the folder names files to remove).
fn manifest_entries(dir: &Path) -> Vec<String> {
    let path = dir.join(MANIFEST);
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink()) {
        return Vec::new();
    }
    std::fs::read_to_string(path)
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

/// The manifest's text: a header line, then the names, sorted and each once.
fn manifest_text(header: &str, names: &[String]) -> String {
    let mut names = names.to_vec();
    names.sort();
    names.dedup();
    let mut text = format!("# {header}\n");
    for n in names {
        text.push_str(&n);
        text.push('\n');
    }
    text
}

/// Before a batch writes anything into `dir`: a manifest listing the old manifest's files and
/// every file the batch may write (`planned`), so that a batch that stops half way (a full
/// disk, a kill) leaves no file that a later batch would not clean up.
pub(crate) fn begin_manifest(dir: &Path, planned: &[String]) -> Result<(), Error> {
    let mut names = manifest_entries(dir);
    names.retain(|n| plain_name(n));
    names.extend(planned.iter().cloned());
    let header =
        "files a psc batch is writing into this folder (it did not finish), and the last batch's";
    write_atomic(&dir.join(MANIFEST), &manifest_text(header, &names))
}

/// The files that writing `outputs` into `out` would replace or remove (the outputs, and the
/// files its old manifest lists) and that are also among `inputs`: refused before anything runs.
pub(crate) fn inputs_in_the_way(
    out: &Path,
    outputs: &[String],
    inputs: &[PathBuf],
) -> Result<(), String> {
    if !out.is_dir() {
        return Ok(()); // nothing inside it exists yet
    }
    let ids: Vec<(FileId, &PathBuf)> = inputs
        .iter()
        .filter_map(|p| file_id(p, true).map(|id| (id, p)))
        .collect();
    let mut names: Vec<String> = manifest_entries(out);
    names.retain(|n| plain_name(n));
    names.extend(outputs.iter().cloned());
    names.push(MANIFEST.into());
    for name in names {
        let target = out.join(&name);
        let Some(id) = file_id(&target, false) else {
            continue;
        };
        if let Some((_, input)) = ids.iter().find(|(i, _)| *i == id) {
            return Err(format!(
                "{}: is an input, and --out {} would replace it with {name}: choose another --out",
                input.display(),
                out.display()
            ));
        }
    }
    Ok(())
}

#[cfg(unix)]
type FileId = (u64, u64);
#[cfg(not(unix))]
type FileId = PathBuf;

/// Which file `p` is (device and inode on Unix); `follow`: of a symlink's target.
fn file_id(p: &Path, follow: bool) -> Option<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = if follow {
            std::fs::metadata(p)
        } else {
            std::fs::symlink_metadata(p)
        };
        m.ok().filter(|m| m.is_file()).map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = follow;
        p.canonicalize().ok()
    }
}

/// Removes the files the old manifest of `dir` lists that are not in `written`, then writes
/// the new manifest (sorted). Returns the removed files.
pub(crate) fn replace_manifest(dir: &Path, written: &[String]) -> Result<Vec<PathBuf>, Error> {
    let mut removed = Vec::new();
    for old in manifest_entries(dir) {
        if plain_name(&old) && !written.contains(&old) && old != MANIFEST {
            let p = dir.join(&old);
            if p.is_file() {
                std::fs::remove_file(&p)
                    .map_err(|e| Error::io(&p, "cannot remove stale file", &e))?;
                removed.push(p);
            }
        }
    }
    let header = "files written by the last psc batch into this folder";
    write_atomic(&dir.join(MANIFEST), &manifest_text(header, written))?;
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
        let e = write_atomic(&d.join("y.txt"), "z").unwrap_err();
        let Error::Io {
            path,
            message,
            kind,
        } = &e
        else {
            panic!("not a file-system error: {e}")
        };
        assert_eq!(path, &d.join("y.txt"));
        assert!(
            message.starts_with("cannot rename into place: ") && kind.is_some(),
            "{e}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("{}: cannot rename", path.display()))
        );
        // A folder under a regular file cannot be created: the error names that folder.
        let under = d.join("x.txt").join("sub");
        let e = lock_folder(&under).err().expect("refused");
        assert!(
            matches!(&e, Error::Io { path, .. } if *path == under),
            "{e}"
        );
        assert!(
            e.to_string().starts_with(&format!("{}: ", under.display())),
            "{e}"
        );
        assert!(!std::fs::read_dir(&d).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(TEMP_PREFIX)
        }));
    }

    #[test]
    fn only_psc_temporary_names_are_swept() {
        for n in [".psc-tmp-a1B2c3", ".SUMMARY.md.tmp-123", ".p.json.tmp-9"] {
            assert!(temporary_name(n), "{n}");
        }
        for n in [
            "p.json",
            ".tmp-1",
            ".notes.tmp-draft",
            "x.tmp-12",
            ".a.tmp-",
            "psc-tmp-1",
        ] {
            assert!(!temporary_name(n), "{n}");
        }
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
        // Nor does a planted symlink in place of the manifest, whatever its target lists.
        #[cfg(unix)]
        {
            let listing = tmp("manifest-planted").join("list.txt");
            std::fs::write(&listing, "a.json\n").unwrap();
            std::fs::remove_file(d.join(MANIFEST)).unwrap();
            std::os::unix::fs::symlink(&listing, d.join(MANIFEST)).unwrap();
            assert!(replace_manifest(&d, &[]).unwrap().is_empty());
            assert!(d.join("a.json").exists());
            assert_eq!(std::fs::read_to_string(&listing).unwrap(), "a.json\n");
        }
    }
}
