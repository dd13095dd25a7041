//! Reading an input file the way a hostile or careless user cannot abuse: regular files only,
//! never more bytes than a cap, and a record of every file read so that an output can refuse
//! to land on one.
//!
//! Every reader in drawloom (drafts, scenes, meshes, their buffers, environment maps) goes
//! through [`read_regular`]. A FIFO would block the open for ever and `/dev/zero` would fill
//! memory, so anything that is not a regular file is refused before it is opened for reading,
//! and checked again on the open handle (a path can change between the two). The cap is
//! checked against the size the file system reports and again while reading, since a file can
//! grow while it is read.

use std::fmt;
use std::fs::Metadata;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why an input file could not be read.
#[derive(Debug)]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: FileErrorKind,
}

/// What went wrong reading an input file.
#[derive(Debug)]
#[non_exhaustive]
pub enum FileErrorKind {
    /// The path names a FIFO, a device, a socket or a folder.
    NotRegular(&'static str),
    /// The file is larger than the reader accepts.
    TooLarge {
        /// Its size, or at least this many bytes when it grew while being read.
        size: u64,
        /// The most the reader accepts.
        cap: u64,
    },
    /// The operating system refused to open or read it.
    Io(std::io::Error),
}

impl FileError {
    /// The problem without the path, for an error that names the file itself.
    pub fn problem(&self) -> String {
        match &self.kind {
            FileErrorKind::NotRegular(what) => format!("is {what}, not a regular file"),
            FileErrorKind::TooLarge { size, cap } => {
                format!("{size} bytes, over the limit of {cap} bytes for this kind of file")
            }
            // The OS error is the source: printed once, by whoever prints the chain.
            FileErrorKind::Io(_) => "cannot read".to_string(),
        }
    }
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.problem())
    }
}

impl std::error::Error for FileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            FileErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl PartialEq for FileError {
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path
            && match (&self.kind, &other.kind) {
                (FileErrorKind::NotRegular(a), FileErrorKind::NotRegular(b)) => a == b,
                (
                    FileErrorKind::TooLarge { size: a, cap: c },
                    FileErrorKind::TooLarge { size: b, cap: d },
                ) => a == b && c == d,
                (FileErrorKind::Io(a), FileErrorKind::Io(b)) => a.kind() == b.kind(),
                _ => false,
            }
    }
}

impl Eq for FileError {}

/// What kind of thing a non-regular file is, in words.
fn describe(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

/// The identity of a file on its file system, to recognise it under another name.
#[cfg(unix)]
fn identity(meta: &Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (meta.dev(), meta.ino())
}

#[cfg(not(unix))]
fn identity(meta: &Metadata) -> (u64, u64) {
    (meta.len(), 0)
}

/// Every file read so far by this process.
static READ: Mutex<Vec<(u64, u64)>> = Mutex::new(Vec::new());

/// Whether the file `meta` describes was read as an input by this process.
pub fn was_read(meta: &Metadata) -> bool {
    let id = identity(meta);
    READ.lock().map(|r| r.contains(&id)).unwrap_or(false)
}

/// Read a regular file of at most `cap` bytes.
pub fn read_regular(path: &Path, cap: u64) -> Result<Vec<u8>, FileError> {
    let fail = |kind| FileError {
        path: path.to_path_buf(),
        kind,
    };
    let meta = std::fs::metadata(path).map_err(|e| fail(FileErrorKind::Io(e)))?;
    if !meta.is_file() {
        return Err(fail(FileErrorKind::NotRegular(describe(&meta))));
    }
    if meta.len() > cap {
        return Err(fail(FileErrorKind::TooLarge {
            size: meta.len(),
            cap,
        }));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        // Should the path have become a FIFO since the check, the open must not wait for a
        // writer; the handle's own metadata then refuses it.
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| fail(FileErrorKind::Io(e)))?;
    let meta = file.metadata().map_err(|e| fail(FileErrorKind::Io(e)))?;
    if !meta.is_file() {
        return Err(fail(FileErrorKind::NotRegular(describe(&meta))));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(cap) as usize);
    file.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| fail(FileErrorKind::Io(e)))?;
    if bytes.len() as u64 > cap {
        return Err(fail(FileErrorKind::TooLarge {
            size: bytes.len() as u64,
            cap,
        }));
    }
    if let Ok(mut read) = READ.lock() {
        let id = identity(&meta);
        if !read.contains(&id) {
            read.push(id);
        }
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_devices_and_oversized_files_are_refused_and_reads_are_recorded() {
        let dir = std::env::temp_dir().join(format!("drawloom-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = read_regular(&dir, 10).unwrap_err();
        assert!(matches!(err.kind, FileErrorKind::NotRegular("a folder")));
        #[cfg(unix)]
        {
            let err = read_regular(Path::new("/dev/zero"), 10).unwrap_err();
            assert!(matches!(err.kind, FileErrorKind::NotRegular("a device")));
        }
        let p = dir.join("a.txt");
        std::fs::write(&p, b"0123456789").unwrap();
        assert!(matches!(
            read_regular(&p, 9).unwrap_err().kind,
            FileErrorKind::TooLarge { size: 10, cap: 9 }
        ));
        assert!(!was_read(&std::fs::metadata(&p).unwrap()));
        assert_eq!(read_regular(&p, 10).unwrap(), b"0123456789");
        assert!(was_read(&std::fs::metadata(&p).unwrap()));
        let missing = read_regular(&dir.join("none"), 10).unwrap_err();
        assert!(std::error::Error::source(&missing).is_some());
        assert_eq!(
            missing.to_string(),
            format!("{}: cannot read", dir.join("none").display())
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
