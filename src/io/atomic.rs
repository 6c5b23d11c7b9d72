//! Output files that appear whole or not at all, and outputs that are not files.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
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

/// Where the bytes go: a temporary file renamed into place, or, for an output that is not
/// a regular file (a device, a FIFO, `/dev/stdout`), that output itself.
enum Target {
    Temporary(NamedTempFile<File>),
    Direct(File),
}

impl Write for Target {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Target::Temporary(f) => f.write(buf),
            Target::Direct(f) => f.write(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Target::Temporary(f) => f.flush(),
            Target::Direct(f) => f.flush(),
        }
    }
}

/// Whether `path` is written directly rather than replaced: what it names, links followed,
/// exists and is not a regular file (a character or block device, a FIFO, a socket), or
/// it is reached through `/proc` (`/dev/stdout` links to `/proc/self/fd/1`, `/dev/fd` to
/// `/proc/self/fd`): whatever such a name opens is written, even a regular file, and no
/// file is renamed over it.
fn is_direct(path: &Path) -> bool {
    let Ok(meta) = std::fs::metadata(path) else {
        return false;
    };
    if !meta.is_file() {
        return true;
    }
    let proc = Path::new("/proc");
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    dir.canonicalize().is_ok_and(|d| d.starts_with(proc))
        || std::fs::read_link(path).is_ok_and(|target| target.starts_with(proc))
}

/// A file written under a temporary name beside its destination and renamed into place by
/// [`AtomicFile::commit`]. The temporary file gets a random name and is created
/// exclusively (`O_CREAT | O_EXCL`), so a link planted at any name it could take is never
/// followed; it is registered for [`remove_pending`] before it exists. Dropped without
/// commit, it is removed and any existing file of the destination's name is left
/// untouched. The rename replaces what is at the destination's name: a symbolic link
/// there is replaced, not followed, and a hard link's other names keep the old bytes; a
/// regular file replaced keeps its permission bits.
///
/// A destination that is not a regular file (see `is_direct`) is opened and written
/// directly instead, appending (so that a regular file behind `/dev/stdout` opened for
/// appending by a shell is not cut short), with no temporary file and no rename.
pub struct AtomicFile {
    path: PathBuf,
    temp: Option<PathBuf>,
    writer: Option<BufWriter<Target>>,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        if is_direct(path) {
            let file = OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(|e| Error::io(path, e))?;
            return Ok(AtomicFile {
                path: path.to_path_buf(),
                temp: None,
                writer: Some(BufWriter::with_capacity(1 << 20, Target::Direct(file))),
            });
        }
        AtomicFile::create_with(path, RANDOM_CHARACTERS)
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
            temp: Some(file.path().to_path_buf()),
            writer: Some(BufWriter::with_capacity(1 << 20, Target::Temporary(file))),
        })
    }

    /// The writer for the contents.
    pub fn writer(&mut self) -> &mut dyn Write {
        self.writer.as_mut().expect("writer present until commit")
    }

    /// The destination path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place (a direct output: flushes it).
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("writer present until commit");
        let result = match writer
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)
        {
            Ok(Target::Direct(_)) => Ok(()),
            Ok(Target::Temporary(file)) => keep_mode(file.as_file(), &self.path)
                .and_then(|()| file.as_file().sync_all())
                .and_then(|()| file.persist(&self.path).map(drop).map_err(|e| e.error)),
            Err(e) => Err(e),
        }
        .map_err(|e| Error::io(&self.path, e));
        // A failed persist drops the temporary file, which removes it.
        if let Some(temp) = &self.temp {
            pending().retain(|t| t != temp);
        }
        result
    }
}

/// Gives `file` the permission bits of the regular file at `path`, if there is one (not
/// following a link: a link at `path` is replaced, and a new file gets the usual mode).
fn keep_mode(file: &File, path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_file() => file.set_permissions(meta.permissions()),
        _ => Ok(()),
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some()
            && let Some(temp) = &self.temp
        {
            // Dropping the NamedTempFile removed it.
            pending().retain(|t| t != temp);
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
