//! Reading numeric arrays from MATLAB level-5 MAT-files (the format of DiLiGenT's ground truth,
//! `Normal_gt.mat`), following MathWorks' "MAT-File Format" specification (level 5, R2018).
//!
//! Layout: a 128-byte header (text, subsystem offset, version, and the endian indicator `IM` for
//! little-endian files), then data elements, each a tag `(type: u32, size: u32)` followed by
//! `size` bytes padded to 8 — or, in the *small element* form, `size` in the upper 16 bits of
//! the first word and up to 4 bytes of data in the second. A `miCOMPRESSED` element holds one
//! zlib-compressed element. A `miMATRIX` element holds array flags (class, complex, logical),
//! dimensions, the name, and the real part in any numeric storage type (MATLAB stores doubles
//! as smaller integers when that is exact).
//!
//! Only what reference data needs is read: real numeric and logical arrays of little-endian
//! files; values are widened to f64 and kept in MATLAB's column-major order. Cell, struct,
//! char, sparse and complex arrays are listed by name but carry no values.

use std::path::Path;

use crate::error::{Error, Result};

/// One array of a MAT-file.
#[derive(Debug, Clone, PartialEq)]
pub struct MatArray {
    /// The variable's name.
    pub name: String,
    /// MATLAB dimensions (at least two).
    pub dims: Vec<usize>,
    /// Values in column-major order (first index fastest); empty for unsupported classes.
    pub values: Vec<f64>,
    /// Whether the class is a real numeric or logical one (so `values` holds the data).
    pub numeric: bool,
}

impl MatArray {
    /// The value at a zero-based multi-index (column-major, as MATLAB stores it).
    pub fn at(&self, index: &[usize]) -> f64 {
        assert_eq!(index.len(), self.dims.len(), "index rank");
        let mut offset = 0;
        let mut stride = 1;
        for (i, d) in index.iter().zip(&self.dims) {
            assert!(i < d, "index {index:?} outside {:?}", self.dims);
            offset += i * stride;
            stride *= d;
        }
        self.values[offset]
    }
}

const HEADER_BYTES: usize = 128;
const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
/// Array classes mxDOUBLE_CLASS (6) … mxUINT64_CLASS (15) are numeric.
const NUMERIC_CLASSES: std::ops::RangeInclusive<u32> = 6..=15;
const FLAG_COMPLEX: u32 = 0x0800;
const FLAG_LOGICAL: u32 = 0x0200;

/// Every top-level array of the MAT-file at `path`.
pub fn read_arrays(path: &Path) -> Result<Vec<MatArray>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes).map_err(|message| Error::Format {
        path: path.to_owned(),
        message,
    })
}

/// The numeric array `name` of the MAT-file at `path`, with the dimensions `expected_dims`
/// (any size where an entry is `None`).
pub fn read_array(path: &Path, name: &str, expected_dims: &[Option<usize>]) -> Result<MatArray> {
    let format_error = |message: String| Error::Format {
        path: path.to_owned(),
        message,
    };
    let arrays = read_arrays(path)?;
    let names: Vec<&str> = arrays.iter().map(|a| a.name.as_str()).collect();
    let array = arrays
        .iter()
        .find(|a| a.name == name)
        .ok_or_else(|| format_error(format!("has no variable `{name}` (it holds {names:?})")))?;
    if !array.numeric {
        return Err(format_error(format!(
            "variable `{name}` is not a real numeric array"
        )));
    }
    let fits = array.dims.len() == expected_dims.len()
        && array
            .dims
            .iter()
            .zip(expected_dims)
            .all(|(d, e)| e.is_none_or(|e| e == *d));
    if !fits {
        let expected: Vec<String> = expected_dims
            .iter()
            .map(|e| e.map_or("any".to_string(), |e| e.to_string()))
            .collect();
        return Err(format_error(format!(
            "variable `{name}` is {:?}, expected [{}]",
            array.dims,
            expected.join(", ")
        )));
    }
    Ok(array.clone())
}

fn parse(bytes: &[u8]) -> std::result::Result<Vec<MatArray>, String> {
    if bytes.len() < HEADER_BYTES || !bytes.starts_with(b"MATLAB 5.0 MAT-file") {
        return Err("is not a MATLAB level-5 MAT-file (no `MATLAB 5.0 MAT-file` header)".into());
    }
    match &bytes[126..128] {
        b"IM" => {}
        b"MI" => return Err("is a big-endian MAT-file; only little-endian files are read".into()),
        _ => return Err("has no endian indicator at bytes 126–127 of the header".into()),
    }
    let mut arrays = Vec::new();
    let mut reader = Elements::new(&bytes[HEADER_BYTES..]);
    while let Some((kind, data)) = reader.next_element()? {
        match kind {
            MI_MATRIX => arrays.push(parse_matrix(data)?),
            MI_COMPRESSED => {
                let inflated = miniz_oxide::inflate::decompress_to_vec_zlib(data)
                    .map_err(|e| format!("a compressed element does not inflate: {e:?}"))?;
                let mut inner = Elements::new(&inflated);
                while let Some((kind, data)) = inner.next_element()? {
                    if kind == MI_MATRIX {
                        arrays.push(parse_matrix(data)?);
                    }
                }
            }
            _ => {} // Other top-level elements (e.g. subsystem data) are not arrays.
        }
    }
    Ok(arrays)
}

