//! Output sets, not files: a bake's files are written into a sibling temporary folder
//! and swapped in whole, so a reader of the output folder sees the old set or the new
//! set, never a mix, after a kill, a full disk or a concurrent bake.
//!
//! - The swap is one `renameat2(RENAME_EXCHANGE)` on Linux (the old set then lies at
//!   the temporary name and is removed). Where the platform or file system has no
//!   exchange, it is a journaled pair of renames: the old folder is renamed to
//!   `.NAME.old-PID`, the new one into place, the old one removed; a kill between the
//!   two renames leaves the old set under its journal name, and the next bake puts it
//!   back before anything else.
//! - A lock file beside the folder (`.NAME.iblbake-lock`, never removed: removing a lock
//!   file races) makes a second bake into the same folder wait for the first.
//! - Holding the lock, a bake removes the stale `.NAME.tmp-*` and `.NAME.old-*`
//!   folders that killed bakes left.
//! - Each set carries its record, [`RECORD`]: every file's size and sha256 and the
//!   caller's stamp (the settings and inputs that made it). It is how a folder is known
//!   to be iblbake's (a folder holding anything else is refused, never swapped away),
//!   and how an incremental bake knows the set is up to date and intact.

use crate::{Error, Result};
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::fs::File;
use std::path::{Path, PathBuf};

/// The record file inside every output set.
pub const RECORD: &str = ".iblbake-set.json";

/// One file of a set.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SetFile {
    /// The file name inside the folder.
    pub name: String,
    /// Bytes.
    pub bytes: u64,
    /// sha256, hex.
    pub sha256: String,
}

/// The record of a set.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SetRecord {
    /// What made the set (the caller's; compared whole for incremental bakes).
    pub stamp: serde_json::Value,
    /// Every file but the record, by name.
    pub files: Vec<SetFile>,
}

/// The size and sha256 of a file, read in 1 MiB pieces (no buffer the size of a
/// face-2048 cube, whose fresh pages cost more than the hashing).
fn size_and_sha256(path: &Path) -> std::io::Result<(u64, String)> {
    let mut f = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(path)?);
    let mut hasher = Sha256::new();
    // io::copy retries interrupted reads.
    let len = std::io::copy(&mut f, &mut hasher)?;
    let hex = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok((len, hex))
}

/// The record of the set in `dir`, if it has a readable one.
#[must_use]
pub fn read_record(dir: &Path) -> Option<SetRecord> {
    let bytes = std::fs::read(dir.join(RECORD)).ok()?;
    serde_json::from_slice(&bytes).ok()
}

