//! Output files as a Unix user names them.
//!
//! - A regular file, or a name that does not exist yet, is written atomically: to a hidden
//!   temporary file beside it, then renamed into place, so an interrupted run never leaves a
//!   truncated file that looks complete (a file it replaces keeps its permissions).
//! - A symbolic link is followed: the file it points to is the one written (atomically, the
//!   temporary file beside the link's target), and the link itself stays.
//! - A FIFO or a device node (`/dev/null`, `/dev/full`, a terminal) is opened and written
//!   directly, streaming, never replaced; its write errors (no space, broken pipe) are reported
//!   with its path.
//! - `-` is standard output, written directly as well. Folders of files (a map, `drmap paper`)
//!   cannot go there: [`create_folder`] refuses `-`.

use super::direct::DirectFile;
use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

/// Where the bytes for an output path go.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// `-`: standard output.
    Stdout,
    /// A FIFO or a device node (links followed): opened for writing as it is.
    Direct(PathBuf),
    /// A regular file or a new name (links followed): replaced atomically.
    Replace(PathBuf),
}

/// Resolves `path` (links followed) to where its bytes go. A folder is refused.
pub fn resolve(path: &Path) -> Result<Destination> {
    if path == Path::new("-") {
        return Ok(Destination::Stdout);
    }
    let mut at = path.to_path_buf();
    // The kernel's own limit on links followed in one path (MAXSYMLINKS).
    for _ in 0..40 {
        let meta = match std::fs::symlink_metadata(&at) {
            Ok(meta) => meta,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Destination::Replace(at));
            }
            Err(e) => return Err(Error::io(path, e)),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let link = std::fs::read_link(&at).map_err(|e| Error::io(path, e))?;
            at = match at.parent() {
                Some(folder) => folder.join(link),
                None => link,
            };
        } else if kind.is_dir() {
            return Err(Error::Argument(format!(
                "{}: is a folder, expected a file name",
                path.display()
            )));
        } else if kind.is_fifo() || kind.is_char_device() || kind.is_block_device() {
            return Ok(Destination::Direct(at));
        } else if kind.is_socket() {
            return Err(Error::Argument(format!(
                "{}: is a socket, which cannot be opened as a file",
                path.display()
            )));
        } else {
            return Ok(Destination::Replace(at));
        }
    }
    Err(Error::Argument(format!(
        "{}: too many levels of symbolic links",
        path.display()
    )))
}

/// Creates the folder `dir` (and its parents) for a set of output files; `-` is refused, since
/// standard output takes one stream, not a folder.
pub fn create_folder(dir: &Path) -> Result<()> {
    refuse_stdout_folder(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Refuses `-` as a folder of output files, before any work is done.
pub fn refuse_stdout_folder(dir: &Path) -> Result<()> {
    if dir == Path::new("-") {
        return Err(Error::Argument(
            "--out -: this output is a folder of files, which standard output cannot hold; \
             name a folder"
                .into(),
        ));
    }
    Ok(())
}

/// The stream under the buffer.
enum Sink {
    File(File),
    /// A large regular file's temporary file, written past the page cache where it can be.
    Large(DirectFile),
    Stdout(std::io::Stdout),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Large(f) => f.write(buf),
            Sink::Stdout(s) => s.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Large(f) => f.flush(),
            Sink::Stdout(s) => s.flush(),
        }
    }
}

/// An output being written (see the module's doc for what each kind of path gets);
/// [`AtomicFile::commit`] finishes it. Dropped without commit (an error, a panic, an interrupt),
/// it removes its temporary file and discards what it had buffered.
pub struct AtomicFile {
    /// The path as given, for errors.
    target: PathBuf,
    /// (temporary file, the file it replaces) for a regular file; `None` for direct writes.
    rename: Option<(PathBuf, PathBuf)>,
    writer: Option<BufWriter<Sink>>,
}

impl AtomicFile {
    /// Starts writing `target` (its folder must exist). A FIFO is opened here, which waits for
    /// its reader.
    pub fn create(target: &Path) -> Result<AtomicFile> {
        AtomicFile::open(target, false)
    }

