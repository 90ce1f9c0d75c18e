//! Outputs that never destroy anything: a file is written beside its target under a temporary
//! name and renamed into place only when it is complete (a run that fails leaves the old file as
//! it was), and an output that is one of the command's inputs is refused before anything is
//! opened for writing.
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
/// renames it into place, and dropping it without a commit removes it.
#[derive(Debug)]
pub struct PendingOutput {
    temporary: PathBuf,
    target: PathBuf,
    armed: bool,
}

impl PendingOutput {
    /// Create the temporary file for `target` (in the same folder, so the rename is atomic);
    /// the returned file is written, closed, then [`commit`](Self::commit) is called.
    pub fn create(target: &Path) -> io::Result<(File, Self)> {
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
                temporary,
                target: target.to_path_buf(),
                armed: true,
            },
        ))
    }

    /// The temporary file's path.
    pub fn temporary(&self) -> &Path {
        &self.temporary
    }

    /// Make the finished file durable and rename it over the target.
    pub fn commit(mut self) -> io::Result<()> {
        File::open(&self.temporary)?.sync_all()?;
        std::fs::rename(&self.temporary, &self.target)?;
        self.armed = false;
        Ok(())
    }
}

impl PendingOutput {
    /// A run that failed part-way: keep what it wrote as `TARGET.partial` beside the target
    /// (which stays as it was), and return that path.
    pub fn keep_as_partial(mut self) -> io::Result<PathBuf> {
        let mut name = self.target.as_os_str().to_owned();
        name.push(".partial");
        let partial = PathBuf::from(name);
        std::fs::rename(&self.temporary, &partial)?;
        self.armed = false;
        Ok(partial)
    }
}

impl Drop for PendingOutput {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_file(&self.temporary);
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
        let e = refuse_if_input(&other, [target.as_path()]).unwrap_err();
        assert!(e.to_string().contains("also an input"), "{e}");
        assert!(refuse_if_input(&fresh, [target.as_path()]).is_ok());
    }
}
