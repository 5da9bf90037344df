//! 3MF (3D Manufacturing Format core specification 1.3, 3MF Consortium): an OPC package — a zip
//! (PKWARE APPNOTE 6.3) of `[Content_Types].xml`, `_rels/.rels` and the model part
//! `3D/3dmodel.model` — holding one mesh object in millimetres, built once with no transform.
//! 3MF requires that a `model` object be closed and consistently oriented (counter-clockwise
//! from outside), which the solids of [`super::Mesh`] are by construction.
//!
//! The model XML is generated in parallel blocks ([`super::write_records`]) and deflated as it
//! is produced; the zip is assembled in memory (compressed, a fraction of the XML) so each local
//! header carries its CRC-32 and sizes without data descriptors, which every reader accepts.

use std::io::{self, Write};
use std::path::Path;

use miniz_oxide::deflate::core::{
    compress, create_comp_flags_from_zip_params, CompressorOxide, TDEFLFlush, TDEFLStatus,
};

use super::{write_records, Fixed, Line, Mesh};
use crate::error::{Error, Result};
use crate::staging;

/// The model part's path inside the package.
const MODEL_PART: &str = "3D/3dmodel.model";

const CONTENT_TYPES: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"#;

const RELATIONSHIPS: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
 <Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"#;

/// Deflate level: 1 (fastest) compresses the repetitive XML nearly as well as 6, at a third of
/// the time.
const DEFLATE_LEVEL: i32 = 1;

impl Mesh {
    /// Writes a 3MF package (module doc): the mesh as one object, unit millimetre, no build
    /// transform. The file appears complete or not at all.
    pub fn write_3mf(&self, path: &Path) -> Result<()> {
        let mut zip = Zip::default();
        zip.add("[Content_Types].xml", |out| {
            out.write_all(CONTENT_TYPES.as_bytes())
        })
        .and_then(|_| zip.add("_rels/.rels", |out| out.write_all(RELATIONSHIPS.as_bytes())))
        .and_then(|_| zip.add(MODEL_PART, |out| self.model_xml(out)))
        .map_err(|e| Error::io(path, e))?;
        staging::write_file(path, |out| zip.finish(out))
    }

    fn model_xml(&self, out: &mut dyn Write) -> io::Result<()> {
        let fx: [Fixed; 3] = std::array::from_fn(|k| {
            Fixed::for_max(
                self.positions_mm
                    .iter()
                    .fold(0.0, |m, p| f64::max(m, p[k].abs() as f64)),
            )
        });
        out.write_all(
            br#"<?xml version="1.0" encoding="UTF-8"?>
<model unit="millimeter" xml:lang="en-US" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">
 <metadata name="Application">microtexture</metadata>
 <resources>
  <object id="1" type="model" name="microtexture solid">
   <mesh>
    <vertices>
"#,
        )?;
        write_records(out, &self.positions_mm, |buf, _, p| {
            let mut line = Line::new(b"     <vertex");
            for (k, (name, &c)) in [&b" x=\""[..], b" y=\"", b" z=\""]
                .iter()
                .zip(p)
                .enumerate()
            {
                line.text(name);
                fx[k].push(&mut line, c);
                line.byte(b'"');
            }
            line.text(b"/>\n");
            buf.extend_from_slice(line.as_slice());
        })?;
        out.write_all(b"    </vertices>\n    <triangles>\n")?;
        write_records(out, &self.triangles, |buf, _, t| {
            let mut line = Line::new(b"     <triangle");
            for (name, &v) in [&b" v1=\""[..], b" v2=\"", b" v3=\""].iter().zip(t) {
                line.text(name);
                line.uint(v as u64);
                line.byte(b'"');
            }
            line.text(b"/>\n");
            buf.extend_from_slice(line.as_slice());
        })?;
        out.write_all(
            b"    </triangles>\n   </mesh>\n  </object>\n </resources>\n <build>\n  <item objectid=\"1\"/>\n </build>\n</model>\n",
        )
    }
}

/// A zip archive of deflated entries, built in memory.
#[derive(Default)]
struct Zip {
    /// Local headers and data, in order.
    body: Vec<u8>,
    /// Central directory records.
    directory: Vec<u8>,
    entries: u16,
}

