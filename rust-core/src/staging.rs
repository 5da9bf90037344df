//! All-or-nothing output (named for the staging folder it builds).
//!
//! Every file is written under a temporary name in its final folder and renamed into place when
//! complete, so no reader sees a half-written file. A set of outputs ([`Staging`]) goes further:
//! - **One writer per folder.** The destination is claimed before any work by an advisory lock on
//!   `.microtexture.lock` in it (`flock`/`LockFileEx`), held until the set is committed or
//!   abandoned; a second run into the same folder fails at once ([`Error::Busy`]).
//! - **Staged.** Outputs are written into a hidden folder `.staging-<pid>-<random>` inside the
//!   destination; dropped without commit (an error, a cancellation, or a signal through
//!   [`abandon_active`]) it is removed. Staging folders left by killed runs are removed by the
//!   next run that claims the folder.
//! - **On disk before the journal.** Every staged file is flushed to disk (`fsync`) on a thread
//!   of its own as soon as it is written, so the workers that write outputs never wait for the
//!   disk; the commit waits for those flushes before it writes its journal.
//! - **Crash-consistent commit.** Before moving anything, the commit writes a journal
//!   (`.microtexture-journal`: the staging folder and the names it holds). It then moves each old
//!   output aside and the new one in, and removes the journal last. A run killed at any instant
//!   leaves either no journal (the old set intact, or the new one complete) or a journal with the
//!   complete new set still staged; [`recover`] — run by the next claim of the folder and before
//!   a library read of it — rolls such a commit forward. So a reader finds the complete old set or
//!   the complete new one, never a mix.
//! - **Replacing only what is ours.** Existing outputs are replaced only when asked for, and then
//!   only a regular file by a file and a folder of regular files by a folder: a user's directory
//!   named like an output file is refused, never removed.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::thread::JoinHandle;

use crate::error::{Error, Result};

/// Writes `path` through `write`, atomically (temporary file in the same folder, flushed to
/// disk, then renamed). Inside an uncommitted [`Staging`] folder the flush to disk runs on a
/// thread of its own, which the commit waits for before its journal: the caller (a worker of
/// the write stage's pool) goes on computing instead of waiting for the disk.
pub fn write_file(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
    write_atomically(path, write, Flush::InBackgroundWhenStaged)
}

/// When [`write_atomically`] flushes a file to disk.
enum Flush {
    /// Before the rename, on the writing thread.
    Now,
    /// On a thread of its own inside an uncommitted staging folder, else now.
    InBackgroundWhenStaged,
}

fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    flush: Flush,
) -> Result<()> {
    let temporary = temporary_sibling(path);
    let result = (|| {
        let mut out = BufWriter::with_capacity(1 << 20, File::create(&temporary)?);
        write(&mut out)?;
        let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
        let unsynced = match flush {
            Flush::Now => Some(file),
            Flush::InBackgroundWhenStaged => sync_in_background(path, file),
        };
        if let Some(file) = unsynced {
            file.sync_all()?;
        }
        fs::rename(&temporary, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&temporary);
        Error::io(path, e)
    })
}

/// Writes bytes to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_file(path, |out| out.write_all(bytes))
}

/// Writes `value` as pretty-printed JSON (with a final newline) to `path` atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value).expect("JSON value") + "\n";
    write_bytes(path, text.as_bytes())
}

/// Refuses to go on when `path` exists and replacing it was not asked for: the check a single
/// output file (a calibration, a profile) gets before any work.
pub fn refuse_existing(path: &Path, replace: bool) -> Result<()> {
    if path.exists() && !replace {
        return Err(Error::OutputExists {
            path: path.to_owned(),
        });
    }
    Ok(())
}

fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", unique_suffix()))
}

/// Process id, a process-wide counter and 64 random bits (the standard library's per-process
/// random hash keys, mixed with the clock): unique among concurrent writers, and not predictable
/// or reusable after the process id is, so a leftover never blocks a later run.
fn unique_suffix() -> String {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let count = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
    hasher.write_u64(count);
    hasher.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |t| t.as_nanos()),
    );
    format!("{}-{count}-{:016x}", std::process::id(), hasher.finish())
}

/// The lock file claiming a destination folder for one run.
pub const LOCK_FILE: &str = ".microtexture.lock";
/// The journal of a commit in progress.
pub const JOURNAL_FILE: &str = ".microtexture-journal";
/// Prefix of staging folders.
const STAGING_PREFIX: &str = ".staging-";
/// Sub-folder of the staging folder holding the outputs a commit replaces.
const REPLACED: &str = ".replaced";
/// Marks a journal entry the commit removes rather than moves in.
const RETIRED_MARK: char = '-';

