//! Writing a large new file past the kernel's page cache (`O_DIRECT` on Linux): the disk reads
//! the bytes straight from a block-aligned buffer of ours. A map's NPY files are written once
//! and not read back by the run, so caching them buys nothing, and filling the cache is work the
//! CPU would otherwise do beside the engine (fresh pages zeroed, the bytes copied into them,
//! dirty pages written back at the next sync).
//!
//! Where a file system refuses `O_DIRECT`, at open or at a write, the same bytes go
//! through the cache instead, so the file is the same either way.

use std::fs::File;
use std::io::Write;
use std::path::Path;

/// The alignment of buffer addresses, lengths and file offsets in direct writes: a page, which
/// is at least the logical block size of the disks Linux runs on.
const BLOCK: usize = 4096;

/// Bytes gathered before a direct write: large enough that each write keeps the disk busy for a
/// while, small beside a map's tiles.
const STAGE: usize = 4 << 20;

/// A new file being written, directly where the file system allows it. [`DirectFile::finish`]
/// writes the last bytes; dropping it without finishing discards what is staged.
pub struct DirectFile {
    file: File,
    /// Whether `file` has `O_DIRECT` set (else writes go through the page cache).
    direct: bool,
    /// STAGE + BLOCK bytes, of which the STAGE from `start` on are block-aligned.
    buffer: Vec<u8>,
    start: usize,
    /// Staged bytes, from `start` on.
    staged: usize,
}

impl DirectFile {
    /// Creates (or truncates) `path`.
    pub fn create(path: &Path) -> std::io::Result<DirectFile> {
        let (file, direct) = match open_direct(path) {
            Ok(file) => (file, true),
            // EINVAL: the file system does not do direct I/O (tmpfs on older kernels, FUSE).
            Err(e) if e.raw_os_error() == Some(EINVAL) => (File::create(path)?, false),
            Err(e) => return Err(e),
        };
        let buffer = vec![0u8; STAGE + BLOCK];
        let start = (BLOCK - buffer.as_ptr().addr() % BLOCK) % BLOCK;
        Ok(DirectFile {
            file,
            direct,
            buffer,
            start,
            staged: 0,
        })
    }

    /// Whether the bytes so far went past the page cache.
    pub fn is_direct(&self) -> bool {
        self.direct
    }

    /// The file, for syncing what has been written (staged bytes are not yet in it).
    pub fn file(&self) -> &File {
        &self.file
    }

    /// Writes the staged bytes that fill whole blocks (all of them where the file is not
    /// direct) and keeps the rest staged. On an error the bytes that did go out are no longer
    /// staged, so that nothing is written twice.
    fn write_staged(&mut self) -> std::io::Result<()> {
        let upto = if !self.direct {
            self.staged
        } else {
            self.staged / BLOCK * BLOCK
        };
        let mut done = 0;
        let mut result = Ok(());
        while done < upto {
            let bytes = &self.buffer[self.start + done..self.start + upto];
            match self.file.write(bytes) {
                Ok(0) => result = Err(std::io::ErrorKind::WriteZero.into()),
                Ok(k) => done += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                // The file system took the open but not the write: the rest goes through the
                // cache, after the blocks already written.
                Err(e) if self.direct && e.raw_os_error() == Some(EINVAL) => {
                    result = self.through_cache()
                }
                Err(e) => result = Err(e),
            }
            if result.is_err() {
                break;
            }
        }
        let at = self.start;
        self.buffer.copy_within(at + done..at + self.staged, at);
        self.staged -= done;
        result
    }

    /// From here on, writes go through the page cache (`O_DIRECT` cleared on the same
    /// descriptor, which stays where the written bytes end).
    fn through_cache(&mut self) -> std::io::Result<()> {
        set_direct(&self.file, false)?;
        self.direct = false;
        Ok(())
    }

    /// Writes the staged bytes (the last, partial block through the page cache) and returns the
    /// file, holding everything written, for the caller to sync.
    pub fn finish(mut self) -> std::io::Result<File> {
        self.write_staged()?;
        if self.staged > 0 {
            self.through_cache()?;
            self.write_staged()?;
        }
        Ok(self.file)
    }
}

impl Write for DirectFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        // A full stage goes out before any byte is taken: an error then took none.
        if self.staged == STAGE {
            self.write_staged()?;
        }
        let n = bytes.len().min(STAGE - self.staged);
        let at = self.start + self.staged;
        self.buffer[at..at + n].copy_from_slice(&bytes[..n]);
        self.staged += n;
        Ok(n)
    }

    /// Writes the whole blocks staged; a partial last block waits for more bytes or for
    /// [`DirectFile::finish`].
    fn flush(&mut self) -> std::io::Result<()> {
        self.write_staged()
    }
}

