//! Outputs that never destroy anything: a file is written beside its target under a temporary
//! name and renamed into place only when it is complete (a run that fails leaves the old file as
//! it was), and an output that is one of the command's inputs is refused before anything is
//! opened for writing. A target that exists and is not a regular file (`/dev/null`, a terminal,
//! a named pipe) is written in place: renaming over it would replace the device with a file.
use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An output that names one of the inputs.
#[derive(Debug, thiserror::Error)]
#[error("{output} is also an input ({input}): refusing to overwrite it; write the output to another file")]
pub struct OutputIsInput {
    /// The output as given.
    pub output: String,
    /// The input it is.
    pub input: String,
}

/// Whether `a` and `b` are the same file: the same device and inode where both exist, else the
/// same path once the folder is resolved (a link, `./`, `..`).
pub fn is_same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// `path` with its folder canonicalised (the file itself may not exist yet).
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let name = path.file_name()?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.canonicalize().ok()?,
        _ => std::env::current_dir().ok()?,
    };
    Some(parent.join(name))
}

/// Refuse `output` if it is any of `inputs` (see [`is_same_file`]).
pub fn refuse_if_input<'a>(
    output: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), OutputIsInput> {
    for input in inputs {
        if is_same_file(output, input) {
            return Err(OutputIsInput {
                output: output.display().to_string(),
                input: input.display().to_string(),
            });
        }
    }
    Ok(())
}

/// A file being written under a temporary name beside its target; [`commit`](Self::commit)
/// renames it into place, and dropping it without a commit removes it. A target that exists and
/// is not a regular file (a device, a pipe) is written directly instead, and a link to a file is
/// followed (the file it names is replaced, the link stays).
#[derive(Debug)]
pub struct PendingOutput {
    /// `None` when the target is written in place.
    temporary: Option<PathBuf>,
    target: PathBuf,
    armed: bool,
}

impl PendingOutput {
    /// Open `target` for writing: a temporary file in the same folder (so the rename is atomic),
    /// or the target itself when it is a device or a pipe. The returned file is written, closed,
    /// then [`commit`](Self::commit) is called.
    pub fn create(target: &Path) -> io::Result<(File, Self)> {
        let target = match std::fs::metadata(target) {
            Ok(m) if m.is_dir() => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "is a folder; name a file",
                ))
            }
            Ok(m) if !m.is_file() => {
                let file = std::fs::OpenOptions::new().write(true).open(target)?;
                return Ok((
                    file,
                    Self {
                        temporary: None,
                        target: target.to_path_buf(),
                        armed: false,
                    },
                ));
            }
            // A link to a file: replace the file it names, not the link.
            Ok(_) => std::fs::canonicalize(target)?,
            Err(_) => target.to_path_buf(),
        };
        let name = target
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file name"))?;
        let mut temporary_name = std::ffi::OsString::from(".");
        temporary_name.push(name);
        temporary_name.push(format!(".{}.partial", std::process::id()));
        let temporary = target.with_file_name(temporary_name);
        let file = File::create(&temporary)?;
        Ok((
            file,
            Self {
                temporary: Some(temporary),
                target,
                armed: true,
            },
        ))
    }

    /// The file being written: the temporary file, or the target when it is written in place.
    pub fn temporary(&self) -> &Path {
        self.temporary.as_deref().unwrap_or(&self.target)
    }

    /// Whether the target is written in place (a device or a pipe, not a regular file).
    pub fn in_place(&self) -> bool {
        self.temporary.is_none()
    }

    /// Make the finished file durable and rename it over the target (nothing to do for a target
    /// written in place).
    pub fn commit(mut self) -> io::Result<()> {
        if let Some(temporary) = &self.temporary {
            File::open(temporary)?.sync_all()?;
            std::fs::rename(temporary, &self.target)?;
        }
        self.armed = false;
        Ok(())
    }

    /// A run that failed part-way: keep what it wrote as `TARGET.partial` beside the target
    /// (which stays as it was), and return that path (the target itself when it was written in
    /// place).
    pub fn keep_as_partial(mut self) -> io::Result<PathBuf> {
        let Some(temporary) = &self.temporary else {
            return Ok(self.target.clone());
        };
        let mut name = self.target.as_os_str().to_owned();
        name.push(".partial");
        let partial = PathBuf::from(name);
        std::fs::rename(temporary, &partial)?;
        self.armed = false;
        Ok(partial)
    }
}