/// Staging folders of this process not yet committed or dropped, for [`abandon_active`]; held
/// while a commit moves files, so a signal handler never removes a folder mid-commit.
static ACTIVE: Mutex<Vec<Claimed>> = Mutex::new(Vec::new());

/// What an uncommitted [`Staging`] has put into its destination.
#[derive(Debug)]
struct Claimed {
    folder: PathBuf,
    destination: PathBuf,
    created_destination: bool,
    /// Files written into the folder whose flush to disk runs on its own thread.
    syncing: Vec<(PathBuf, JoinHandle<io::Result<()>>)>,
}

/// Hands `file`, just written to `path`, to a thread that flushes it to disk, when `path` is
/// inside an uncommitted staging folder (whose commit waits for it); gives it back otherwise.
/// A thread the system refuses also gives the file back (flushed by the caller then).
fn sync_in_background(path: &Path, file: File) -> Option<File> {
    let mut active = active();
    // The innermost folder holding `path`, should one staging destination lie in another.
    let Some(claimed) = active
        .iter_mut()
        .filter(|c| path.starts_with(&c.folder))
        .max_by_key(|c| c.folder.components().count())
    else {
        return Some(file);
    };
    let Ok(kept) = file.try_clone() else {
        return Some(file);
    };
    match std::thread::Builder::new().spawn(move || file.sync_all()) {
        Ok(handle) => {
            claimed.syncing.push((path.to_owned(), handle));
            None
        }
        Err(_) => Some(kept),
    }
}

/// Waits for the flushes [`sync_in_background`] started in `folder`; the first failure names
/// its file.
fn finish_syncing(folder: &Path) -> Result<()> {
    let syncing = active()
        .iter_mut()
        .find(|c| c.folder == folder)
        .map(|c| std::mem::take(&mut c.syncing))
        .unwrap_or_default();
    let mut outcome = Ok(());
    for (path, handle) in syncing {
        let synced = handle
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("the thread flushing it to disk panicked")));
        if let (Ok(()), Err(e)) = (&outcome, synced) {
            outcome = Err(Error::io(&path, e));
        }
    }
    outcome
}

impl Claimed {
    /// Waits for the folder's flushes, whatever their outcome: a file still open on another
    /// thread cannot be removed at once everywhere (Windows marks it delete-pending).
    fn wait_for_flushes(&mut self) {
        for (_, handle) in self.syncing.drain(..) {
            let _ = handle.join();
        }
    }

    /// Removes the staging folder, the lock file and the destination if the run created it,
    /// once the folder's flushes are done.
    fn remove(&mut self) {
        self.wait_for_flushes();
        let _ = fs::remove_dir_all(&self.folder);
        let _ = fs::remove_file(self.destination.join(LOCK_FILE));
        if self.created_destination {
            let _ = fs::remove_dir(&self.destination);
        }
    }
}

