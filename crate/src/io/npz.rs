//! NumPy arrays: `.npy` files and `.npz` archives (a zip of `.npy` entries, stored or deflated),
//! the format of the published pipeline's field files (`extract_mesh.npz`).
//!
//! A field file is user input, and a zip says how large its entries are before they are read: a
//! few kilobytes can claim gigabytes (a zip bomb). Everything here is bounded before it is
//! allocated: an entry's declared uncompressed size against [`MAX_ENTRY_BYTES`], inflation
//! against that declared size, an array's shape against the bytes its entry holds; and every
//! buffer is reserved with `try_reserve`, so what still does not fit in memory is a typed
//! [`NpzError`] or [`NpyError`], never an abort.

use std::borrow::Cow;

/// The largest uncompressed entry an archive may declare (1 GiB): per-face fields of 20 million
/// faces as `[F, 3]` float64 take 480 MB.
pub const MAX_ENTRY_BYTES: u64 = 1 << 30;

/// One array: shape and values as f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Dimensions.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub data: Vec<f64>,
}

/// Why a `.npy` array could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NpyError {
    /// The bytes do not start with the npy magic.
    #[error("npy: not an npy file")]
    NotNpy,
    /// A format version other than 1, 2 or 3.
    #[error("npy: unsupported version {0}")]
    Version(u8),
    /// The header length runs past the end of the bytes.
    #[error("npy: truncated header")]
    TruncatedHeader,
    /// The header dictionary is malformed.
    #[error("npy: {0}")]
    Header(String),
    /// The array is stored in Fortran (column-major) order.
    #[error("npy: Fortran order is not supported")]
    FortranOrder,
    /// The element type is not float32 or float64.
    #[error("npy: dtype {0} is not supported (float32 or float64 expected)")]
    Dtype(String),
    /// The data are shorter than the shape needs (or the shape's size overflows).
    #[error("npy: truncated data for shape {shape:?} ({present} bytes present)")]
    TruncatedData {
        /// The shape the header declares.
        shape: Vec<usize>,
        /// Bytes after the header.
        present: usize,
    },
    /// The values do not fit in memory.
    #[error("npy: {values} values could not be allocated")]
    OutOfMemory {
        /// How many f64 values were asked for.
        values: usize,
    },
}

/// Why a `.npz` archive or an array in it could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NpzError {
    /// No end-of-central-directory record: not a zip archive.
    #[error("zip: no end of central directory")]
    NoDirectory,
    /// The central directory is malformed (what is wrong, in words).
    #[error("zip: {0}")]
    Directory(&'static str),
    /// An entry's local header is missing where the directory says it is.
    #[error("zip: entry {entry}: bad local header")]
    LocalHeader {
        /// The entry name.
        entry: String,
    },
    /// An entry's data run past the end of the archive.
    #[error("zip: entry {entry} is truncated")]
    EntryTruncated {
        /// The entry name.
        entry: String,
    },
    /// An entry is compressed with a method other than stored (0) or deflate (8).
    #[error("zip: entry {entry}: compression method {method} is not supported")]
    Method {
        /// The entry name.
        entry: String,
        /// The method number.
        method: u16,
    },
    /// An entry declares more uncompressed bytes than [`MAX_ENTRY_BYTES`].
    #[error(
        "zip: entry {entry} declares {declared} bytes uncompressed, above the limit of {limit}"
    )]
    EntryTooLarge {
        /// The entry name.
        entry: String,
        /// The declared uncompressed size.
        declared: u64,
        /// The limit.
        limit: u64,
    },
    /// Deflated data are corrupt, or inflate to more than the entry declares.
    #[error("zip: entry {entry}: inflate: {message}")]
    Inflate {
        /// The entry name.
        entry: String,
        /// What went wrong.
        message: String,
    },
    /// An entry's declared size, though within the limit, does not fit in memory.
    #[error("zip: entry {entry}: {bytes} bytes could not be allocated")]
    OutOfMemory {
        /// The entry name.
        entry: String,
        /// The declared uncompressed size.
        bytes: u64,
    },
    /// An entry is not a readable `.npy` array.
    #[error("{entry}: {source}")]
    Array {
        /// The entry name.
        entry: String,
        /// What is wrong with the array.
        #[source]
        source: NpyError,
    },
}