    /// [`AtomicFile::create`] for a file of many megabytes (a map's NPY): where it is a regular
    /// file, its bytes go to the disk past the page cache where the file system allows it (see
    /// [`super::direct`]).
    pub fn create_large(target: &Path) -> Result<AtomicFile> {
        AtomicFile::open(target, true)
    }

    fn open(target: &Path, large: bool) -> Result<AtomicFile> {
        let (sink, rename) = match resolve(target)? {
            Destination::Stdout => (Sink::Stdout(std::io::stdout()), None),
            Destination::Direct(path) => {
                let file = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .map_err(|e| Error::io(target, e))?;
                (Sink::File(file), None)
            }
            Destination::Replace(path) => {
                let name = path.file_name().ok_or_else(|| {
                    Error::Argument(format!("{}: not a file name", target.display()))
                })?;
                let temp = path.with_file_name(format!(
                    ".{}.partial-{}",
                    name.to_string_lossy(),
                    std::process::id()
                ));
                let sink = if large {
                    Sink::Large(DirectFile::create(&temp).map_err(|e| Error::io(target, e))?)
                } else {
                    Sink::File(File::create(&temp).map_err(|e| Error::io(target, e))?)
                };
                if let Ok(meta) = std::fs::metadata(&path) {
                    // Best effort: a file we may write but not chmod keeps the default mode.
                    let _ = std::fs::set_permissions(&temp, meta.permissions());
                }
                (sink, Some((temp, path)))
            }
        };
        Ok(AtomicFile {
            target: target.to_path_buf(),
            rename,
            writer: Some(BufWriter::with_capacity(1 << 20, sink)),
        })
    }

    fn writer(&mut self) -> &mut BufWriter<Sink> {
        self.writer.as_mut().expect("not yet committed")
    }

    /// Sends what has been written so far to the disk, for a regular file (a pipe or device
    /// is only flushed). A long writer calls this as it goes, on its own thread, so that the
    /// sync in [`AtomicFile::commit`] waits only for the last part and not for the whole file.
    pub fn sync_so_far(&mut self) -> Result<()> {
        let regular = self.rename.is_some();
        let writer = self.writer();
        let result = writer.flush().and_then(|()| match writer.get_ref() {
            Sink::File(file) if regular => file.sync_data(),
            Sink::Large(large) => large.file().sync_data(),
            _ => Ok(()),
        });
        result.map_err(|e| Error::io(&self.target, e))
    }

