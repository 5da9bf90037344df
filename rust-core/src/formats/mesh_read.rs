//! Designs (the meshes [`crate::displace`] puts a texture on) from and to mesh files, the format from the file's extension (`.obj`, `.ply`, `.stl`,
//! any case):
//!
//! - **OBJ** through `tobj` (polygons fan-triangulated, every object of the file, `vt` texture
//!   coordinates when every object has them; referenced material files are not opened).
//! - **PLY** (ascii, binary little- and big-endian): the `vertex` element's `x y z` and, when
//!   present, its texture coordinates (`s t`, `u v` or `texture_u texture_v`); the `face`
//!   element's `vertex_indices` (or `vertex_index`) lists, fan-triangulated; other elements and
//!   properties are read past.
//! - **STL** (binary when the file is exactly `84 + 50·N` bytes for the N its header states,
//!   otherwise ASCII starting with `solid`): facets as triangles (the stated normals are
//!   ignored; the winding is what counts).
//!
//! Every error names the file and what is wrong (the element, the line or the facet). Outputs
//! are written by [`crate::mesh::Mesh`]'s writers, each atomically (a temporary file beside it,
//! renamed into place when complete).

use std::io::Cursor;
use std::path::Path;

use super::format_error;
use crate::error::{reserve_working_memory, Error, Result};
use crate::mesh::Mesh;

/// A design to displace: triangles over vertex positions, optionally with one texture
/// coordinate per vertex (a UV seam is two vertices at one position with different UVs, as OBJ
/// readers and Rhino give them).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TargetMesh {
    /// Vertex positions in the design's units (mm unless [`crate::displace::DisplaceOptions::unit_mm`]).
    pub positions: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates `(u, v)`, v up, one per vertex; needed by [`crate::displace::Mapping::Uv`].
    pub uvs: Option<Vec<[f64; 2]>>,
}

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFile {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// STL (binary when written).
    Stl,
}

impl MeshFile {
    /// The format of `path` from its extension.
    pub fn of_path(path: &Path) -> Result<MeshFile> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("obj") => Ok(MeshFile::Obj),
            Some("ply") => Ok(MeshFile::Ply),
            Some("stl") => Ok(MeshFile::Stl),
            _ => Err(Error::Format {
                path: path.to_owned(),
                message: "expected a mesh file ending in .obj, .ply or .stl".into(),
            }),
        }
    }
}

/// What a design file says of its size before it is read: its length and, where the format
/// states it in a header (binary STL, PLY), its face count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DesignSize {
    /// The file's length, bytes.
    pub bytes: u64,
    /// The faces its header states (a PLY's polygons may fan into more triangles).
    pub stated_faces: Option<usize>,
}

/// Reads the header of the design in `path` ([`DesignSize`]): the first 64 KiB at most.
pub fn design_size(path: &Path) -> Result<DesignSize> {
    let format = MeshFile::of_path(path)?;
    let file = crate::input::open(path).map_err(|e| Error::io(path, e))?;
    let bytes = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut head = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(file, 1 << 16), &mut head)
        .map_err(|e| Error::io(path, e))?;
    let stated_faces = match format {
        MeshFile::Stl => head
            .get(80..84)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64)
            .filter(|&n| n.checked_mul(50).map(|b| b + 84) == Some(bytes))
            .map(|n| n as usize),
        MeshFile::Ply => ply_header(&head).ok().and_then(|(_, elements, _)| {
            elements.iter().find(|e| e.name == "face").map(|e| e.count)
        }),
        MeshFile::Obj => None,
    };
    Ok(DesignSize {
        bytes,
        stated_faces,
    })
}