fn active() -> std::sync::MutexGuard<'static, Vec<Claimed>> {
    ACTIVE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes what every uncommitted [`Staging`] of this process has written (its staging folder,
/// its lock file, the destination it created), waiting for a commit in progress to finish: what
/// a SIGINT/SIGTERM handler calls before exiting, so an interrupted run leaves nothing behind.
/// The process must exit right after.
pub fn abandon_active() {
    for mut claimed in active().drain(..) {
        claimed.remove();
    }
}

/// A set of output files staged in a hidden folder inside the destination and moved into the
/// destination together by [`Staging::commit`] (see the module doc). Dropped without commit, it
/// removes what it wrote (and the destination folder, if it created it and it is empty).
#[derive(Debug)]
pub struct Staging {
    destination: PathBuf,
    folder: PathBuf,
    created_destination: bool,
    committed: bool,
    /// The claim on the destination; released when dropped.
    lock: Option<File>,
    /// Earlier outputs the commit removes (a previous set's files the new one lacks).
    retired: Vec<String>,
}

/// Whether an output named `name` is a folder (declared with a trailing `/`).
fn is_folder_output(name: &str) -> bool {
    name.ends_with('/')
}

impl Staging {
    /// Claims `destination` and prepares to write `names` into it (a name ending in `/` is a
    /// folder of files). Before anything is written it fails if another run holds the folder,
    /// and, unless `replace`, if one of the outputs exists; with `replace`, if an existing entry
    /// is not one this set may replace (a directory where a file goes, or a folder holding more
    /// than regular files).
    pub fn new(destination: &Path, names: &[&str], replace: bool) -> Result<Staging> {
        let created_destination = !destination.exists();
        fs::create_dir_all(destination).map_err(|e| Error::io(destination, e))?;
        let mut staging = Staging {
            destination: destination.to_owned(),
            folder: PathBuf::new(),
            created_destination,
            committed: false,
            lock: None,
            retired: Vec::new(),
        };
        staging.lock = Some(claim(destination)?);
        roll_forward(destination)?;
        remove_stale_staging(destination);
        for name in names {
            let target = destination.join(name.trim_end_matches('/'));
            let Ok(existing) = fs::symlink_metadata(&target) else {
                continue;
            };
            if !replace {
                return Err(Error::OutputExists { path: target });
            }
            replaceable(&target, &existing, is_folder_output(name))?;
        }
        let folder = destination.join(format!("{STAGING_PREFIX}{}", unique_suffix()));
        fs::create_dir(&folder).map_err(|e| Error::io(&folder, e))?;
        active().push(Claimed {
            folder: folder.clone(),
            destination: destination.to_owned(),
            created_destination,
            syncing: Vec::new(),
        });
        staging.folder = folder;
        Ok(staging)
    }

    /// Where to write output `name` before commit.
    pub fn path(&self, name: &str) -> PathBuf {
        self.folder.join(name.trim_end_matches('/'))
    }

    /// Makes the commit also remove the regular files `names` of the destination (outputs of an
    /// earlier run that the new set does not have), in the same crash-consistent step.
    pub fn retire(&mut self, names: impl IntoIterator<Item = String>) {
        self.retired.extend(names);
    }

    /// Refuses outputs that would replace one of `inputs` or a folder holding one (e.g. a
    /// capture's images when the output folder is the capture folder, a library file named as
    /// a CSV export). Paths are compared once links are resolved; an input that does not exist
    /// (a library's `-wal` between writes) is compared by its folder's resolved path and its
    /// name.
    pub fn refuse_inputs(
        &self,
        names: &[&str],
        inputs: impl IntoIterator<Item = impl AsRef<Path>>,
    ) -> Result<()> {
        let inputs: Vec<PathBuf> = inputs
            .into_iter()
            .filter_map(|p| resolved(p.as_ref()))
            .collect();
        for name in names {
            let target = self.destination.join(name.trim_end_matches('/'));
            let Some(resolved_target) = resolved(&target) else {
                continue;
            };
            if inputs
                .iter()
                .any(|input| *input == resolved_target || input.starts_with(&resolved_target))
            {
                return Err(Error::Output {
                    path: target,
                    message: "is an input of this run; write the outputs elsewhere".into(),
                });
            }
        }
        Ok(())
    }

    /// Moves every staged entry into the destination, crash-consistently (see the module doc):
    /// journal, then per entry the old one aside and the new one in, then the journal removed.
    pub fn commit(mut self) -> Result<()> {
        // Every staged file is on disk before the journal says the set is complete.
        finish_syncing(&self.folder)?;
        let mut names = Vec::new();
        for entry in fs::read_dir(&self.folder).map_err(|e| Error::io(&self.folder, e))? {
            let name = entry.map_err(|e| Error::io(&self.folder, e))?.file_name();
            names.push(name.to_string_lossy().into_owned());
        }
        let folder_name = self
            .folder
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let retired = self
            .retired
            .iter()
            .filter(|name| !names.contains(name))
            .filter(|name| {
                fs::symlink_metadata(self.destination.join(name)).is_ok_and(|m| m.is_file())
            })
            .map(|name| format!("{RETIRED_MARK}{name}"));
        let journal = std::iter::once(folder_name)
            .chain(names.iter().cloned())
            .chain(retired)
            .collect::<Vec<_>>()
            .join("\n");
        let names: Vec<String> = journal.lines().skip(1).map(str::to_owned).collect();
        let mut active = active();
        // Flushed here: the staging registry is locked, and the journal must be on disk first.
        write_atomically(
            &self.destination.join(JOURNAL_FILE),
            |out| out.write_all(journal.as_bytes()),
            Flush::Now,
        )?;
        complete_commit(&self.destination, &self.folder, &names)?;
        active.retain(|c| c.folder != self.folder);
        self.committed = true;
        Ok(())
    }
}

/// `path` with its links resolved: the canonical path if it exists, else its folder's canonical
/// path joined with its name; `None` when neither resolves.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(canonical) = fs::canonicalize(path) {
        return Some(canonical);
    }
    let name = path.file_name()?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(fs::canonicalize(folder).ok()?.join(name))
}