/// Reads a `.npy` array of float32 or float64 (C order, either byte order).
pub fn read_npy(bytes: &[u8]) -> Result<Array, NpyError> {
    let (header, body) = split_npy(bytes)?;
    let (dtype, shape) = parse_header(header)?;
    let needed = shape.iter().try_fold(dtype.size(), |n: usize, &d| n.checked_mul(d));
    // The shape is checked against the bytes present before anything is allocated for it.
    let data = needed
        .and_then(|n| body.get(..n))
        .ok_or_else(|| NpyError::TruncatedData { shape: shape.clone(), present: body.len() })?;
    let values = data.len() / dtype.size();
    let mut out = Vec::new();
    out.try_reserve_exact(values).map_err(|_| NpyError::OutOfMemory { values })?;
    match dtype {
        Dtype::F32 { little } => out.extend(data.chunks_exact(4).map(|c| {
            let b = [c[0], c[1], c[2], c[3]];
            f64::from(if little { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) })
        })),
        Dtype::F64 { little } => out.extend(data.chunks_exact(8).map(|c| {
            let b = std::array::from_fn(|i| c[i]);
            if little {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            }
        })),
    }
    Ok(Array { shape, data: out })
}

/// The element types read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dtype {
    F32 { little: bool },
    F64 { little: bool },
}

impl Dtype {
    fn size(self) -> usize {
        match self {
            Dtype::F32 { .. } => 4,
            Dtype::F64 { .. } => 8,
        }
    }
}

/// The header text and the body of an npy file.
fn split_npy(bytes: &[u8]) -> Result<(&str, &[u8]), NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(NpyError::NotNpy);
    }
    let (hlen, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => {
            (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12)
        }
        v => return Err(NpyError::Version(v)),
    };
    // On wasm32 a 32-bit header length can overflow `usize` once the offset is added.
    let end = start
        .checked_add(hlen)
        .filter(|&end| end <= bytes.len())
        .ok_or(NpyError::TruncatedHeader)?;
    let header = std::str::from_utf8(&bytes[start..end])
        .map_err(|_| NpyError::Header("header is not text".into()))?;
    Ok((header, &bytes[end..]))
}

/// The dtype and shape of a header, a Python dict literal:
/// `{'descr': '<f4', 'fortran_order': False, 'shape': (3, 1), }`.
fn parse_header(header: &str) -> Result<(Dtype, Vec<usize>), NpyError> {
    let bad = |m: &str| NpyError::Header(m.to_owned());
    let field = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))? + key.len() + 2;
        Some(header[i..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = field("descr").and_then(|d| d.strip_prefix('\'')).ok_or_else(|| bad("no descr"))?;
    let descr = &descr[..descr.find('\'').ok_or_else(|| bad("bad descr"))?];
    if field("fortran_order").is_some_and(|v| v.starts_with("True")) {
        return Err(NpyError::FortranOrder);
    }
    let shape_txt =
        field("shape").and_then(|s| s.strip_prefix('(')).ok_or_else(|| bad("no shape"))?;
    let shape_txt = &shape_txt[..shape_txt.find(')').ok_or_else(|| bad("bad shape"))?];
    let shape: Vec<usize> = shape_txt
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| bad(&format!("bad shape ({shape_txt})"))))
        .collect::<Result<_, _>>()?;
    let dtype = match descr {
        "<f4" | "=f4" => Dtype::F32 { little: true },
        ">f4" => Dtype::F32 { little: false },
        "<f8" | "=f8" => Dtype::F64 { little: true },
        ">f8" => Dtype::F64 { little: false },
        other => return Err(NpyError::Dtype(other.to_owned())),
    };
    Ok((dtype, shape))
}

/// One entry of a zip's central directory, with its data located and bounds-checked.
#[derive(Clone, Debug)]
struct Entry {
    name: String,
    method: u16,
    /// The compressed data, a range of the archive.
    data: std::ops::Range<usize>,
    /// The uncompressed size the directory declares.
    declared: u64,
}

