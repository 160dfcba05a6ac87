//! The numbers results are made of, shared by the engines that compute them and the writers
//! that store them: a precision, and a quantity-major block of values.

/// Floating-point precision of a computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// 32-bit floats.
    F32,
    /// 64-bit floats.
    F64,
}

impl Precision {
    /// `f32` or `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// Bytes per value.
    pub fn bytes(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}

/// The values of a run of `len` configurations for several quantities, quantity-major: quantity
/// `q`'s values are `[q * len .. (q + 1) * len]`. What a backend hands over for each tile and
/// what a map writer appends.
#[derive(Debug, Clone, Copy)]
pub enum Block<'a> {
    /// Computed in f32.
    F32(&'a [f32]),
    /// Computed in f64.
    F64(&'a [f64]),
}

impl Block<'_> {
    /// Value `c` of quantity `q` as f64, for a tile of `len` configurations.
    pub fn get(&self, q: usize, len: usize, c: usize) -> f64 {
        match self {
            Block::F32(v) => v[q * len + c] as f64,
            Block::F64(v) => v[q * len + c],
        }
    }
}

impl Block<'_> {
    /// Number of values, all quantities together.
    pub fn total(&self) -> usize {
        match self {
            Block::F32(v) => v.len(),
            Block::F64(v) => v.len(),
        }
    }

    /// The precision of the values.
    pub fn precision(&self) -> Precision {
        match self {
            Block::F32(_) => Precision::F32,
            Block::F64(_) => Precision::F64,
        }
    }

    /// An owned copy (for handing a block to another thread).
    pub fn to_owned(&self) -> OwnedBlock {
        match self {
            Block::F32(v) => OwnedBlock::F32(v.to_vec()),
            Block::F64(v) => OwnedBlock::F64(v.to_vec()),
        }
    }
}

impl Block<'_> {
    /// Copies the values into `into`, reusing its allocation where the precision agrees.
    pub fn copy_into(&self, into: &mut OwnedBlock) {
        match (self, into) {
            (Block::F32(v), OwnedBlock::F32(o)) => {
                o.clear();
                o.extend_from_slice(v);
            }
            (Block::F64(v), OwnedBlock::F64(o)) => {
                o.clear();
                o.extend_from_slice(v);
            }
            (_, into) => *into = self.to_owned(),
        }
    }
}

/// An owned [`Block`].
#[derive(Debug, Clone, PartialEq)]
pub enum OwnedBlock {
    /// f32 values.
    F32(Vec<f32>),
    /// f64 values.
    F64(Vec<f64>),
}

impl OwnedBlock {
    /// The borrowed view.
    pub fn as_block(&self) -> Block<'_> {
        match self {
            OwnedBlock::F32(v) => Block::F32(v),
            OwnedBlock::F64(v) => Block::F64(v),
        }
    }

    /// An empty block of the same precision.
    fn empty_like(&self) -> OwnedBlock {
        match self {
            OwnedBlock::F32(_) => OwnedBlock::F32(Vec::new()),
            OwnedBlock::F64(_) => OwnedBlock::F64(Vec::new()),
        }
    }
}

/// The values of one tile as a backend hands them to its sink: borrowed where they lie (a GPU's
/// mapped results, unmapped after the sink returns), or in the backend's own buffer, which a
/// sink that sends the values elsewhere may keep instead of copying them.
#[derive(Debug)]
pub enum TileData<'a> {
    /// Values the sink may only read.
    Borrowed(Block<'a>),
    /// The backend's buffer: the sink may take it, leaving another in its place, which the
    /// backend fills next (any precision, any length: the backend sizes it).
    Lent(&'a mut OwnedBlock),
}

impl TileData<'_> {
    /// The values.
    pub fn block(&self) -> Block<'_> {
        match self {
            TileData::Borrowed(block) => *block,
            TileData::Lent(owned) => owned.as_block(),
        }
    }

    /// Value `c` of quantity `q` as f64, for a tile of `len` configurations.
    pub fn get(&self, q: usize, len: usize, c: usize) -> f64 {
        self.block().get(q, len, c)
    }

    /// The values as a block of their own: the backend's buffer itself where it was lent
    /// (`spare`, or an empty block, goes back in its place), else a copy, into `spare`'s
    /// allocation where there is one.
    pub fn into_owned(self, spare: Option<OwnedBlock>) -> OwnedBlock {
        match (self, spare) {
            (TileData::Lent(owned), spare) => {
                let spare = spare.unwrap_or_else(|| owned.empty_like());
                std::mem::replace(owned, spare)
            }
            (TileData::Borrowed(block), Some(mut spare)) => {
                block.copy_into(&mut spare);
                spare
            }
            (TileData::Borrowed(block), None) => block.to_owned(),
        }
    }
}

/// Which backend computed a run of flat indices `[from, to)`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TileSource {
    /// `gpu`, `cpu`, ….
    pub backend: String,
    /// The adapter or CPU.
    pub adapter: String,
    /// First flat index.
    pub from: u64,
    /// One past the last.
    pub to: u64,
}