    /// Flushes; a regular file is then synced and renamed into place (on failure the temporary
    /// file is removed). Errors name the path as given.
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("committed once");
        let flushed = writer.into_inner().map_err(|e| e.into_error());
        let result = match (&self.rename, flushed) {
            (_, Err(e)) => Err(e),
            (Some((temp, path)), Ok(Sink::File(file))) => {
                file.sync_all().and_then(|()| std::fs::rename(temp, path))
            }
            (Some((temp, path)), Ok(Sink::Large(large))) => large
                .finish()
                .and_then(|file| file.sync_all())
                .and_then(|()| std::fs::rename(temp, path)),
            (_, Ok(_)) => Ok(()),
        };
        if result.is_err()
            && let Some((temp, _)) = &self.rename
        {
            let _ = std::fs::remove_file(temp);
        }
        result.map_err(|e| Error::io(&self.target, e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.writer().flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(writer) = self.writer.take() {
            // Not `drop(writer)`, which would flush a partial buffer into a pipe or device.
            drop(writer.into_parts());
            if let Some((temp, _)) = &self.rename {
                let _ = std::fs::remove_file(temp);
            }
        }
    }
}

/// Writes `bytes` to `target` (atomically where it is a regular file).
pub fn write_bytes(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(target)?;
    file.write_all(bytes).map_err(|e| Error::io(target, e))?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_appears_until_commit_and_nothing_stays_on_drop() {
        // Large files take another path to the disk: the same promises hold on it.
        let large: Vec<u8> = (0..(9 << 20) + 77u32)
            .map(|i| ((i * 31) >> 7) as u8)
            .collect();
        for (create, bytes) in [
            (
                AtomicFile::create as fn(&Path) -> Result<AtomicFile>,
                &b"hello"[..],
            ),
            (AtomicFile::create_large, &large[..]),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let target = dir.path().join("a.txt");
            let mut f = create(&target).unwrap();
            f.write_all(bytes).unwrap();
            assert!(!target.exists());
            f.commit().unwrap();
            assert!(std::fs::read(&target).unwrap() == bytes);
            let other = dir.path().join("b.txt");
            {
                let mut g = create(&other).unwrap();
                g.write_all(bytes).unwrap();
                g.sync_so_far().unwrap();
            }
            assert!(!other.exists());
            assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        }
        let dir = tempfile::tempdir().unwrap();
        assert!(write_bytes(&dir.path().join("no/such/dir.txt"), b"x").is_err());
        // a folder is refused before anything is created
        std::fs::create_dir(dir.path().join("c")).unwrap();
        let e = write_bytes(&dir.path().join("c"), b"x").unwrap_err();
        assert!(
            e.to_string()
                .ends_with("c: is a folder, expected a file name")
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn links_are_followed_and_kinds_resolved() {
        use std::os::unix::fs::{PermissionsExt, symlink};
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("sub")).unwrap();
        std::fs::write(d.join("sub/real.csv"), "old").unwrap();
        std::fs::set_permissions(
            d.join("sub/real.csv"),
            std::fs::Permissions::from_mode(0o640),
        )
        .unwrap();
        // a relative link to a link: resolved against each link's own folder
        symlink("sub/real.csv", d.join("one")).unwrap();
        symlink("one", d.join("two")).unwrap();
        assert_eq!(
            resolve(&d.join("two")).unwrap(),
            Destination::Replace(d.join("sub/real.csv"))
        );
        write_bytes(&d.join("two"), b"new").unwrap();
        assert_eq!(std::fs::read(d.join("sub/real.csv")).unwrap(), b"new");
        assert!(d.join("two").symlink_metadata().unwrap().is_symlink());
        let mode = std::fs::metadata(d.join("sub/real.csv"))
            .unwrap()
            .permissions();
        assert_eq!(mode.mode() & 0o777, 0o640);
        // a dangling link creates its target
        symlink("sub/new.csv", d.join("dangling")).unwrap();
        write_bytes(&d.join("dangling"), b"x").unwrap();
        assert_eq!(std::fs::read(d.join("sub/new.csv")).unwrap(), b"x");
        // a loop is refused
        symlink("loop", d.join("loop")).unwrap();
        let e = resolve(&d.join("loop")).unwrap_err().to_string();
        assert!(e.contains("too many levels of symbolic links"), "{e}");
        assert_eq!(resolve(Path::new("-")).unwrap(), Destination::Stdout);
        assert_eq!(
            resolve(Path::new("/dev/null")).unwrap(),
            Destination::Direct("/dev/null".into())
        );
        // /dev/null is written, not replaced
        write_bytes(Path::new("/dev/null"), b"gone").unwrap();
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        // no temporary file was left anywhere
        let mut names: Vec<String> = std::fs::read_dir(d.join("sub"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["new.csv", "real.csv"]);
    }

    #[test]
    fn a_large_file_replaces_a_read_only_one_and_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("map.npy");
        std::fs::write(&target, "old").unwrap();
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o444)).unwrap();
        let bytes: Vec<u8> = (0..(5 << 20) + 1u32).map(|i| (i >> 3) as u8).collect();
        let mut f = AtomicFile::create_large(&target).unwrap();
        f.write_all(&bytes).unwrap();
        f.commit().unwrap();
        assert!(std::fs::read(&target).unwrap() == bytes);
        let mode = std::fs::metadata(&target).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o444);
    }

    #[test]
    fn standard_output_is_no_folder() {
        let e = create_folder(Path::new("-")).unwrap_err().to_string();
        assert!(e.starts_with("--out -: this output is a folder"), "{e}");
        assert!(!Path::new("-").exists());
    }
}