/// Reads the design in `path` (module doc); refuses more than `max_faces` triangles — before
/// reading the file when its header states more (binary STL, PLY), else as they are parsed.
pub fn read_target(path: &Path, max_faces: usize) -> Result<TargetMesh> {
    let format = MeshFile::of_path(path)?;
    let metadata = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !metadata.is_file() {
        return Err(format_error(path, "is not a regular file"));
    }
    if let Some(stated) = design_size(path)?.stated_faces.filter(|&n| n > max_faces) {
        return Err(format_error(
            path,
            format!("its header states {stated} faces, more than the face budget of {max_faces}"),
        ));
    }
    // The file's bytes, and the mesh they hold (never more than ~8 bytes per byte of text).
    let length = usize::try_from(metadata.len()).unwrap_or(usize::MAX);
    reserve_working_memory("reading the design", length.saturating_mul(9))?;
    let bytes = crate::input::read(path).map_err(|e| Error::io(path, e))?;
    let target = match format {
        MeshFile::Obj => read_obj(path, &bytes, max_faces),
        MeshFile::Ply => read_ply(path, &bytes, max_faces),
        MeshFile::Stl => read_stl(path, &bytes),
    }?;
    if target.triangles.is_empty() {
        return Err(format_error(path, "holds no triangles"));
    }
    if target.triangles.len() > max_faces {
        return Err(format_error(
            path,
            format!(
                "has {} triangles, more than the face budget of {max_faces}",
                target.triangles.len()
            ),
        ));
    }
    target
        .check()
        .map_err(|e| format_error(path, e.to_string()))?;
    Ok(target)
}

/// Triangles the `f` lines of an OBJ text fan into (each polygon of k corners, k − 2): counted
/// before `tobj` parses the file, so a design over the face budget is refused before its mesh is
/// built.
fn obj_triangles(bytes: &[u8]) -> usize {
    bytes
        .split(|&b| b == b'\n')
        .filter(|line| {
            line.first() == Some(&b'f') && line.get(1).is_some_and(u8::is_ascii_whitespace)
        })
        .map(|line| {
            line[1..]
                .split(u8::is_ascii_whitespace)
                .filter(|w| !w.is_empty())
                .count()
                .saturating_sub(2)
        })
        .sum()
}

fn read_obj(path: &Path, bytes: &[u8], max_faces: usize) -> Result<TargetMesh> {
    let triangles = obj_triangles(bytes);
    if triangles > max_faces {
        return Err(format_error(
            path,
            format!("has {triangles} triangles, more than the face budget of {max_faces}"),
        ));
    }
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format_error(path, format!("not a readable OBJ file: {e}")))?;
    let with_uvs = !models.is_empty() && models.iter().all(|m| !m.mesh.texcoords.is_empty());
    let mut target = TargetMesh::default();
    let mut uvs = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let base = target.positions.len() as u32;
        target.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]),
        );
        if with_uvs {
            uvs.extend(
                mesh.texcoords
                    .chunks_exact(2)
                    .map(|t| [t[0] as f64, t[1] as f64]),
            );
        }
        target.triangles.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    target.uvs = with_uvs.then_some(uvs);
    Ok(target)
}

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug, Clone, PartialEq)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// The values after a PLY header.
enum Body<'a> {
    Ascii(std::str::SplitAsciiWhitespace<'a>),
    Binary {
        bytes: &'a [u8],
        at: usize,
        big_endian: bool,
    },
}

impl Body<'_> {
    fn value(&mut self, scalar: Scalar) -> std::result::Result<f64, String> {
        match self {
            Body::Ascii(tokens) => {
                let token = tokens.next().ok_or("the file ends early")?;
                token
                    .parse::<f64>()
                    .map_err(|_| format!("`{token}` is not a number"))
            }
            Body::Binary {
                bytes,
                at,
                big_endian,
            } => {
                let size = scalar.size();
                let raw = bytes.get(*at..*at + size).ok_or("the file ends early")?;
                *at += size;
                let mut b = [0u8; 8];
                b[..size].copy_from_slice(raw);
                if *big_endian {
                    b[..size].reverse();
                }
                Ok(match scalar {
                    Scalar::I8 => b[0] as i8 as f64,
                    Scalar::U8 => b[0] as f64,
                    Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F64 => f64::from_le_bytes(b),
                })
            }
        }
    }
}

/// Splits a PLY file into its format, elements and the byte offset of the body.
fn ply_header(bytes: &[u8]) -> std::result::Result<(String, Vec<Element>, usize), String> {
    let marker = b"end_header";
    let end = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or("no `end_header` line")?;
    let body = end
        + marker.len()
        + bytes[end + marker.len()..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| "the header is not text")?;
    let mut lines = text.lines().map(str::trim).enumerate();
    if lines.next().map(|(_, l)| l) != Some("ply") {
        return Err("does not start with `ply`".into());
    }
    let (mut format, mut elements) = (String::new(), Vec::<Element>::new());
    for (n, line) in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = |message: &str| format!("header line {}: {message} (`{line}`)", n + 1);
        match words.as_slice() {
            ["format", f, _] => format = f.to_string(),
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| at("the count is not a number"))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let (Some(count), Some(item)) = (Scalar::parse(count), Scalar::parse(item)) else {
                    return Err(at("unknown type"));
                };
                let element = elements
                    .last_mut()
                    .ok_or_else(|| at("property before any element"))?;
                element
                    .properties
                    .push(Property::List(name.to_string(), count, item));
            }
            ["property", ty, name] => {
                let ty = Scalar::parse(ty).ok_or_else(|| at("unknown type"))?;
                let element = elements
                    .last_mut()
                    .ok_or_else(|| at("property before any element"))?;
                element
                    .properties
                    .push(Property::Scalar(name.to_string(), ty));
            }
            _ => return Err(at("not a PLY header line")),
        }
    }
    Ok((format, elements, body))
}