/// A zip archive of arrays, its directory read; entries are inflated only when asked for.
#[derive(Clone, Debug)]
pub struct NpzArchive<'a> {
    bytes: &'a [u8],
    entries: Vec<Entry>,
}

impl<'a> NpzArchive<'a> {
    /// Reads the central directory of `bytes` (stored or deflated entries, zip64 sizes). Offsets
    /// and sizes come from the file, so every sum of them is checked.
    pub fn open(bytes: &'a [u8]) -> Result<Self, NpzError> {
        let reader = ZipBytes(bytes);
        // End of central directory: last occurrence of its signature.
        let eocd = (0..bytes.len().saturating_sub(21))
            .rev()
            .find(|&i| bytes[i..i + 4] == [0x50, 0x4b, 0x05, 0x06])
            .ok_or(NpzError::NoDirectory)?;
        let n = reader.u16(eocd + 10)?;
        let mut at = reader.u32(eocd + 16)?;
        let mut entries = Vec::new();
        for _ in 0..n {
            let (entry, next) = reader.directory_entry(at)?;
            entries.push(entry);
            at = next;
        }
        Ok(Self { bytes, entries })
    }

    /// The entry names, in directory order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| e.name.as_str())
    }

    /// The uncompressed bytes of entry `name` (`None` when there is none): borrowed when stored,
    /// inflated into a buffer of exactly the declared size when deflated.
    pub fn entry(&self, name: &str) -> Result<Option<Cow<'a, [u8]>>, NpzError> {
        let Some(e) = self.entries.iter().find(|e| e.name == name) else { return Ok(None) };
        let raw = &self.bytes[e.data.clone()];
        match e.method {
            0 => Ok(Some(Cow::Borrowed(raw))),
            8 => inflate(e, raw).map(|data| Some(Cow::Owned(data))),
            method => Err(NpzError::Method { entry: e.name.clone(), method }),
        }
    }

    /// The array stored as `{key}.npy` (`None` when there is none), as `numpy.savez` names them.
    pub fn array(&self, key: &str) -> Result<Option<Array>, NpzError> {
        let entry = format!("{key}.npy");
        let Some(bytes) = self.entry(&entry)? else { return Ok(None) };
        read_npy(&bytes).map(Some).map_err(|source| NpzError::Array { entry, source })
    }
}

/// Inflates a deflated entry into a buffer of its declared size, allocated fallibly: the
/// declared size is first checked against [`MAX_ENTRY_BYTES`], data that would inflate past it
/// are an error (a deflate bomb stops there), and so are data that end short of it. The buffer
/// is reserved, not zeroed, and filled in chunks, so memory in use follows the bytes inflated,
/// not what a header claims.
fn inflate(e: &Entry, raw: &[u8]) -> Result<Vec<u8>, NpzError> {
    use miniz_oxide::inflate::stream::{inflate as inflate_chunk, InflateState};
    use miniz_oxide::{DataFormat, MZFlush, MZStatus};
    if e.declared > MAX_ENTRY_BYTES {
        return Err(NpzError::EntryTooLarge {
            entry: e.name.clone(),
            declared: e.declared,
            limit: MAX_ENTRY_BYTES,
        });
    }
    // At most MAX_ENTRY_BYTES, so the size fits `usize` on every platform.
    let size = e.declared as usize;
    let failed = |message: String| NpzError::Inflate { entry: e.name.clone(), message };
    let mut out = Vec::new();
    out.try_reserve_exact(size)
        .map_err(|_| NpzError::OutOfMemory { entry: e.name.clone(), bytes: e.declared })?;
    let mut state = InflateState::new_boxed(DataFormat::Raw);
    let mut chunk = vec![0u8; 1 << 16];
    let mut input = raw;
    loop {
        let step = inflate_chunk(&mut state, input, &mut chunk, MZFlush::None);
        input = &input[step.bytes_consumed..];
        if out.len() + step.bytes_written > size {
            return Err(failed(format!("more data than the {size} bytes declared")));
        }
        out.extend_from_slice(&chunk[..step.bytes_written]);
        match step.status {
            Ok(MZStatus::StreamEnd) => break,
            Ok(_) if step.bytes_consumed + step.bytes_written > 0 => {}
            Ok(status) => return Err(failed(format!("stalled ({status:?})"))),
            Err(error) => return Err(failed(format!("{error:?}"))),
        }
    }
    // A shorter entry is corrupt (or a header that claims a gigabyte to make the reader reserve
    // one); the CRC alone would not say so, since it is taken over the bytes that are there.
    if out.len() != size {
        return Err(failed(format!("{} bytes of data, {size} declared", out.len())));
    }
    Ok(out)
}

