//! Streaming NPY (format 1.0) writer: the header up front, then values appended tile after tile,
//! so a map never has to fit in memory. Files are read back with `npyz` in the tests.

use super::atomic::AtomicFile;
use crate::error::{Error, Result};
use crate::values::Precision;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The NPY 1.0 header of a little-endian C-order array.
pub fn header(precision: Precision, shape: &[u64]) -> Vec<u8> {
    let descr = match precision {
        Precision::F32 => "<f4",
        Precision::F64 => "<f8",
    };
    let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // magic (6) + version (2) + header length (2) + dict + '\n', padded to a multiple of 64.
    let total = (10 + dict.len() + 1).div_ceil(64) * 64;
    dict.push_str(&" ".repeat(total - 10 - dict.len() - 1));
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

// The NPY files say little-endian ('<f4', '<f8') and the values are written as they lie in memory.
const _: () = assert!(
    cfg!(target_endian = "little"),
    "drmap writes NPY on little-endian machines"
);

/// Arrays of this many bytes or more are written past the page cache
/// ([`AtomicFile::create_large`]); smaller ones, written in milliseconds either way, take the
/// ordinary path.
const LARGE: u64 = 8 << 20;

/// An NPY file being written atomically, values appended in C order.
pub struct NpyStream {
    file: AtomicFile,
    path: PathBuf,
    expected: u64,
    written: u64,
}

impl NpyStream {
    /// Starts `path` for an array of `shape`.
    pub fn create(path: &Path, precision: Precision, shape: &[u64]) -> Result<NpyStream> {
        let expected: u64 = shape.iter().product();
        let mut file = if expected * precision.bytes() as u64 >= LARGE {
            AtomicFile::create_large(path)?
        } else {
            AtomicFile::create(path)?
        };
        file.write_all(&header(precision, shape))
            .map_err(|e| Error::io(path, e))?;
        Ok(NpyStream {
            file,
            path: path.to_path_buf(),
            expected,
            written: 0,
        })
    }

    /// Appends f32 values.
    pub fn append_f32(&mut self, values: &[f32]) -> Result<()> {
        self.written += values.len() as u64;
        self.file
            .write_all(bytemuck::cast_slice(values))
            .map_err(|e| Error::io(&self.path, e))
    }

    /// Appends f64 values.
    pub fn append_f64(&mut self, values: &[f64]) -> Result<()> {
        self.written += values.len() as u64;
        self.file
            .write_all(bytemuck::cast_slice(values))
            .map_err(|e| Error::io(&self.path, e))
    }

    /// Sends the values appended so far to the disk ([`AtomicFile::sync_so_far`]).
    pub fn sync_so_far(&mut self) -> Result<()> {
        self.file.sync_so_far()
    }

    /// Checks the count and renames the file into place.
    pub fn commit(self) -> Result<()> {
        if self.written != self.expected {
            return Err(Error::io(
                &self.path,
                std::io::Error::other(format!(
                    "{} values written, the shape holds {}",
                    self.written, self.expected
                )),
            ));
        }
        self.file.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npyz_reads_what_we_write() {
        let dir = tempfile::tempdir().unwrap();
        for (precision, shape) in [
            (Precision::F32, vec![4u64, 6]),
            (Precision::F64, vec![24]),
            (Precision::F32, vec![2, 3, 4]),
        ] {
            let path = dir.path().join("a.npy");
            let mut s = NpyStream::create(&path, precision, &shape).unwrap();
            let values: Vec<f64> = (0..24).map(|i| i as f64 * 0.5 - 3.0).collect();
            match precision {
                Precision::F32 => {
                    let v: Vec<f32> = values.iter().map(|&x| x as f32).collect();
                    s.append_f32(&v[..10]).unwrap();
                    s.append_f32(&v[10..]).unwrap();
                }
                Precision::F64 => s.append_f64(&values).unwrap(),
            }
            s.commit().unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!((bytes.len() - 24 * precision.bytes()) % 64, 0);
            let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
            assert_eq!(npy.shape(), &shape[..]);
            let got: Vec<f64> = match precision {
                Precision::F32 => npy
                    .into_vec::<f32>()
                    .unwrap()
                    .into_iter()
                    .map(f64::from)
                    .collect(),
                Precision::F64 => npy.into_vec::<f64>().unwrap(),
            };
            assert_eq!(got, values);
        }
        // Past LARGE bytes the file goes to the disk another way: read back all the same.
        let path = dir.path().join("large.npy");
        let len = (LARGE / 4 + 3) as usize;
        let values: Vec<f32> = (0..len).map(|i| i as f32 * 0.25).collect();
        let mut s = NpyStream::create(&path, Precision::F32, &[len as u64]).unwrap();
        for part in values.chunks(1 << 19) {
            s.append_f32(part).unwrap();
            s.sync_so_far().unwrap();
        }
        s.commit().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), &[len as u64]);
        assert!(npy.into_vec::<f32>().unwrap() == values);
        let path = dir.path().join("short.npy");
        let mut s = NpyStream::create(&path, Precision::F64, &[5]).unwrap();
        s.append_f64(&[1.0]).unwrap();
        assert!(s.commit().is_err());
        assert!(!path.exists());
    }
}