fn read_ply(path: &Path, bytes: &[u8], max_faces: usize) -> Result<TargetMesh> {
    let (format, elements, body_at) = ply_header(bytes).map_err(|e| format_error(path, e))?;
    let mut body = match format.as_str() {
        "ascii" => Body::Ascii(
            std::str::from_utf8(&bytes[body_at..])
                .map_err(|_| format_error(path, "an ascii PLY whose body is not text"))?
                .split_ascii_whitespace(),
        ),
        "binary_little_endian" | "binary_big_endian" => Body::Binary {
            bytes,
            at: body_at,
            big_endian: format == "binary_big_endian",
        },
        _ => {
            return Err(format_error(
                path,
                format!(
                    "format `{format}`: expected ascii, binary_little_endian or binary_big_endian"
                ),
            ))
        }
    };
    let mut target = TargetMesh::default();
    let mut uvs = Vec::new();
    for element in &elements {
        let scalar = |names: &[&str]| {
            element.properties.iter().position(
                |p| matches!(p, Property::Scalar(name, _) if names.contains(&name.as_str())),
            )
        };
        let position = [scalar(&["x"]), scalar(&["y"]), scalar(&["z"])];
        let uv = [
            scalar(&["s", "u", "texture_u", "texture_s"]),
            scalar(&["t", "v", "texture_v", "texture_t"]),
        ];
        let indices = element.properties.iter().position(|p| {
            matches!(p, Property::List(name, ..) if name == "vertex_indices" || name == "vertex_index")
        });
        let is_vertex = element.name == "vertex";
        let is_face = element.name == "face";
        if is_vertex && position.contains(&None) {
            return Err(format_error(path, "the vertex element lacks x, y or z"));
        }
        if is_face && indices.is_none() {
            return Err(format_error(
                path,
                "the face element has no vertex_indices list",
            ));
        }
        if is_face && element.count > max_faces {
            return Err(format_error(
                path,
                format!(
                    "declares {} faces, more than the face budget of {max_faces}",
                    element.count
                ),
            ));
        }
        let with_uv = is_vertex && !uv.contains(&None);
        let mut values = Vec::new();
        for item in 0..element.count {
            let at = |e: String| format_error(path, format!("{} {item}: {e}", element.name));
            values.clear();
            let mut polygon = Vec::new();
            for (k, property) in element.properties.iter().enumerate() {
                match property {
                    Property::Scalar(_, ty) => values.push(body.value(*ty).map_err(at)?),
                    Property::List(_, count, ty) => {
                        values.push(f64::NAN);
                        let n = body.value(*count).map_err(at)?;
                        for _ in 0..n as usize {
                            let v = body.value(*ty).map_err(at)?;
                            if Some(k) == indices {
                                polygon.push(v);
                            }
                        }
                    }
                }
            }
            if is_vertex {
                target
                    .positions
                    .push(position.map(|p| values[p.expect("checked")]));
                if with_uv {
                    uvs.push(uv.map(|p| values[p.expect("checked")]));
                }
            } else if is_face {
                if polygon.len() < 3
                    || polygon
                        .iter()
                        .any(|&v| !(v >= 0.0 && v < u32::MAX as f64 && v.fract() == 0.0))
                {
                    return Err(at(format!(
                        "{polygon:?} is not a polygon of vertex indices"
                    )));
                }
                let polygon: Vec<u32> = polygon.iter().map(|&v| v as u32).collect();
                fan(&polygon, &mut target.triangles);
            }
        }
        if with_uv {
            target.uvs = Some(std::mem::take(&mut uvs));
        }
    }
    Ok(target)
}