/// Little-endian fields of a zip archive at offsets taken from the file.
#[derive(Clone, Copy)]
struct ZipBytes<'a>(&'a [u8]);

impl ZipBytes<'_> {
    /// `n` bytes at `i`, or the error of a directory that points past the end.
    fn field(&self, i: usize, n: usize) -> Result<&[u8], NpzError> {
        i.checked_add(n).and_then(|end| self.0.get(i..end)).ok_or(NpzError::Directory("truncated"))
    }

    fn u16(&self, i: usize) -> Result<usize, NpzError> {
        self.field(i, 2).map(|b| u16::from_le_bytes([b[0], b[1]]) as usize)
    }

    fn u32(&self, i: usize) -> Result<usize, NpzError> {
        // `usize` has at least 32 bits on every supported platform (wasm32 included).
        self.field(i, 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    }

    fn u64(&self, i: usize) -> Result<u64, NpzError> {
        self.field(i, 8).map(|b| u64::from_le_bytes(std::array::from_fn(|k| b[k])))
    }

    /// The central directory entry at `at` and the offset of the next one.
    fn directory_entry(&self, at: usize) -> Result<(Entry, usize), NpzError> {
        if self.u32(at).ok() != Some(0x0201_4b50) {
            return Err(NpzError::Directory("bad central directory entry"));
        }
        // `at` points at a signature inside the archive, so `at + 46` cannot overflow.
        let method = self.u16(at + 10)? as u16;
        let mut sizes =
            [self.u32(at + 24)? as u64, self.u32(at + 20)? as u64, self.u32(at + 42)? as u64];
        let (nlen, xlen, clen) = (self.u16(at + 28)?, self.u16(at + 30)?, self.u16(at + 32)?);
        let name =
            self.0.get(at + 46..at + 46 + nlen).ok_or(NpzError::Directory("truncated name"))?;
        let name = String::from_utf8_lossy(name).into_owned();
        self.zip64_sizes(at + 46 + nlen, xlen, &mut sizes)?;
        let [declared, compressed, local] = sizes;
        let local = usize::try_from(local)
            .map_err(|_| NpzError::Directory("zip64 offset beyond this platform"))?;
        if self.u32(local).ok() != Some(0x0403_4b50) {
            return Err(NpzError::LocalHeader { entry: name });
        }
        let data_at = local + 30 + self.u16(local + 26)? + self.u16(local + 28)?;
        let end = usize::try_from(compressed)
            .ok()
            .and_then(|c| data_at.checked_add(c))
            .filter(|&end| end <= self.0.len());
        let Some(end) = end else { return Err(NpzError::EntryTruncated { entry: name }) };
        let entry = Entry { name, method, data: data_at..end, declared };
        Ok((entry, at + 46 + nlen + xlen + clen))
    }

    /// Zip64 (numpy writes it for large arrays): uncompressed size, compressed size and local
    /// header offset in the 0x0001 extra field, each present only where the 32-bit field holds
    /// 0xFFFFFFFF.
    fn zip64_sizes(&self, extra: usize, len: usize, sizes: &mut [u64; 3]) -> Result<(), NpzError> {
        let mut x = extra;
        let end = extra + len;
        while x + 4 <= end {
            let (id, field_len) = (self.u16(x)?, self.u16(x + 2)?);
            if id == 1 {
                let mut p = x + 4;
                for cur in sizes.iter_mut() {
                    if *cur == 0xFFFF_FFFF {
                        *cur = self
                            .u64(p)
                            .map_err(|_| NpzError::Directory("truncated zip64 field"))?;
                        p += 8;
                    }
                }
            }
            x += 4 + field_len;
        }
        Ok(())
    }
}

