//! Reading numpy `.npy` arrays (the format of the RobustPhotometricStereo bunny images and
//! ground truth), following numpy's "NEP 1 — A simple file format for NumPy arrays".
//!
//! Layout: the magic `\x93NUMPY`, a major/minor version, a little-endian header length (u16 in
//! version 1, u32 in versions 2 and 3), then a Python dict literal with `descr` (dtype),
//! `fortran_order` and `shape`, then the raw data. Little-endian float (`<f4`, `<f8`) and
//! unsigned 8/16-bit (`|u1`, `<u2`) arrays in C order are read, widened to f64, row-major
//! (last index fastest).

use std::path::Path;

use crate::error::{Error, Result};

/// A row-major (C-order) array of an `.npy` file.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// Array dimensions, C order.
    pub shape: Vec<usize>,
    /// The values, converted to f64, C order.
    pub values: Vec<f64>,
}

/// Reads the `.npy` file at `path`.
pub fn read(path: &Path) -> Result<NpyArray> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes).map_err(|message| Error::Format {
        path: path.to_owned(),
        message,
    })
}

fn parse(bytes: &[u8]) -> std::result::Result<NpyArray, String> {
    if !bytes.starts_with(b"\x93NUMPY") || bytes.len() < 10 {
        return Err("is not a numpy .npy file (no \\x93NUMPY magic)".into());
    }
    let (header_len, header_start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize,
            12,
        ),
        major => return Err(format!("has unsupported .npy version {major}")),
    };
    let header = bytes
        .get(header_start..header_start + header_len)
        .ok_or("is truncated inside its header")?;
    let header = std::str::from_utf8(header).map_err(|_| "has a header that is not text")?;
    let field = |key: &str| -> std::result::Result<&str, String> {
        let at = header
            .find(&format!("'{key}':"))
            .ok_or_else(|| format!("has no `{key}` in its header {header:?}"))?;
        Ok(header[at + key.len() + 3..].trim_start())
    };
    if field("fortran_order")?.starts_with("True") {
        return Err("is in Fortran order; only C-order arrays are read".into());
    }
    let descr = field("descr")?;
    let descr = descr
        .strip_prefix('\'')
        .and_then(|d| d.split('\'').next())
        .ok_or("has an unquoted `descr`")?;
    let shape_text = field("shape")?;
    let shape_text = shape_text
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("has a `shape` that is not a tuple")?;
    let shape = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("has shape entry `{s}`"))
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let data = &bytes[header_start + header_len..];
    let values: Vec<f64> = match descr {
        "<f8" => data
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect(),
        "<f4" => data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
            .collect(),
        "|u1" => data.iter().map(|&b| b as f64).collect(),
        "<u2" => data
            .chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]) as f64)
            .collect(),
        other => {
            return Err(format!(
                "has dtype `{other}`; expected <f8, <f4, |u1 or <u2"
            ))
        }
    };
    let count: usize = shape.iter().product();
    if values.len() != count {
        return Err(format!("holds {} values for shape {shape:?}", values.len()));
    }
    Ok(NpyArray { shape, values })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((header.len() as u16).to_le_bytes());
        out.extend(header.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn reads_c_order_doubles_and_bytes() {
        let data: Vec<u8> = [0.5f64, -1.0, 2.0, 3.0, 4.0, 5.5]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let array = parse(&npy("<f8", "(2, 3)", &data)).unwrap();
        assert_eq!(array.shape, vec![2, 3]);
        assert_eq!(array.values[4], 4.0);
        let bytes = parse(&npy("|u1", "(3,)", &[1, 2, 255])).unwrap();
        assert_eq!(
            (bytes.shape, bytes.values),
            (vec![3], vec![1.0, 2.0, 255.0])
        );
    }

    #[test]
    fn names_what_is_wrong() {
        assert!(parse(b"PK\x03\x04zip").unwrap_err().contains("magic"));
        let err = parse(&npy("<i8", "(1,)", &[0; 8])).unwrap_err();
        assert!(err.contains("`<i8`"), "{err}");
        let err = parse(&npy("<f8", "(2,)", &[0; 8])).unwrap_err();
        assert!(err.contains("1 values for shape [2]"), "{err}");
    }
}