/// Triangles `(p₀, pᵢ, pᵢ₊₁)` of a convex polygon, in its winding.
fn fan(polygon: &[u32], triangles: &mut Vec<[u32; 3]>) {
    for i in 1..polygon.len() - 1 {
        triangles.push([polygon[0], polygon[i], polygon[i + 1]]);
    }
}

fn read_stl(path: &Path, bytes: &[u8]) -> Result<TargetMesh> {
    let stated = bytes
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    if let Some(n) = stated.filter(|&n| Some(bytes.len()) == n.checked_mul(50).map(|b| b + 84)) {
        let mut target = TargetMesh::default();
        for facet in bytes[84..].chunks_exact(50).take(n) {
            let float = |i: usize| {
                let at = 12 + 4 * i;
                f32::from_le_bytes([facet[at], facet[at + 1], facet[at + 2], facet[at + 3]]) as f64
            };
            let base = target.positions.len() as u32;
            for corner in 0..3 {
                target
                    .positions
                    .push([0, 1, 2].map(|k| float(3 * corner + k)));
            }
            target.triangles.push([base, base + 1, base + 2]);
        }
        return Ok(target);
    }
    let text = std::str::from_utf8(bytes)
        .ok()
        .filter(|t| t.trim_start().starts_with("solid"));
    let Some(text) = text else {
        return Err(format_error(
            path,
            format!(
                "neither a binary STL (84 + 50 × N bytes for the N = {} its header states; the file has {} bytes) nor an ASCII one (starting with `solid`)",
                stated.map_or("?".into(), |n| n.to_string()),
                bytes.len()
            ),
        ));
    };
    let mut target = TargetMesh::default();
    let mut facet: Vec<u32> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let at = |message: String| format_error(path, format!("line {}: {message}", n + 1));
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let coordinates: Vec<f64> = words
                    .map(|w| w.parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| at(format!("`{}`: expected `vertex x y z`", line.trim())))?;
                let [x, y, z] = coordinates[..] else {
                    return Err(at(format!("`{}`: expected `vertex x y z`", line.trim())));
                };
                facet.push(target.positions.len() as u32);
                target.positions.push([x, y, z]);
            }
            Some("endloop") => {
                if facet.len() < 3 {
                    return Err(at(format!("a facet with {} vertices", facet.len())));
                }
                fan(&facet, &mut target.triangles);
                facet.clear();
            }
            _ => {}
        }
    }
    if !facet.is_empty() {
        return Err(format_error(path, "the last facet has no `endloop`"));
    }
    Ok(target)
}