#[cfg(target_os = "linux")]
const EINVAL: i32 = rustix::io::Errno::INVAL.raw_os_error();
#[cfg(not(target_os = "linux"))]
const EINVAL: i32 = 22;

#[cfg(target_os = "linux")]
fn open_direct(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(rustix::fs::OFlags::DIRECT.bits() as i32)
        .open(path)
}

/// Sets or clears `O_DIRECT` on an open file.
#[cfg(target_os = "linux")]
fn set_direct(file: &File, on: bool) -> std::io::Result<()> {
    use rustix::fs::{OFlags, fcntl_getfl, fcntl_setfl};
    let mut flags = fcntl_getfl(file)?;
    flags.set(OFlags::DIRECT, on);
    Ok(fcntl_setfl(file, flags)?)
}

/// Elsewhere the file is written through the cache.
#[cfg(not(target_os = "linux"))]
fn open_direct(_: &Path) -> std::io::Result<File> {
    Err(std::io::Error::from_raw_os_error(EINVAL))
}

#[cfg(not(target_os = "linux"))]
fn set_direct(_: &File, _: bool) -> std::io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bytes no two offsets of which repeat in a short period: a block written at the wrong
    /// offset, or twice, shows.
    fn pattern(len: usize) -> Vec<u8> {
        (0..len as u64)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect()
    }

    fn write_in_pieces(file: &mut DirectFile, bytes: &[u8], pieces: &[usize]) {
        let mut at = 0;
        for &len in pieces.iter().cycle() {
            if at == bytes.len() {
                break;
            }
            let end = (at + len).min(bytes.len());
            file.write_all(&bytes[at..end]).unwrap();
            at = end;
        }
    }

    #[test]
    fn the_file_holds_every_byte_in_order() {
        let dir = tempfile::tempdir().unwrap();
        // Lengths around the block and the stage, pieces of odd sizes, a header-sized first.
        for len in [
            0,
            1,
            BLOCK - 1,
            BLOCK,
            STAGE - 128,
            STAGE,
            STAGE + 1,
            2 * STAGE,
            2 * STAGE + 3 * BLOCK + 77,
        ] {
            let path = dir.path().join(format!("f{len}"));
            let bytes = pattern(len);
            let mut file = DirectFile::create(&path).unwrap();
            write_in_pieces(&mut file, &bytes, &[128, 1_000_003, 7, STAGE + 5]);
            file.flush().unwrap();
            file.finish().unwrap().sync_all().unwrap();
            assert_eq!(std::fs::read(&path).unwrap(), bytes, "{len} bytes");
        }
    }

    #[test]
    fn a_refused_direct_write_goes_on_through_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        let bytes = pattern(3 * STAGE + 11);
        let mut file = DirectFile::create(&path).unwrap();
        let direct = file.is_direct();
        // One stage written as it should be, then a stage one byte off the alignment: the
        // kernel refuses a direct write from it (EINVAL), as a file system does that takes
        // O_DIRECT at open but not at write.
        write_in_pieces(&mut file, &bytes[..STAGE], &[STAGE / 3]);
        file.flush().unwrap();
        assert_eq!(file.staged, 0);
        file.start = if file.start > 0 { file.start - 1 } else { 1 };
        write_in_pieces(&mut file, &bytes[STAGE..], &[STAGE / 3, 333_333]);
        // tmpfs takes misaligned direct writes; ext4 and XFS refuse them.
        let refused = open_direct(&dir.path().join("probe")).is_ok_and(|mut probe| {
            let zeros = vec![0u8; 2 * BLOCK];
            let at = (BLOCK - zeros.as_ptr().addr() % BLOCK) % BLOCK + 1;
            let e = probe.write(&zeros[at..at + BLOCK]).err();
            e.and_then(|e| e.raw_os_error()) == Some(EINVAL)
        });
        assert_eq!(file.is_direct(), direct && !refused);
        file.finish().unwrap().sync_all().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn large_writes_skip_the_cache_where_the_file_system_allows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        let file = DirectFile::create(&path).unwrap();
        // Either way the file is right (the tests above); say which way this machine went.
        match open_direct(&dir.path().join("probe")) {
            Ok(_) => assert!(file.is_direct()),
            Err(e) => {
                assert!(!file.is_direct());
                eprintln!("{}: no direct I/O here ({e})", dir.path().display());
            }
        }
    }
}