/// One output file claimed before any work ([`Staging`] of its folder, holding that one name):
/// no other run writes into the folder meanwhile, an existing file is replaced only when asked,
/// and never a file of the run's inputs. Written at [`FileClaim::path`], it replaces the
/// destination at [`FileClaim::commit`]; dropped, it leaves nothing.
#[derive(Debug)]
pub struct FileClaim {
    staging: Staging,
    name: String,
}

impl FileClaim {
    /// Claims `path`'s folder for `path` (see [`Staging::new`]), refusing it when it resolves
    /// to one of `inputs` ([`Staging::refuse_inputs`]).
    pub fn new(
        path: &Path,
        replace: bool,
        inputs: impl IntoIterator<Item = impl AsRef<Path>>,
    ) -> Result<FileClaim> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| n != "." && n != "..")
            .ok_or_else(|| Error::Output {
                path: path.to_owned(),
                message: "names no file".into(),
            })?;
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        let staging = Staging::new(&folder, &[&name], replace)?;
        staging.refuse_inputs(&[&name], inputs)?;
        Ok(FileClaim { staging, name })
    }

    /// Where to write the file before [`FileClaim::commit`].
    pub fn path(&self) -> PathBuf {
        self.staging.path(&self.name)
    }

    /// Moves the written file into place.
    pub fn commit(self) -> Result<()> {
        self.staging.commit()
    }
}

/// Takes the advisory lock on `destination`'s lock file, or reports who holds it.
fn claim(destination: &Path) -> Result<File> {
    let path = destination.join(LOCK_FILE);
    let file = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match file.try_lock() {
        // The lock file is removed when a run ends: a claim on a file unlinked meanwhile is no
        // claim, so try again on the new one.
        Ok(()) if !same_file(&file, &path) => claim(destination),
        Ok(()) => Ok(file),
        Err(fs::TryLockError::WouldBlock) => Err(Error::Busy {
            path: destination.to_owned(),
        }),
        Err(fs::TryLockError::Error(e)) => Err(Error::io(&path, e)),
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

/// Windows does not let a locked file be removed, so the file at `path` is the locked one.
#[cfg(not(unix))]
fn same_file(_: &File, _: &Path) -> bool {
    true
}

/// Completes a commit interrupted by a crash in `dir`, if there is one and no run holds the
/// folder; a library read of a folder calls this first. Returns whether it rolled one forward.
pub fn recover(dir: &Path) -> Result<bool> {
    if !dir.join(JOURNAL_FILE).exists() {
        return Ok(false);
    }
    match claim(dir) {
        Ok(_lock) => roll_forward(dir),
        // A live run is committing; its own commit completes the set.
        Err(Error::Busy { .. }) => Ok(false),
        Err(e) => Err(e),
    }
}

/// With the folder claimed: finishes the journaled commit, if any.
fn roll_forward(dir: &Path) -> Result<bool> {
    let journal_path = dir.join(JOURNAL_FILE);
    let journal = match fs::read_to_string(&journal_path) {
        Ok(text) => text,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(Error::io(&journal_path, e)),
    };
    let mut lines = journal.lines();
    let folder = lines.next().unwrap_or_default();
    let names: Vec<String> = lines.map(str::to_owned).collect();
    let valid = folder.starts_with(STAGING_PREFIX)
        && !folder.contains(['/', '\\'])
        && names.iter().all(|n| {
            let n = n.strip_prefix(RETIRED_MARK).unwrap_or(n);
            !n.is_empty() && !n.contains(['/', '\\']) && n != ".." && n != "."
        });
    if !valid {
        return Err(Error::Output {
            path: journal_path,
            message: "is not a journal this program wrote; remove it by hand".into(),
        });
    }
    complete_commit(dir, &dir.join(folder), &names)?;
    Ok(true)
}

/// The moves of a commit, idempotent: an entry still staged replaces whatever stands at its
/// place; then the journal and the staging folder go.
fn complete_commit(destination: &Path, folder: &Path, names: &[String]) -> Result<()> {
    let replaced = folder.join(REPLACED);
    for name in names.iter().filter(|n| n.as_str() != REPLACED) {
        if let Some(retired) = name.strip_prefix(RETIRED_MARK) {
            let target = destination.join(retired);
            if fs::symlink_metadata(&target).is_ok() {
                fs::create_dir_all(&replaced).map_err(|e| Error::io(&replaced, e))?;
                fs::rename(&target, replaced.join(retired)).map_err(|e| Error::io(&target, e))?;
            }
            continue;
        }
        let staged = folder.join(name);
        if fs::symlink_metadata(&staged).is_err() {
            continue; // moved in before the interruption
        }
        let target = destination.join(name);
        if fs::symlink_metadata(&target).is_ok() {
            fs::create_dir_all(&replaced).map_err(|e| Error::io(&replaced, e))?;
            let aside = replaced.join(name);
            if fs::symlink_metadata(&aside).is_ok() {
                remove_entry(&aside).map_err(|e| Error::io(&aside, e))?;
            }
            fs::rename(&target, &aside).map_err(|e| Error::io(&target, e))?;
        }
        fs::rename(&staged, &target).map_err(|e| Error::io(&target, e))?;
    }
    let journal = destination.join(JOURNAL_FILE);
    match fs::remove_file(&journal) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(Error::io(&journal, e)),
        _ => {}
    }
    let _ = fs::remove_dir_all(folder);
    Ok(())
}

fn remove_entry(path: &Path) -> io::Result<()> {
    if fs::symlink_metadata(path)?.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    }
}