/// Iterates over the data elements of a byte range.
struct Elements<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Elements<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Elements { bytes, at: 0 }
    }

    fn word(&self, at: usize) -> std::result::Result<u32, String> {
        self.bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
            .ok_or_else(|| format!("is truncated at byte {at} of an element"))
    }

    /// `(type, data)` of the next element, `None` at the end.
    fn next_element(&mut self) -> std::result::Result<Option<(u32, &'a [u8])>, String> {
        if self.at + 8 > self.bytes.len() {
            return Ok(None);
        }
        let first = self.word(self.at)?;
        if first >> 16 != 0 {
            // Small element: size in the upper half, up to 4 bytes of data in the second word.
            let (kind, size) = (first & 0xffff, (first >> 16) as usize);
            if size > 4 {
                return Err(format!("has a small element of {size} bytes (at most 4)"));
            }
            let data = &self.bytes[self.at + 4..self.at + 4 + size];
            self.at += 8;
            return Ok(Some((kind, data)));
        }
        let size = self.word(self.at + 4)? as usize;
        let start = self.at + 8;
        let data = self.bytes.get(start..start + size).ok_or_else(|| {
            format!(
                "is truncated: an element of {size} bytes at byte {start} runs past the end ({})",
                self.bytes.len()
            )
        })?;
        // Compressed elements are not padded; all others are padded to 8 bytes.
        let padded = if first == MI_COMPRESSED {
            size
        } else {
            size.div_ceil(8) * 8
        };
        self.at = start + padded;
        Ok(Some((first, data)))
    }
}

fn parse_matrix(data: &[u8]) -> std::result::Result<MatArray, String> {
    let mut parts = Elements::new(data);
    let mut next = |what: &str| {
        parts
            .next_element()?
            .ok_or_else(|| format!("has an array without its {what}"))
    };
    let (_, flags) = next("flags")?;
    let flags = flags
        .get(..4)
        .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
        .ok_or("has an array with short flags")?;
    let class = flags & 0xff;
    let (dims_kind, dims) = next("dimensions")?;
    if dims_kind != MI_INT32 {
        return Err(format!(
            "has array dimensions of type {dims_kind}, not miINT32"
        ));
    }
    let dims: Vec<usize> = dims
        .chunks_exact(4)
        .map(|b| i32::from_le_bytes(b.try_into().expect("4 bytes")).max(0) as usize)
        .collect();
    let (_, name) = next("name")?;
    let name = String::from_utf8_lossy(name).into_owned();
    let numeric = (NUMERIC_CLASSES.contains(&class) || flags & FLAG_LOGICAL != 0)
        && flags & FLAG_COMPLEX == 0;
    let mut values = Vec::new();
    if numeric {
        let (kind, real) = next("real part")?;
        values = widen(kind, real).ok_or_else(|| {
            format!("array `{name}` stores its values in unsupported type {kind}")
        })?;
        let count: usize = dims.iter().product();
        if values.len() != count {
            return Err(format!(
                "array `{name}` has {} values for dimensions {dims:?}",
                values.len()
            ));
        }
    }
    Ok(MatArray {
        name,
        dims,
        values,
        numeric,
    })
}

