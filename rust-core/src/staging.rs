//! All-or-nothing file output (named for the staging folder it builds): every file is written under a temporary name in its final folder
//! and renamed into place when complete, so a failure never leaves a half-written file; a set of
//! outputs is staged in a hidden folder and moved in only when every file succeeded, replaced
//! outputs are kept aside until the whole set is in place and restored if a move fails.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Writes `path` through `write`, atomically (temporary file in the same folder, then rename).
pub fn write_file(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
    let temporary = temporary_sibling(path);
    let result = (|| {
        let mut out = BufWriter::with_capacity(1 << 20, File::create(&temporary)?);
        write(&mut out)?;
        out.into_inner()
            .map_err(io::IntoInnerError::into_error)?
            .sync_all()?;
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

/// Process id plus a process-wide counter: unique among concurrent writers of this process and
/// of others, and never reused within a process's life.
fn unique_suffix() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    format!(
        "{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// A set of output files staged in a hidden folder inside the destination and moved into the
/// destination together by [`Staging::commit`]. Dropped without commit, it removes what it wrote
/// (and the destination folder, if it created it and it is empty).
#[derive(Debug)]
pub struct Staging {
    destination: PathBuf,
    folder: PathBuf,
    created_destination: bool,
    committed: bool,
}

impl Staging {
    /// Prepares to write `names` into `destination`. Unless `replace`, fails before anything is
    /// written if one of them exists already.
    pub fn new(destination: &Path, names: &[&str], replace: bool) -> Result<Staging> {
        if !replace {
            if let Some(existing) = names
                .iter()
                .map(|n| destination.join(n))
                .find(|p| p.exists())
            {
                return Err(Error::OutputExists { path: existing });
            }
        }
        let created_destination = !destination.exists();
        fs::create_dir_all(destination).map_err(|e| Error::io(destination, e))?;
        let folder = destination.join(format!(".staging-{}", unique_suffix()));
        fs::create_dir(&folder).map_err(|e| Error::io(&folder, e))?;
        Ok(Staging {
            destination: destination.to_owned(),
            folder,
            created_destination,
            committed: false,
        })
    }

    /// Where to write output `name` before commit.
    pub fn path(&self, name: &str) -> PathBuf {
        self.folder.join(name)
    }

    /// Moves every staged entry (file or folder) into the destination. An entry it replaces is
    /// first moved aside; if any move fails, every entry moved so far is taken back and the
    /// replaced ones are restored, so the destination holds either all new or all old outputs.
    pub fn commit(mut self) -> Result<()> {
        let replaced = self.folder.join(REPLACED);
        fs::create_dir(&replaced).map_err(|e| Error::io(&replaced, e))?;
        let mut names = Vec::new();
        for entry in fs::read_dir(&self.folder).map_err(|e| Error::io(&self.folder, e))? {
            let name = entry.map_err(|e| Error::io(&self.folder, e))?.file_name();
            if name != REPLACED {
                names.push(name);
            }
        }
        let mut moved: Vec<(std::ffi::OsString, bool)> = Vec::new();
        for name in names {
            let target = self.destination.join(&name);
            let existed = fs::symlink_metadata(&target).is_ok();
            let result = (|| {
                if existed {
                    fs::rename(&target, replaced.join(&name))?;
                }
                fs::rename(self.folder.join(&name), &target).inspect_err(|_| {
                    if existed {
                        let _ = fs::rename(replaced.join(&name), &target);
                    }
                })
            })();
            if let Err(e) = result {
                self.roll_back(&moved, &replaced);
                return Err(Error::io(target, e));
            }
            moved.push((name, existed));
        }
        self.committed = true;
        let _ = fs::remove_dir_all(&self.folder);
        Ok(())
    }

    /// Undoes the moves of a failed commit (best effort: the failure is already being reported).
    fn roll_back(&self, moved: &[(std::ffi::OsString, bool)], replaced: &Path) {
        for (name, existed) in moved.iter().rev() {
            let target = self.destination.join(name);
            let _ = fs::rename(&target, self.folder.join(name));
            if *existed {
                let _ = fs::rename(replaced.join(name), &target);
            }
        }
    }
}

/// Sub-folder of the staging folder holding the outputs a commit replaces.
const REPLACED: &str = ".replaced";

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.folder);
            if self.created_destination {
                let _ = fs::remove_dir(&self.destination);
            }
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
    fn commit_replaces_files_and_folders_and_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(out.join("truth")).unwrap();
        fs::write(out.join("truth/old.tiff"), "old").unwrap();
        fs::write(out.join("a.txt"), "old a").unwrap();
        fs::write(out.join("keep.txt"), "not ours").unwrap();

        let names = ["a.txt", "truth"];
        assert!(matches!(
            Staging::new(&out, &names, false),
            Err(Error::OutputExists { .. })
        ));
        let staging = Staging::new(&out, &names, true).unwrap();
        write_bytes(&staging.path("a.txt"), b"new a").unwrap();
        fs::create_dir(staging.path("truth")).unwrap();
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
    fn roll_back_restores_the_replaced_outputs() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fs::create_dir_all(&out).unwrap();
        fs::write(out.join("a.txt"), "old a").unwrap();
        let staging = Staging::new(&out, &["a.txt", "b.txt"], true).unwrap();
        write_bytes(&staging.path("a.txt"), b"new a").unwrap();
        write_bytes(&staging.path("b.txt"), b"new b").unwrap();
        // The state of a commit that moved a.txt (replacing the old one) and b.txt, then failed.
        let replaced = staging.folder.join(REPLACED);
        fs::create_dir(&replaced).unwrap();
        fs::rename(out.join("a.txt"), replaced.join("a.txt")).unwrap();
        fs::rename(staging.path("a.txt"), out.join("a.txt")).unwrap();
        fs::rename(staging.path("b.txt"), out.join("b.txt")).unwrap();
        staging.roll_back(
            &[("a.txt".into(), true), ("b.txt".into(), false)],
            &replaced,
        );

        assert_eq!(read(&out.join("a.txt")), "old a");
        assert!(!out.join("b.txt").exists());
        drop(staging);
        assert!(hidden_entries(&out).is_empty());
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