/// With the folder claimed, any staging folder in it belongs to a run that died.
fn remove_stale_staging(destination: &Path) {
    let Ok(entries) = fs::read_dir(destination) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if name.to_string_lossy().starts_with(STAGING_PREFIX) {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

/// Whether the existing `target` may be replaced by an output of the declared kind.
fn replaceable(target: &Path, existing: &fs::Metadata, folder: bool) -> Result<()> {
    let refuse = |message: &str| {
        Err(Error::Output {
            path: target.to_owned(),
            message: message.into(),
        })
    };
    if folder {
        if !existing.is_dir() {
            return refuse("is not a folder, but this output is one; move it away");
        }
        let entries = fs::read_dir(target).map_err(|e| Error::io(target, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(target, e))?;
            if !entry
                .file_type()
                .map_err(|e| Error::io(target, e))?
                .is_file()
            {
                return refuse(
                    "holds more than files; it is not this program's output, so it is not replaced",
                );
            }
        }
        Ok(())
    } else if existing.is_file() {
        Ok(())
    } else {
        refuse("is not a regular file (a folder or a link), so it is not replaced; move it away")
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed && !self.folder.as_os_str().is_empty() {
            let mut active = active();
            let claimed = active.iter().position(|c| c.folder == self.folder);
            let claimed = claimed.map(|at| active.remove(at));
            drop(active);
            if let Some(mut claimed) = claimed {
                claimed.wait_for_flushes();
            }
            let _ = fs::remove_dir_all(&self.folder);
        }
        // Removed while still held, so no other run can hold a claim on it (see `claim`).
        if let Some(lock) = self.lock.take() {
            let _ = fs::remove_file(self.destination.join(LOCK_FILE));
            drop(lock);
        }
        if !self.committed && self.created_destination {
            let _ = fs::remove_dir(&self.destination);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(path: &Path) -> String {
        fs::read_to_string(path).unwrap()
    }

    fn hidden_entries(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect()
    }

    #[test]
    fn staged_files_are_flushed_on_threads_of_their_own_that_the_commit_waits_for() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let staging = Staging::new(&out, &["a.txt", "truth/"], false).unwrap();
        let pending = |folder: &Path| {
            active()
                .iter()
                .find(|c| c.folder == folder)
                .map(|c| c.syncing.len())
        };
        write_bytes(&staging.path("a.txt"), b"one").unwrap();
        fs::create_dir(staging.path("truth/")).unwrap();
        write_bytes(&staging.path("truth/").join("b.txt"), b"two").unwrap();
        // Outside the staging folder the writer flushes the file itself.
        write_bytes(&dir.path().join("elsewhere.txt"), b"three").unwrap();
        let folder = staging.folder.clone();
        assert_eq!(pending(&folder), Some(2));
        staging.commit().unwrap();
        assert_eq!(pending(&folder), None);
        assert_eq!(read(&out.join("a.txt")), "one");
        assert_eq!(read(&out.join("truth/b.txt")), "two");
        assert_eq!(read(&dir.path().join("elsewhere.txt")), "three");

        // Dropped uncommitted, a staging folder waits for its flushes and is removed.
        let dropped = Staging::new(&dir.path().join("dropped"), &["a.txt"], false).unwrap();
        write_bytes(&dropped.path("a.txt"), b"four").unwrap();
        let folder = dropped.folder.clone();
        assert_eq!(pending(&folder), Some(1));
        drop(dropped);
        assert_eq!(pending(&folder), None);
        assert!(!folder.exists() && !dir.path().join("dropped").exists());
    }

    #[test]
    fn commit_replaces_files_and_folders_and_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(out.join("truth")).unwrap();
        fs::write(out.join("truth/old.tiff"), "old").unwrap();
        fs::write(out.join("a.txt"), "old a").unwrap();
        fs::write(out.join("keep.txt"), "not ours").unwrap();

        let names = ["a.txt", "truth/"];
        assert!(matches!(
            Staging::new(&out, &names, false),
            Err(Error::OutputExists { .. })
        ));
        let staging = Staging::new(&out, &names, true).unwrap();
        write_bytes(&staging.path("a.txt"), b"new a").unwrap();
        fs::create_dir(staging.path("truth/")).unwrap();
        write_bytes(&staging.path("truth").join("new.tiff"), b"new").unwrap();
        staging.commit().unwrap();

        assert_eq!(read(&out.join("a.txt")), "new a");
        assert_eq!(read(&out.join("truth/new.tiff")), "new");
        assert!(!out.join("truth/old.tiff").exists());
        assert_eq!(read(&out.join("keep.txt")), "not ours");
        assert!(
            hidden_entries(&out).is_empty(),
            "{:?}",
            hidden_entries(&out)
        );
    }

    #[test]
    fn a_commit_killed_midway_is_completed_by_the_next_reader() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(&out).unwrap();
        fs::write(out.join("a.txt"), "old a").unwrap();
        fs::write(out.join("b.txt"), "old b").unwrap();
        let mut staging = Staging::new(&out, &["a.txt", "b.txt"], true).unwrap();
        write_bytes(&staging.path("a.txt"), b"new a").unwrap();
        write_bytes(&staging.path("b.txt"), b"new b").unwrap();
        // What a kill leaves after the journal and the first move: a new, b old.
        let folder = staging.folder.clone();
        let name = folder.file_name().unwrap().to_string_lossy().into_owned();
        write_bytes(
            &out.join(JOURNAL_FILE),
            format!("{name}\na.txt\nb.txt").as_bytes(),
        )
        .unwrap();
        fs::create_dir(folder.join(REPLACED)).unwrap();
        fs::rename(out.join("a.txt"), folder.join(REPLACED).join("a.txt")).unwrap();
        fs::rename(folder.join("a.txt"), out.join("a.txt")).unwrap();
        // The process died: the kernel released its lock, no drop ran.
        drop(staging.lock.take());
        std::mem::forget(staging);
        assert!(recover(&out).unwrap());
        assert_eq!(
            (read(&out.join("a.txt")), read(&out.join("b.txt"))),
            ("new a".into(), "new b".into())
        );
        assert!(!folder.exists() && !out.join(JOURNAL_FILE).exists());
        assert!(!recover(&out).unwrap(), "nothing left to recover");
    }

    #[test]
    fn a_second_run_into_a_claimed_folder_fails_at_once_and_leftovers_of_dead_runs_go() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(out.join(".staging-1-0-dead")).unwrap();
        let first = Staging::new(&out, &["x"], false).unwrap();
        assert!(
            !out.join(".staging-1-0-dead").exists(),
            "stale staging removed"
        );
        assert!(matches!(
            Staging::new(&out, &["y"], false),
            Err(Error::Busy { .. })
        ));
        drop(first);
        Staging::new(&out, &["y"], false).unwrap();
    }

    #[test]
    fn replacing_never_touches_a_directory_named_like_an_output_file() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(out.join("mesh.obj")).unwrap();
        fs::write(out.join("mesh.obj/precious.txt"), "mine").unwrap();
        let refused = Staging::new(&out, &["mesh.obj"], true);
        assert!(matches!(refused, Err(Error::Output { .. })), "{refused:?}");
        assert_eq!(read(&out.join("mesh.obj/precious.txt")), "mine");
        fs::create_dir_all(out.join("truth/sub")).unwrap();
        assert!(matches!(
            Staging::new(&out, &["truth/"], true),
            Err(Error::Output { .. })
        ));
    }

    #[test]
    fn dropped_staging_removes_its_folder_and_the_destination_it_created() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("new-out");
        let staging = Staging::new(&out, &["x"], false).unwrap();
        write_bytes(&staging.path("x"), b"partial").unwrap();
        drop(staging);
        assert!(!out.exists());
    }
}