impl Drop for PendingOutput {
    fn drop(&mut self) {
        if let (true, Some(temporary)) = (self.armed, &self.temporary) {
            let _ = std::fs::remove_file(temporary);
        }
    }
}

/// A writer on `file` that gzips when `name` ends in `.gz` (the name says the format), buffered.
pub fn compressed_if_gz(file: File, name: &Path) -> Box<dyn Write + Send> {
    let file = io::BufWriter::with_capacity(1 << 16, file);
    if name.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::write::GzEncoder::new(
            file,
            flate2::Compression::default(),
        ))
    } else {
        Box::new(file)
    }
}

/// Write `bytes` to `target` through a temporary file (see [`PendingOutput`]).
pub fn write_file(target: &Path, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    let (mut file, pending) = PendingOutput::create(target)?;
    file.write_all(bytes.as_ref())?;
    drop(file);
    pending.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_appears_whole_or_not_at_all_and_never_over_an_input() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        std::fs::write(&target, "old").unwrap();
        // Not committed: the old file stays, the temporary goes.
        {
            let (mut f, pending) = PendingOutput::create(&target).unwrap();
            f.write_all(b"half").unwrap();
            assert!(pending.temporary().exists());
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_file(&target, "new").unwrap();
        // A failed run keeps its part beside the target, which is untouched.
        let (mut f, pending) = PendingOutput::create(&target).unwrap();
        f.write_all(b"part").unwrap();
        drop(f);
        let partial = pending.keep_as_partial().unwrap();
        assert_eq!(std::fs::read_to_string(&partial).unwrap(), "part");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        std::fs::remove_file(&partial).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        // The same file by another path, by a link, and a file that does not exist yet.
        let other = dir.path().join("sub/../out.csv");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        assert!(is_same_file(&target, &other));
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            assert!(is_same_file(&link, &target));
        }
        let fresh = dir.path().join("sub/../fresh.csv");
        assert!(is_same_file(&fresh, &dir.path().join("fresh.csv")));
        assert!(!is_same_file(&fresh, &target));
        #[cfg(unix)]
        {
            // A link to the output: the file it names is replaced, the link stays a link.
            let link = dir.path().join("link.csv");
            write_file(&link, "through the link").unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(
                std::fs::read_to_string(&target).unwrap(),
                "through the link"
            );
        }
        let e = refuse_if_input(&other, [target.as_path()]).unwrap_err();
        assert!(e.to_string().contains("also an input"), "{e}");
        assert!(refuse_if_input(&fresh, [target.as_path()]).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_device_or_a_pipe_is_written_in_place_never_replaced_by_a_file() {
        use std::os::unix::fs::FileTypeExt;
        // `/dev/null` stays the device (renaming over it, as root, would replace it by a file).
        let null = Path::new("/dev/null");
        if std::fs::metadata(null).is_ok_and(|m| m.file_type().is_char_device()) {
            write_file(null, "nothing").unwrap();
            assert!(std::fs::metadata(null)
                .unwrap()
                .file_type()
                .is_char_device());
        }
        // A named pipe gets the bytes, and stays a pipe.
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let reader = {
                let fifo = fifo.clone();
                std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
            };
            let (mut f, pending) = PendingOutput::create(&fifo).unwrap();
            assert!(pending.in_place());
            f.write_all(b"through the pipe").unwrap();
            drop(f);
            pending.commit().unwrap();
            assert_eq!(reader.join().unwrap(), "through the pipe");
            assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
            assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        }
        // A folder is refused.
        assert!(PendingOutput::create(dir.path()).is_err());
    }
}
