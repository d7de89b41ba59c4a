//! Atomic output: each file is written to a temporary name in its final folder and renamed
//! into place, so a reader sees the old file or the new one, never a part.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically: a temporary file beside it, flushed and synced, then
/// renamed over `path`. Creates the parent folder if needed.
///
/// # Errors
/// Any I/O error, with the path in the message. The temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).map_err(|e| with_path(e, &dir))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| with_path(e, path))
}

fn with_path(e: io::Error, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// A set of files built in memory and written together by [`Outputs::commit`]: nothing is
/// written until everything has been computed.
#[derive(Debug, Default)]
pub struct Outputs {
    dir: PathBuf,
    files: Vec<(String, Vec<u8>)>,
}

impl Outputs {
    /// A set to be written into `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Outputs {
        Outputs {
            dir: dir.into(),
            files: Vec::new(),
        }
    }

    /// Adds a file `name` (relative to the folder) with its content.
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), bytes.into()));
    }

    /// Names of the files added so far.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|(n, _)| n.as_str())
    }

    /// The folder the files go to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes every file atomically; returns their paths.
    ///
    /// # Errors
    /// The first I/O error, naming the file.
    pub fn commit(self) -> io::Result<Vec<PathBuf>> {
        let mut written = Vec::with_capacity(self.files.len());
        for (name, bytes) in &self.files {
            let path = self.dir.join(name);
            write_atomic(&path, bytes)?;
            written.push(path);
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_leaves_no_temporaries() {
        let dir = std::env::temp_dir().join(format!("veer-report-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mut out = Outputs::new(&dir);
        out.add("a.txt", "alpha");
        out.add("sub/b.txt", "beta");
        let paths = out.commit().unwrap();
        assert_eq!(paths.len(), 2);
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "alpha");
        assert_eq!(fs::read_to_string(dir.join("sub/b.txt")).unwrap(), "beta");
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        // A path that cannot be a file fails and names it.
        let err = write_atomic(&dir.join("sub"), b"x").unwrap_err();
        assert!(err.to_string().contains("sub"));
        fs::remove_dir_all(&dir).unwrap();
    }
}