/// The values of a numeric element as f64; `None` for a non-numeric type.
fn widen(kind: u32, bytes: &[u8]) -> Option<Vec<f64>> {
    fn each<const N: usize>(bytes: &[u8], f: impl Fn([u8; N]) -> f64) -> Vec<f64> {
        bytes
            .chunks_exact(N)
            .map(|b| f(b.try_into().expect("chunk")))
            .collect()
    }
    Some(match kind {
        MI_INT8 => each(bytes, |b: [u8; 1]| i8::from_le_bytes(b) as f64),
        MI_UINT8 => each(bytes, |b: [u8; 1]| b[0] as f64),
        MI_INT16 => each(bytes, |b| i16::from_le_bytes(b) as f64),
        MI_UINT16 => each(bytes, |b| u16::from_le_bytes(b) as f64),
        MI_INT32 => each(bytes, |b| i32::from_le_bytes(b) as f64),
        MI_UINT32 => each(bytes, |b| u32::from_le_bytes(b) as f64),
        MI_INT64 => each(bytes, |b| i64::from_le_bytes(b) as f64),
        MI_UINT64 => each(bytes, |b| u64::from_le_bytes(b) as f64),
        MI_SINGLE => each(bytes, |b| f32::from_le_bytes(b) as f64),
        MI_DOUBLE => each(bytes, f64::from_le_bytes),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An element with its tag, padded to 8 bytes.
    fn element(kind: u32, data: &[u8]) -> Vec<u8> {
        let mut out = kind.to_le_bytes().to_vec();
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(data);
        out.resize(out.len().div_ceil(8) * 8, 0);
        out
    }

    fn matrix(name: &str, class: u32, dims: &[i32], real: Vec<u8>) -> Vec<u8> {
        let mut body = element(MI_UINT32, &[class.to_le_bytes(), [0; 4]].concat());
        body.extend(element(
            MI_INT32,
            &dims
                .iter()
                .flat_map(|d| d.to_le_bytes())
                .collect::<Vec<_>>(),
        ));
        body.extend(element(MI_INT8, name.as_bytes()));
        body.extend(real);
        element(MI_MATRIX, &body)
    }

    fn file(elements: &[Vec<u8>]) -> Vec<u8> {
        let mut header = b"MATLAB 5.0 MAT-file, test".to_vec();
        header.resize(124, b' ');
        header.extend([0x00, 0x01, b'I', b'M']);
        header.extend(elements.concat());
        header
    }

    #[test]
    fn reads_doubles_column_major_small_elements_and_compressed_uint8() {
        // A 2×3 double array: MATLAB order is column-major, so at([1, 2]) is the 6th value.
        let doubles: Vec<u8> = [1.5f64, -2.0, 3.0, 4.0, 5.0, 6.25]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let plain = matrix("A", 6, &[2, 3], element(MI_DOUBLE, &doubles));
        // A 1×3 double array stored as uint8 in a small element, inside a compressed element.
        let small = [MI_UINT8 | (3 << 16)]
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .chain([7, 8, 9, 0])
            .collect();
        let packed = matrix("b_small", 6, &[1, 3], small);
        let compressed = miniz_oxide::deflate::compress_to_vec_zlib(&packed, 6);
        let mut wrapped = MI_COMPRESSED.to_le_bytes().to_vec();
        wrapped.extend((compressed.len() as u32).to_le_bytes());
        wrapped.extend(&compressed);
        let arrays = parse(&file(&[plain, wrapped])).unwrap();
        assert_eq!(arrays.len(), 2);
        assert_eq!(arrays[0].name, "A");
        assert_eq!(arrays[0].dims, vec![2, 3]);
        assert_eq!(arrays[0].at(&[1, 0]), -2.0);
        assert_eq!(arrays[0].at(&[0, 1]), 3.0);
        assert_eq!(arrays[0].at(&[1, 2]), 6.25);
        assert_eq!(arrays[1].name, "b_small");
        assert_eq!(arrays[1].values, vec![7.0, 8.0, 9.0]);
    }

    #[test]
    fn names_what_is_wrong() {
        let err = parse(b"not a mat file").unwrap_err();
        assert!(err.contains("MATLAB level-5"), "{err}");
        let mut big = file(&[]);
        big[126..128].copy_from_slice(b"MI");
        assert!(parse(&big).unwrap_err().contains("big-endian"));
        let doubles: Vec<u8> = [1.0f64, 2.0].iter().flat_map(|v| v.to_le_bytes()).collect();
        let mut bytes = file(&[matrix("A", 6, &[1, 3], element(MI_DOUBLE, &doubles))]);
        assert!(parse(&bytes)
            .unwrap_err()
            .contains("2 values for dimensions [1, 3]"));
        bytes.truncate(bytes.len() - 20);
        assert!(parse(&bytes).unwrap_err().contains("truncated"));
    }

    #[test]
    fn read_array_checks_name_and_dimensions() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.mat");
        let doubles: Vec<u8> = [1.0f64, 2.0, 3.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        std::fs::write(
            &path,
            file(&[matrix("N", 6, &[1, 3], element(MI_DOUBLE, &doubles))]),
        )
        .unwrap();
        assert_eq!(
            read_array(&path, "N", &[Some(1), None])
                .unwrap()
                .values
                .len(),
            3
        );
        let missing = read_array(&path, "M", &[None, None])
            .unwrap_err()
            .to_string();
        assert!(
            missing.contains("x.mat") && missing.contains("no variable `M`"),
            "{missing}"
        );
        let shape = read_array(&path, "N", &[Some(3), Some(1)])
            .unwrap_err()
            .to_string();
        assert!(shape.contains("[1, 3], expected [3, 1]"), "{shape}");
    }
}