/// Hand-made `.npy` and `.zip` files for tests (here and in [`crate::extract`]).
#[cfg(test)]
pub(crate) mod test_files {
    /// A little-endian float32 npy file of `shape`.
    pub(crate) fn npy(shape: &[usize], data: &[f32]) -> Vec<u8> {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        let shape_txt = if dims.len() == 1 {
            format!("({},)", dims[0])
        } else {
            format!("({})", dims.join(", "))
        };
        let body: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        npy_raw(
            &format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_txt}, }}"),
            &body,
        )
    }

    /// An npy file with a hand-written header (padded as numpy pads it) and raw body bytes.
    pub(crate) fn npy_raw(header_dict: &str, body: &[u8]) -> Vec<u8> {
        let mut header = header_dict.to_owned();
        while !(10 + header.len() + 1).is_multiple_of(64) {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(body);
        out
    }

    /// A stored (uncompressed) zip, as `numpy.savez` writes.
    pub(crate) fn zip_stored(entries: &[(&str, Vec<u8>)]) -> Vec<u8> {
        zip(entries, false)
    }

    /// A zip with every entry stored or deflated (`numpy.savez_compressed`).
    pub(crate) fn zip(entries: &[(&str, Vec<u8>)], deflate: bool) -> Vec<u8> {
        let mut out = Vec::new();
        let mut central = Vec::new();
        for (name, data) in entries {
            let packed =
                if deflate { miniz_oxide::deflate::compress_to_vec(data, 6) } else { data.clone() };
            let method: u16 = if deflate { 8 } else { 0 };
            let off = out.len() as u32;
            let mut local = vec![0x50, 0x4b, 0x03, 0x04, 20, 0, 0, 0];
            local.extend_from_slice(&method.to_le_bytes());
            local.extend_from_slice(&[0; 8]);
            local.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            local.extend_from_slice(&(data.len() as u32).to_le_bytes());
            local.extend_from_slice(&(name.len() as u16).to_le_bytes());
            local.extend_from_slice(&0u16.to_le_bytes());
            out.extend_from_slice(&local);
            out.extend_from_slice(name.as_bytes());
            out.extend_from_slice(&packed);
            let mut c = vec![0x50, 0x4b, 0x01, 0x02, 20, 0, 20, 0, 0, 0];
            c.extend_from_slice(&method.to_le_bytes());
            c.extend_from_slice(&[0; 8]);
            c.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            c.extend_from_slice(&(data.len() as u32).to_le_bytes());
            c.extend_from_slice(&(name.len() as u16).to_le_bytes());
            c.extend_from_slice(&[0; 12]);
            c.extend_from_slice(&off.to_le_bytes());
            c.extend_from_slice(name.as_bytes());
            central.extend_from_slice(&c);
        }
        let cd_off = out.len() as u32;
        out.extend_from_slice(&central);
        let mut e = vec![0x50, 0x4b, 0x05, 0x06, 0, 0, 0, 0];
        e.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        e.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        e.extend_from_slice(&(central.len() as u32).to_le_bytes());
        e.extend_from_slice(&cd_off.to_le_bytes());
        e.extend_from_slice(&[0, 0]);
        out.extend_from_slice(&e);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::test_files::*;
    use super::*;

    /// The offset of the first central directory entry of a zip written by [`zip`].
    fn directory(z: &[u8]) -> usize {
        u32::from_le_bytes(z[z.len() - 6..z.len() - 2].try_into().unwrap()) as usize
    }

    #[test]
    fn arrays_read_from_stored_and_deflated_archives() {
        let cdf = npy(&[2, 1], &[0.25, 0.5]);
        let big_endian = npy_raw(
            "{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }",
            &[&1.5f64.to_be_bytes()[..], &(-2.0f64).to_be_bytes()].concat(),
        );
        for deflate in [false, true] {
            let z = zip(&[("cdf.npy", cdf.clone()), ("w.npy", big_endian.clone())], deflate);
            let archive = NpzArchive::open(&z).unwrap();
            assert_eq!(archive.names().collect::<Vec<_>>(), ["cdf.npy", "w.npy"]);
            assert_eq!(
                archive.array("cdf").unwrap(),
                Some(Array { shape: vec![2, 1], data: vec![0.25, 0.5] })
            );
            assert_eq!(archive.array("w").unwrap().unwrap().data, vec![1.5, -2.0]);
            assert_eq!(archive.array("dcdf").unwrap(), None);
            assert!(matches!(archive.entry("cdf.npy").unwrap(), Some(Cow::Borrowed(_))) != deflate);
        }
    }

    #[test]
    fn zip_bombs_are_typed_errors_before_anything_is_allocated() {
        // A deflated entry whose directory claims 4 GiB uncompressed: refused by its declared
        // size, before a buffer is reserved or a byte inflated.
        let mut z = zip(&[("cdf.npy", npy(&[4], &[0.5; 4]))], true);
        let cd = directory(&z);
        z[cd + 24..cd + 28].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        let e = NpzArchive::open(&z).unwrap().array("cdf").unwrap_err();
        assert_eq!(
            e,
            NpzError::EntryTooLarge {
                entry: "cdf.npy".into(),
                declared: 0xFFFF_FFF0,
                limit: MAX_ENTRY_BYTES
            }
        );
        assert!(
            e.to_string()
                .contains("declares 4294967280 bytes uncompressed, above the limit of 1073741824"),
            "{e}"
        );
        // Zip64: the size in the extra field counts the same way.
        let mut z64 = zip(&[("cdf.npy", npy(&[4], &[0.5; 4]))], true);
        let cd = directory(&z64);
        z64[cd + 24..cd + 28].copy_from_slice(&0xFFFF_FFFFu32.to_le_bytes());
        let mut extra = vec![1, 0, 8, 0];
        extra.extend_from_slice(&(6u64 << 30).to_le_bytes());
        let name_end = cd + 46 + "cdf.npy".len();
        z64[cd + 30..cd + 32].copy_from_slice(&(extra.len() as u16).to_le_bytes());
        z64.splice(name_end..name_end, extra.iter().copied());
        let e = NpzArchive::open(&z64).unwrap().entry("cdf.npy").unwrap_err();
        assert!(
            matches!(e, NpzError::EntryTooLarge { declared, .. } if declared == 6 << 30),
            "{e}"
        );
        // A megabyte of zeros that claims 100 bytes stops inflating at 100.
        let bomb = zip(&[("cdf.npy", vec![0u8; 1 << 20])], true);
        let mut small = bomb.clone();
        let cd = directory(&small);
        small[cd + 24..cd + 28].copy_from_slice(&100u32.to_le_bytes());
        let e = NpzArchive::open(&small).unwrap().entry("cdf.npy").unwrap_err();
        assert!(
            matches!(&e, NpzError::Inflate { entry, message } if entry == "cdf.npy" && message.contains("100 bytes declared")),
            "{e}"
        );
        // And an entry that claims a gigabyte but holds 16 bytes is corrupt, found without
        // touching the gigabyte (the buffer is reserved, then filled as data inflate).
        let mut claims = zip(&[("cdf.npy", npy(&[4], &[0.5; 4]))], true);
        let cd = directory(&claims);
        claims[cd + 24..cd + 28].copy_from_slice(&(1u32 << 30).to_le_bytes());
        let e = NpzArchive::open(&claims).unwrap().entry("cdf.npy").unwrap_err();
        assert!(
            matches!(&e, NpzError::Inflate { message, .. } if message.ends_with("bytes of data, 1073741824 declared")),
            "{e}"
        );
        // A header whose shape claims more than its entry holds is refused before the values
        // are allocated.
        let claims =
            npy_raw("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000,), }", &[0; 16]);
        let e =
            NpzArchive::open(&zip(&[("cdf.npy", claims)], true)).unwrap().array("cdf").unwrap_err();
        assert_eq!(
            e,
            NpzError::Array {
                entry: "cdf.npy".into(),
                source: NpyError::TruncatedData { shape: vec![1_000_000_000], present: 16 }
            }
        );
    }

    #[test]
    fn broken_npy_headers_are_errors_not_panics() {
        let ok = npy_raw("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", &[0; 8]);
        assert_eq!(read_npy(&ok).unwrap().shape, vec![2]);
        let header = |m: &str| NpyError::Header(m.to_owned());
        for (dict, why) in [
            ("{'descr': '<f4', 'fortran_order': False, 'shape': ), }", header("no shape")),
            ("{'descr': '<f4', 'fortran_order': False, 'shape': é), }", header("no shape")),
            ("{'descr': '<f4', 'fortran_order': False, 'shape' (2,), }", header("no shape")),
            ("{'descr': <f4, 'shape': (2,), }", header("no descr")),
            ("{'descr': '<f4', 'shape': (2, x), }", header("bad shape (2, x)")),
            ("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", NpyError::FortranOrder),
            // 2^40 × 2^40 × 4 bytes overflows: the size check must not wrap round to a small number.
            (
                "{'descr': '<f4', 'shape': (1099511627776, 1099511627776, 16777216), }",
                NpyError::TruncatedData { shape: vec![1 << 40, 1 << 40, 1 << 24], present: 8 },
            ),
            (
                "{'descr': '<f4', 'shape': (3,), }",
                NpyError::TruncatedData { shape: vec![3], present: 8 },
            ),
            ("{'descr': '<i8', 'shape': (1,), }", NpyError::Dtype("<i8".into())),
        ] {
            assert_eq!(read_npy(&npy_raw(dict, &[0; 8])), Err(why), "{dict}");
        }
        assert_eq!(read_npy(b"\x93NUMPY\x04\x00\x00\x00"), Err(NpyError::Version(4)));
        assert_eq!(read_npy(b"PK\x03\x04"), Err(NpyError::NotNpy));
        // Version 2 with a header length past the end (and past usize on wasm32 once offset).
        let mut v2 = b"\x93NUMPY\x02\x00\xff\xff\xff\xff".to_vec();
        v2.extend_from_slice(b"{'descr'");
        assert_eq!(read_npy(&v2), Err(NpyError::TruncatedHeader));
    }

    #[test]
    fn broken_zip_directories_are_errors_not_panics() {
        let good = zip_stored(&[("cdf.npy", npy(&[2], &[0.5, 0.5]))]);
        assert_eq!(NpzArchive::open(&good).unwrap().names().count(), 1);
        let cd = good.len() - 22 - (46 + 7);
        let patched = |at: usize, bytes: &[u8]| {
            let mut z = good.clone();
            z[at..at + bytes.len()].copy_from_slice(bytes);
            z
        };
        let entry = || "cdf.npy".to_owned();
        for (z, why) in [
            // Central directory offset past the end.
            (
                patched(good.len() - 6, &0xFFFF_FFF0u32.to_le_bytes()),
                NpzError::Directory("bad central directory entry"),
            ),
            // Local header offset past the end.
            (
                patched(cd + 42, &0x7FFF_FFFFu32.to_le_bytes()),
                NpzError::LocalHeader { entry: entry() },
            ),
            // Compressed size far past the end.
            (
                patched(cd + 20, &0xFFFF_FFF0u32.to_le_bytes()),
                NpzError::EntryTruncated { entry: entry() },
            ),
            // Zip64 markers with no zip64 field to read them from: sizes stay as declared.
            (
                patched(cd + 20, &0xFFFF_FFFFu32.to_le_bytes()),
                NpzError::EntryTruncated { entry: entry() },
            ),
            (good[..good.len() - 30].to_vec(), NpzError::NoDirectory),
        ] {
            assert_eq!(NpzArchive::open(&z).unwrap_err(), why);
        }
        // An unknown compression method is found when the entry is read.
        let z = patched(cd + 10, &[12, 0]);
        assert_eq!(
            NpzArchive::open(&z).unwrap().entry("cdf.npy"),
            Err(NpzError::Method { entry: entry(), method: 12 })
        );
        assert_eq!(
            NpzError::Method { entry: entry(), method: 12 }.to_string(),
            "zip: entry cdf.npy: compression method 12 is not supported"
        );
    }
}
