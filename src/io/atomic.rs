//! Output files that appear whole or not at all.

use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use tempfile::NamedTempFile;

use crate::error::{Error, Result};

/// Temporary files being written, so that an interrupted run can remove them.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Removes every temporary file still being written (for a signal handler: the process
/// is about to exit, and destinations are never touched before [`AtomicFile::commit`]).
pub fn remove_pending() {
    for temp in pending().drain(..) {
        let _ = std::fs::remove_file(temp);
    }
}

/// Random characters in a temporary file's name.
const RANDOM_CHARACTERS: usize = 10;

/// A file written under a temporary name beside its destination and renamed into place by
/// [`AtomicFile::commit`]. The temporary file gets a random name and is created
/// exclusively (`O_CREAT | O_EXCL`), so a link planted at any name it could take is never
/// followed; it is registered for [`remove_pending`] before it exists. Dropped without
/// commit, it is removed and any existing file of the destination's name is left
/// untouched.
pub struct AtomicFile {
    path: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<NamedTempFile<File>>>,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        AtomicFile::create_with(path.as_ref(), RANDOM_CHARACTERS)
    }

    /// Starts writing `path` under a temporary name with `random` random characters.
    fn create_with(path: &Path, random: usize) -> Result<Self> {
        let path = path.to_path_buf();
        let name = path
            .file_name()
            .ok_or_else(|| Error::Invalid(format!("{}: not a file name", path.display())))?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let mut prefix = std::ffi::OsString::from(".");
        prefix.push(name);
        prefix.push(".");
        let file = tempfile::Builder::new()
            .rand_bytes(random)
            .prefix(&prefix)
            .suffix(".tmp")
            .make_in(dir, |temp| {
                pending().push(temp.to_path_buf());
                let opened = OpenOptions::new().write(true).create_new(true).open(temp);
                if opened.is_err() {
                    pending().retain(|t| t != temp);
                }
                opened
            })
            .map_err(|e| Error::io(&path, e))?;
        Ok(AtomicFile {
            path,
            temp: file.path().to_path_buf(),
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// The writer for the contents.
    pub fn writer(&mut self) -> &mut BufWriter<NamedTempFile<File>> {
        self.writer.as_mut().expect("writer present until commit")
    }

    /// The destination path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("writer present until commit");
        let result = writer
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)
            .and_then(|file| file.as_file().sync_all().map(|()| file))
            .and_then(|file| file.persist(&self.path).map_err(|e| e.error))
            .map(drop)
            .map_err(|e| Error::io(&self.path, e));
        // A failed persist drops the temporary file, which removes it.
        pending().retain(|t| *t != self.temp);
        result
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            // Dropping the NamedTempFile removed it.
            pending().retain(|t| *t != self.temp);
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    /// A link planted at the temporary name is refused, not followed: with no random
    /// characters the name is predictable, and creating the file fails while the link's
    /// target keeps its bytes. With random names, commit replaces the destination.
    #[test]
    fn temporary_files_are_created_exclusively() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "precious").unwrap();
        let out = dir.path().join("out.csv");
        std::os::unix::fs::symlink(&victim, dir.path().join(".out.csv..tmp")).unwrap();
        assert!(
            AtomicFile::create_with(&out, 0).is_err(),
            "a planted link was followed"
        );
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert!(
            pending().iter().all(|t| !t.starts_with(dir.path())),
            "nothing left pending"
        );
        let mut file = AtomicFile::create(&out).unwrap();
        std::io::Write::write_all(file.writer(), b"data").unwrap();
        file.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "data");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            3,
            "victim, link, out"
        );
    }
}