/// Writes `mesh` to `path` in the format of its extension, atomically.
pub fn write_displaced(mesh: &Mesh, path: &Path) -> Result<()> {
    match MeshFile::of_path(path)? {
        MeshFile::Obj => mesh.write_obj(path, None),
        MeshFile::Ply => mesh.write_ply(path),
        MeshFile::Stl => mesh.write_stl(path),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tetrahedron, outward: positions and triangles.
    const CORNERS: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.5, 0.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 0.5],
    ];
    const FACES: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];

    fn written(name: &str, bytes: &[u8]) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        (dir, path)
    }

    /// Positions of each triangle's corners, for comparing meshes numbered differently.
    fn corners(target: &TargetMesh) -> Vec<[[f64; 3]; 3]> {
        target
            .triangles
            .iter()
            .map(|t| t.map(|v| target.positions[v as usize]))
            .collect()
    }

    fn expected() -> Vec<[[f64; 3]; 3]> {
        FACES
            .iter()
            .map(|t| t.map(|v| CORNERS[v as usize]))
            .collect()
    }

    fn binary_ply(big_endian: bool) -> Vec<u8> {
        let format = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut bytes = format!(
            "ply\nformat {format} 1.0\ncomment extra properties and elements are read past\n\
             element vertex 4\nproperty double x\nproperty float y\nproperty float z\n\
             property uchar red\nproperty float s\nproperty float t\n\
             element face 3\nproperty list uchar int vertex_indices\nproperty ushort flags\n\
             element edge 1\nproperty int a\nproperty int b\nend_header\n"
        )
        .into_bytes();
        let mut put = |b: &[u8]| {
            let mut b = b.to_vec();
            if big_endian {
                b.reverse();
            }
            bytes.extend_from_slice(&b);
        };
        for (k, p) in CORNERS.iter().enumerate() {
            put(&p[0].to_le_bytes());
            put(&(p[1] as f32).to_le_bytes());
            put(&(p[2] as f32).to_le_bytes());
            put(&[200]);
            put(&(k as f32 * 0.25).to_le_bytes());
            put(&0.5f32.to_le_bytes());
        }
        // One quad (fan-triangulated into the first two faces) and two triangles.
        put(&[3]);
        for v in FACES[0] {
            put(&(v as i32).to_le_bytes());
        }
        put(&7u16.to_le_bytes());
        put(&[4]);
        for v in [2u32, 3, 0, 1] {
            put(&(v as i32).to_le_bytes());
        }
        put(&7u16.to_le_bytes());
        put(&[3]);
        for v in FACES[3] {
            put(&(v as i32).to_le_bytes());
        }
        put(&7u16.to_le_bytes());
        put(&1i32.to_le_bytes());
        put(&2i32.to_le_bytes());
        bytes
    }

    #[test]
    fn ply_in_every_encoding_and_stl_in_both_give_the_same_triangles() {
        let ascii_ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nelement face 4\nproperty list uchar uint vertex_index\nend_header\n\
             0 0 0 9\n1.5 0 0 9\n0 2 0 9\n0 0 0.5 9\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
        let (_a, path) = written("t.ply", ascii_ply.as_bytes());
        let read = read_target(&path, 100).unwrap();
        assert_eq!(corners(&read), expected());
        assert!(read.uvs.is_none());
        for big_endian in [false, true] {
            let (_b, path) = written("T.PLY", &binary_ply(big_endian));
            let read = read_target(&path, 100).unwrap();
            // The quad (2, 3, 0, 1) fans into (2, 3, 0) and (2, 0, 1): faces 3 and 0 turned.
            assert_eq!(
                read.triangles,
                vec![[0, 2, 1], [2, 3, 0], [2, 0, 1], [0, 3, 2]]
            );
            assert_eq!(read.positions, CORNERS.to_vec());
            assert_eq!(read.uvs.as_ref().unwrap()[3], [0.75, 0.5]);
        }
        let mut ascii_stl = String::from("solid tetra\n");
        let mut binary_stl = vec![b' '; 80];
        binary_stl.extend_from_slice(&4u32.to_le_bytes());
        for t in expected() {
            ascii_stl += "  facet normal 0 0 0\n    outer loop\n";
            binary_stl.extend_from_slice(&[0; 12]);
            for p in t {
                ascii_stl += &format!("      vertex {} {} {}\n", p[0], p[1], p[2]);
                for c in p {
                    binary_stl.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            ascii_stl += "    endloop\n  endfacet\n";
            binary_stl.extend_from_slice(&[0, 0]);
        }
        ascii_stl += "endsolid tetra\n";
        for bytes in [ascii_stl.as_bytes(), &binary_stl] {
            let (_c, path) = written("t.stl", bytes);
            let read = read_target(&path, 100).unwrap();
            assert_eq!(corners(&read), expected());
        }
    }

    #[test]
    fn broken_files_are_refused_naming_the_file_and_what_is_wrong() {
        let refused = |name: &str, bytes: &[u8], max_faces: usize, what: &str| {
            let (_d, path) = written(name, bytes);
            let message = read_target(&path, max_faces).unwrap_err().to_string();
            assert!(
                message.contains(name) && message.contains(what),
                "{message}"
            );
        };
        let mut truncated = binary_ply(false);
        truncated.truncate(truncated.len() - 30);
        refused("cut.ply", &truncated, 100, "face 1: the file ends early");
        refused(
            "many.ply",
            &binary_ply(false),
            2,
            "more than the face budget of 2",
        );
        refused(
            "le.ply",
            b"ply\nformat binary_middle_endian 1.0\nend_header\n",
            100,
            "binary_middle_endian",
        );
        refused(
            "xy.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n",
            100,
            "lacks x, y or z",
        );
        refused("junk.stl", &[7u8; 200], 100, "neither a binary STL");
        refused(
            "bad.stl",
            b"solid x\nfacet\nouter loop\nvertex 1 2\n",
            100,
            "line 4",
        );
        refused("empty.obj", b"# nothing\n", 100, "holds no triangles");
        refused(
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
            100,
            "",
        );
        refused(
            "mesh.fbx",
            b"",
            100,
            "expected a mesh file ending in .obj, .ply or .stl",
        );
    }
}