impl Zip {
    /// Adds entry `name` with the bytes `write` produces, deflated.
    fn add(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> io::Result<()> {
        let mut deflater = Deflater::new();
        write(&mut deflater)?;
        let (data, crc, size) = deflater.finish()?;
        let too_big =
            || io::Error::other("a 3MF part over 4 GiB needs ZIP64, which is not written");
        let (size, compressed) = (
            u32::try_from(size).map_err(|_| too_big())?,
            u32::try_from(data.len()).map_err(|_| too_big())?,
        );
        let offset = u32::try_from(self.body.len()).map_err(|_| too_big())?;
        // Version 2.0 (deflate), no flags, method 8 (deflate), DOS time and date 1980-01-01.
        let common = |out: &mut Vec<u8>| {
            out.extend_from_slice(&20u16.to_le_bytes());
            out.extend_from_slice(&0u16.to_le_bytes());
            out.extend_from_slice(&8u16.to_le_bytes());
            out.extend_from_slice(&0u16.to_le_bytes());
            out.extend_from_slice(&0x21u16.to_le_bytes());
            out.extend_from_slice(&crc.to_le_bytes());
            out.extend_from_slice(&compressed.to_le_bytes());
            out.extend_from_slice(&size.to_le_bytes());
            out.extend_from_slice(&(name.len() as u16).to_le_bytes());
            out.extend_from_slice(&0u16.to_le_bytes()); // extra field length
        };
        self.body.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        common(&mut self.body);
        self.body.extend_from_slice(name.as_bytes());
        self.body.extend_from_slice(&data);

        self.directory
            .extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        self.directory.extend_from_slice(&20u16.to_le_bytes()); // made by
        common(&mut self.directory);
        // Comment length, disk, internal and external attributes, local header offset.
        self.directory.extend_from_slice(&[0; 2 + 2 + 2 + 4]);
        self.directory.extend_from_slice(&offset.to_le_bytes());
        self.directory.extend_from_slice(name.as_bytes());
        self.entries += 1;
        Ok(())
    }

    /// Writes the archive: entries, central directory, end record.
    fn finish(&self, out: &mut dyn Write) -> io::Result<()> {
        out.write_all(&self.body)?;
        out.write_all(&self.directory)?;
        let mut end = Vec::with_capacity(22);
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&[0; 4]); // this disk, the directory's disk
        end.extend_from_slice(&self.entries.to_le_bytes());
        end.extend_from_slice(&self.entries.to_le_bytes());
        end.extend_from_slice(&(self.directory.len() as u32).to_le_bytes());
        end.extend_from_slice(&(self.body.len() as u32).to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes()); // comment length
        out.write_all(&end)
    }
}

/// Raw deflate (no zlib wrapper, as zip stores it) of everything written, with its CRC-32.
struct Deflater {
    compressor: Box<CompressorOxide>,
    crc: crc32fast::Hasher,
    size: u64,
    out: Vec<u8>,
}

impl Deflater {
    fn new() -> Deflater {
        // Negative window bits: raw deflate.
        let flags = create_comp_flags_from_zip_params(DEFLATE_LEVEL, -15, 0);
        Deflater {
            compressor: Box::new(CompressorOxide::new(flags)),
            crc: crc32fast::Hasher::new(),
            size: 0,
            out: Vec::new(),
        }
    }

    fn run(&mut self, mut input: &[u8], flush: TDEFLFlush) -> io::Result<()> {
        let mut chunk = [0u8; 1 << 16];
        loop {
            let (status, read, written) = compress(&mut self.compressor, input, &mut chunk, flush);
            self.out.extend_from_slice(&chunk[..written]);
            input = &input[read..];
            match status {
                TDEFLStatus::Done => return Ok(()),
                TDEFLStatus::Okay if input.is_empty() && written < chunk.len() => {
                    if let TDEFLFlush::None = flush {
                        return Ok(());
                    }
                }
                TDEFLStatus::Okay => {}
                _ => return Err(io::Error::other("deflate failed")),
            }
        }
    }

    /// The compressed bytes, the CRC-32 and the size of the input.
    fn finish(mut self) -> io::Result<(Vec<u8>, u32, u64)> {
        self.run(&[], TDEFLFlush::Finish)?;
        Ok((self.out, self.crc.finalize(), self.size))
    }
}

impl Write for Deflater {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.crc.update(buf);
        self.size += buf.len() as u64;
        self.run(buf, TDEFLFlush::None)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}