/// Every file under `dir`, as paths relative to it with `/` between folders (a bake
/// for several engine targets writes one folder per target), sorted.
fn files_in(dir: &Path) -> std::io::Result<Vec<String>> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<String>) -> std::io::Result<()> {
        for e in std::fs::read_dir(dir)? {
            let e = e?;
            let name = format!("{prefix}{}", e.file_name().to_string_lossy());
            if e.file_type()?.is_dir() {
                walk(&e.path(), &format!("{name}/"), out)?;
            } else {
                out.push(name);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    out.sort();
    Ok(out)
}

/// Whether every file of `record` is in `dir` with its size and hash, and nothing else.
#[must_use]
pub fn is_intact(dir: &Path, record: &SetRecord) -> bool {
    let Ok(names) = files_in(dir) else {
        return false;
    };
    let names: Vec<String> = names.into_iter().filter(|n| n != RECORD).collect();
    names.len() == record.files.len()
        && record.files.iter().all(|f| {
            size_and_sha256(&dir.join(&f.name))
                .is_ok_and(|(len, hash)| len == f.bytes && hash == f.sha256)
        })
}

/// Sets the mtime of the record of the set in `dir` to now (an up-to-date skip, so
/// Make and Ninja, whose target the record is, see the output newer than its inputs).
///
/// # Errors
/// [`Error::Io`] naming the record.
pub fn touch_record(dir: &Path) -> Result<()> {
    let path = dir.join(RECORD);
    File::options()
        .write(true)
        .open(&path)
        .and_then(|f| f.set_modified(std::time::SystemTime::now()))
        .map_err(|e| Error::io(&path, e))
}

/// The folder's parent and its own name, for the sibling names.
fn split(dir: &Path) -> Result<(PathBuf, String)> {
    let bad = |why: &str| {
        Error::io(
            dir,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, why.to_string()),
        )
    };
    let name = dir
        .file_name()
        .ok_or_else(|| bad("name an output folder (not . or /)"))?
        .to_string_lossy()
        .into_owned();
    if name == "." || name == ".." {
        return Err(bad("name an output folder (not . or ..)"));
    }
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// Fails unless `dir` can receive a set: missing (its parent must exist), or a folder
/// that is empty or holds an iblbake set and nothing else. Cheap: for argument checks
/// before any work.
///
/// # Errors
/// [`Error::InvalidInput`] naming the folder and what is wrong.
pub fn check_target(dir: &Path) -> Result<()> {
    let (parent, _) = split(dir)?;
    if !parent.is_dir() {
        return Err(Error::InvalidInput {
            path: dir.to_path_buf(),
            reason: format!("folder {} does not exist", parent.display()),
        });
    }
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    if !meta.is_dir() {
        return Err(Error::InvalidInput {
            path: dir.to_path_buf(),
            reason: "is not a folder (-o names the output folder)".into(),
        });
    }
    let record = read_record(dir);
    // A top-level name is the set's if it is a recorded file or the folder of some
    // (a bake for several targets: `three/specular.ktx2`).
    let known = |n: &str| {
        n == RECORD
            || record.as_ref().is_some_and(|r| {
                r.files.iter().any(|f| {
                    f.name == n
                        || f.name
                            .strip_prefix(n)
                            .is_some_and(|rest| rest.starts_with('/'))
                })
            })
    };
    let foreign: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !known(n))
        .collect();
    if !foreign.is_empty() {
        let mut shown: Vec<&str> = foreign.iter().map(String::as_str).collect();
        shown.sort_unstable();
        shown.truncate(3);
        return Err(Error::InvalidInput {
            path: dir.to_path_buf(),
            reason: format!(
                "holds {} file(s) iblbake did not write ({}{}); the whole folder is replaced by each bake, so use an empty or new folder",
                foreign.len(),
                crate::io::limits::printable_str(&shown.join(", "), 80),
                if foreign.len() > 3 { ", ..." } else { "" }
            ),
        });
    }
    Ok(())
}

/// A set being written: the folder to write into, the lock held until it is committed
/// or dropped (dropping it uncommitted removes the temporary folder).
#[derive(Debug)]
pub struct SetWriter {
    dir: PathBuf,
    tmp: PathBuf,
    parent: PathBuf,
    name: String,
    _lock: File,
    committed: bool,
}

impl SetWriter {
    /// Takes the folder's lock (waiting for a concurrent bake; `waiting` is called
    /// once if it has to), restores a set left under a journal name, removes stale
    /// temporary folders, checks the target ([`check_target`]) and creates the
    /// temporary folder.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a target that cannot receive a set, [`Error::Io`].
    pub fn begin(dir: &Path, waiting: &dyn Fn()) -> Result<SetWriter> {
        let (parent, name) = split(dir)?;
        check_target(dir)?;
        let lock_path = parent.join(format!(".{name}.iblbake-lock"));
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(|e| Error::io(&lock_path, e))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                waiting();
                lock.lock().map_err(|e| Error::io(&lock_path, e))?;
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&lock_path, e)),
        }
        let siblings: Vec<String> = std::fs::read_dir(&parent)
            .map_err(|e| Error::io(&parent, e))?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        let tmp_prefix = format!(".{name}.tmp-");
        let old_prefix = format!(".{name}.old-");
        // A journaled swap killed between its renames: the old set goes back first.
        if std::fs::symlink_metadata(dir).is_err() {
            if let Some(old) = siblings.iter().find(|s| s.starts_with(&old_prefix)) {
                std::fs::rename(parent.join(old), dir).map_err(|e| Error::io(dir, e))?;
            }
        }
        for s in &siblings {
            if s.starts_with(&tmp_prefix) || s.starts_with(&old_prefix) {
                let p = parent.join(s);
                if p.is_dir() {
                    let _ = std::fs::remove_dir_all(&p);
                }
            }
        }
        // The target may have changed while we waited.
        check_target(dir)?;
        let tmp = parent.join(format!("{tmp_prefix}{}", std::process::id()));
        std::fs::create_dir(&tmp).map_err(|e| Error::io(&tmp, e))?;
        Ok(SetWriter {
            dir: dir.to_path_buf(),
            tmp,
            parent,
            name,
            _lock: lock,
            committed: false,
        })
    }

    /// The temporary folder to write the set's files into.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Records every file written (with `stamp`), makes it durable and swaps the set in.
    ///
    /// # Errors
    /// [`Error::Io`] naming the file or folder; the previous set is then untouched.
    pub fn commit(mut self, stamp: serde_json::Value) -> Result<SetRecord> {
        // Hashed side by side, recorded in name order.
        let files = files_in(&self.tmp)
            .map_err(|e| Error::io(&self.tmp, e))?
            .into_par_iter()
            .map(|name| {
                let path = self.tmp.join(&name);
                let (bytes, sha256) =
                    size_and_sha256(&path).map_err(|err| Error::io(&path, err))?;
                Ok(SetFile {
                    name,
                    bytes,
                    sha256,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        for d in files
            .iter()
            .filter_map(|f| f.name.split_once('/').map(|p| p.0))
        {
            sync_dir(&self.tmp.join(d))?;
        }
        let record = SetRecord { stamp, files };
        let text =
            serde_json::to_vec_pretty(&record).map_err(|e| Error::encode("JSON", e.to_string()))?;
        crate::io::atomic::write_atomic(&self.tmp.join(RECORD), &text)?;
        sync_dir(&self.tmp)?;
        self.swap()?;
        self.committed = true;
        sync_dir(&self.parent)?;
        Ok(record)
    }

    fn swap(&self) -> Result<()> {
        if std::fs::symlink_metadata(&self.dir).is_err() {
            return std::fs::rename(&self.tmp, &self.dir).map_err(|e| Error::io(&self.dir, e));
        }
        #[cfg(target_os = "linux")]
        {
            use rustix::fs::{renameat_with, RenameFlags, CWD};
            match renameat_with(CWD, &self.tmp, CWD, &self.dir, RenameFlags::EXCHANGE) {
                // The old set is now at the temporary name.
                Ok(()) => {
                    let _ = std::fs::remove_dir_all(&self.tmp);
                    return Ok(());
                }
                Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {}
                Err(e) => {
                    return Err(Error::io(
                        &self.dir,
                        std::io::Error::from_raw_os_error(e.raw_os_error()),
                    ))
                }
            }
        }
        // The journaled swap.
        let old = self
            .parent
            .join(format!(".{}.old-{}", self.name, std::process::id()));
        std::fs::rename(&self.dir, &old).map_err(|e| Error::io(&self.dir, e))?;
        if let Err(e) = std::fs::rename(&self.tmp, &self.dir) {
            let _ = std::fs::rename(&old, &self.dir);
            return Err(Error::io(&self.dir, e));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    }
}

impl Drop for SetWriter {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// fsync a folder, so the renames in it are durable (a no-op where folders cannot be
/// opened as files).
fn sync_dir(dir: &Path) -> Result<()> {
    match File::open(dir) {
        Ok(f) => match f.sync_all() {
            Ok(()) => Ok(()),
            // Some platforms and file systems refuse fsync on a folder.
            Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => Ok(()),
            Err(e) if e.raw_os_error() == Some(9) => Ok(()), // EBADF
            Err(e) => Err(Error::io(dir, e)),
        },
        Err(_) => Ok(()),
    }
}
