//! glTF 2.0 binary (`.glb`; Khronos glTF 2.0 specification, §4.4 "GLB File Format
//! Specification"): a texture as one mesh with one physically based material, the images
//! embedded, for web viewers, Blender, KeyShot and game engines.
//!
//! **Layout.** A 12-byte header (`glTF`, version 2, total length), the JSON chunk (padded with
//! spaces to 4 bytes) and the BIN chunk (padded with zeros): one buffer holding, each at a
//! 4-byte-aligned offset, the vertex attributes (`POSITION` with its `min`/`max`, `NORMAL`,
//! `TANGENT` for the plane, `TEXCOORD_0`), the `u32` triangle indices and the PNG images. One
//! scene, one node, no transform.
//!
//! **Units and frame.** glTF's unit is the metre: every position is the texture's millimetres ×
//! 0.001, so the model has the sample's true size (a 640 × 480 scan at 0.015 mm/px is a
//! 9.6 × 7.2 mm tile, 0.0096 × 0.0072 m). The frame is the library's (x right, y up, z toward
//! the camera), which is glTF's (+Y up, right-handed, the asset's front facing +Z): the sample
//! faces the viewer. glTF's texture coordinates start at the image's top-left corner, so a
//! pixel centre (c, r) of a W × H texture has `(u, v) = ((c + ½)/W, (r + ½)/H)`.
//!
//! **Mesh** ([`GltfMesh`]): the *plane* is the texture's tile, W·Δx × H·Δy at z = 0 from pixel
//! edge to pixel edge (the UVs span 0..1 exactly, so a repeating sampler tiles it), with the
//! normal map carrying the relief; the *adaptive* mesh is [`crate::mesh::Mesh::adaptive`]'s
//! relief in metres, each vertex with the measured normal of its pixel as its `NORMAL` and no
//! normal map (it would count the relief twice).
//!
//! **Material** (`pbrMetallicRoughness`, a dielectric: `metallicFactor` 0):
//! - `baseColorTexture`: the albedo, 8-bit sRGB (the diffuse colour where the reflectance was
//!   fitted);
//! - `metallicRoughnessTexture`: the occlusion–roughness–metallic pack of `orm.png` (G the
//!   roughness `r`, B the metalness 0), `roughnessFactor` 1: the texture's roughness is glTF's
//!   roughness itself (GGX `α = r²`, [`crate::reflectance`]). A texture without specular maps
//!   has no such texture and `roughnessFactor` 1 (fully rough: matte). The pack's R (occlusion)
//!   is white, none being measured, so the material has no `occlusionTexture`;
//! - `normalTexture` (plane only): the normals, 8-bit, OpenGL convention (+Y up, glTF's);
//! - `KHR_materials_specular` where the texture has specular maps: the measured `F₀` per pixel
//!   as `specularTexture` (its alpha, linear) times `specularFactor` 1, with
//!   `specularColorFactor` `F₀,max/0.04` grey, so that `F₀ = min(0.04 · specularColorFactor, 1)
//!   · specularTexture.a` is the map's (`F₀,max` its largest value, at least 0.04). A viewer
//!   without the extension takes glTF's fixed `F₀` 0.04.
//!
//! Every sampler repeats (the tile is seamless where the texture is: `remix tile`), with linear
//! mipmapped minification. `asset.extras` gives the tile size and pixel size in mm.

use std::path::Path;

use image::ExtendedColorType;
use serde_json::{json, Value};

use super::maps::{albedo_srgb8, encode_map_png, finite_normal, normal_levels8, orm_levels};
use crate::error::{Error, Result};
use crate::mesh::{AdaptiveOptions, Mesh, MeshOptions};
use crate::staging;
use crate::texture::Texture;

/// Metres per millimetre: glTF's unit over the library's.
pub const METRES_PER_MM: f64 = 1e-3;

/// glTF's dielectric `F₀` (index of refraction 1.5), which `KHR_materials_specular` scales.
pub const GLTF_DIELECTRIC_F0: f32 = 0.04;

/// The mesh of the `.glb`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GltfMesh {
    /// The tile as a flat rectangle (4 vertices) with the normal map: the relief is shading only.
    Plane,
    /// The relief as the adaptive mesh of the heights, to this error.
    Adaptive(AdaptiveOptions),
}

/// What [`write_glb`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct GlbSummary {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Triangles of the mesh.
    pub triangles: usize,
    /// Largest deviation of the adaptive mesh from the heights, µm (0 for the plane).
    pub deviation_um: f64,
    /// The bounds of `POSITION`, metres: `(min, max)`.
    pub bounds_m: ([f32; 3], [f32; 3]),
    /// Whether the material carries measured roughness and specular maps.
    pub measured_reflectance: bool,
    /// Bytes of the file.
    pub bytes: usize,
}

/// The vertex data of the mesh, glTF's units and conventions.
struct Geometry {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    tangents: Option<Vec<[f32; 4]>>,
    uvs: Vec<[f32; 2]>,
    triangles: Vec<[u32; 3]>,
    deviation_um: f64,
}

/// Writes `texture` as a glTF 2.0 binary at `path` (module doc), atomically. The heights must
/// be complete for the adaptive mesh (fill them first: [`Texture::filled`]); errors name the
/// texture's source or the mesh options.
pub fn write_glb(path: &Path, texture: &Texture, mesh: GltfMesh) -> Result<GlbSummary> {
    let geometry = match mesh {
        GltfMesh::Plane => plane(texture),
        GltfMesh::Adaptive(adaptive) => {
            texture.require_measured("an adaptive glTF mesh")?;
            relief(texture, &adaptive)?
        }
    };
    let (glb, summary) = encode(texture, &geometry)?;
    staging::write_bytes(path, &glb)?;
    Ok(GlbSummary {
        bytes: glb.len(),
        ..summary
    })
}

/// The tile from pixel edge to pixel edge, z = 0, facing +z.
fn plane(texture: &Texture) -> Geometry {
    let (w, h) = texture.size();
    let (dx, dy) = texture.spacing_mm();
    let (x, y) = (
        (0.5 * w as f64 * dx * METRES_PER_MM) as f32,
        (0.5 * h as f64 * dy * METRES_PER_MM) as f32,
    );
    // Top left, top right, bottom left, bottom right.
    Geometry {
        positions: vec![[-x, y, 0.0], [x, y, 0.0], [-x, -y, 0.0], [x, -y, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        tangents: Some(vec![[1.0, 0.0, 0.0, 1.0]; 4]),
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
        triangles: vec![[2, 3, 1], [2, 1, 0]],
        deviation_um: 0.0,
    }
}

/// The adaptive mesh of the heights in metres, the measured normals at its vertices.
fn relief(texture: &Texture, adaptive: &AdaptiveOptions) -> Result<Geometry> {
    let (mesh, triangulation, _) = Mesh::adaptive_parts(
        texture.height_field(),
        None,
        &MeshOptions::default(),
        adaptive,
    )?;
    let (w, h) = texture.size();
    let normals = texture.normals();
    let vertex_normals = triangulation
        .pixels
        .iter()
        .map(|&[c, r]| unit(finite_normal(*normals.get(c as usize, r as usize))))
        .collect();
    let uvs = triangulation
        .pixels
        .iter()
        .map(|&[c, r]| {
            [
                ((c as f64 + 0.5) / w as f64) as f32,
                ((r as f64 + 0.5) / h as f64) as f32,
            ]
        })
        .collect();
    let deviation_um = triangulation.max_error * 1e3;
    Ok(Geometry {
        positions: mesh
            .positions_mm
            .iter()
            .map(|p| p.map(|c| (c as f64 * METRES_PER_MM) as f32))
            .collect(),
        normals: vertex_normals,
        tangents: None,
        uvs,
        triangles: mesh.triangles,
        deviation_um,
    })
}

/// `n` normalised in f64 and rounded to f32 (glTF's validator checks unit length).
fn unit(n: [f32; 3]) -> [f32; 3] {
    let length = n.iter().map(|&c| (c as f64).powi(2)).sum::<f64>().sqrt();
    if length > 0.0 && length.is_finite() {
        n.map(|c| (c as f64 / length) as f32)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// The BIN chunk as it is built: views at 4-byte-aligned offsets.
#[derive(Default)]
struct Buffer {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    /// Appends `data` as a buffer view (with `target` for vertex and index data); its index.
    fn view(&mut self, data: &[u8], target: Option<u32>) -> usize {
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        self.bytes.resize(self.bytes.len().next_multiple_of(4), 0);
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()});
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.views.push(view);
        self.views.len() - 1
    }

    /// A float accessor of `N`-vectors (`kind` `"VEC2"`…); with bounds for `POSITION`.
    fn floats<const N: usize>(&mut self, values: &[[f32; N]], kind: &str, bounds: bool) -> usize {
        let data: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let view = self.view(&data, Some(ARRAY_BUFFER));
        let mut accessor = json!({
            "bufferView": view, "componentType": FLOAT, "count": values.len(), "type": kind,
        });
        if bounds {
            let (min, max) = bounds_of(values);
            accessor["min"] = json!(min.to_vec());
            accessor["max"] = json!(max.to_vec());
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// Per-component `(min, max)`.
fn bounds_of<const N: usize>(values: &[[f32; N]]) -> ([f32; N], [f32; N]) {
    values.iter().fold(
        ([f32::INFINITY; N], [f32::NEG_INFINITY; N]),
        |(mut lo, mut hi), v| {
            for (k, &c) in v.iter().enumerate() {
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
            (lo, hi)
        },
    )
}

/// The file's bytes, and the summary without its size.
fn encode(texture: &Texture, geometry: &Geometry) -> Result<(Vec<u8>, GlbSummary)> {
    let size = texture.size();
    let mut buffer = Buffer::default();
    let mut attributes = json!({
        "POSITION": buffer.floats(&geometry.positions, "VEC3", true),
        "NORMAL": buffer.floats(&geometry.normals, "VEC3", false),
        "TEXCOORD_0": buffer.floats(&geometry.uvs, "VEC2", false),
    });
    if let Some(tangents) = &geometry.tangents {
        attributes["TANGENT"] = json!(buffer.floats(tangents, "VEC4", false));
    }
    let indices: Vec<u8> = geometry
        .triangles
        .iter()
        .flatten()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let view = buffer.view(&indices, Some(ELEMENT_ARRAY_BUFFER));
    buffer.accessors.push(json!({
        "bufferView": view, "componentType": UNSIGNED_INT,
        "count": 3 * geometry.triangles.len(), "type": "SCALAR",
    }));
    let index_accessor = buffer.accessors.len() - 1;

    // Images and textures, in the order pushed.
    let mut images = Vec::new();
    let mut image = |buffer: &mut Buffer, name: &str, png: Vec<u8>| {
        let view = buffer.view(&png, None);
        images.push(json!({"name": name, "bufferView": view, "mimeType": "image/png"}));
        json!({"index": images.len() - 1})
    };
    let base = encode_map_png(
        "base colour",
        &albedo_srgb8(texture.albedo()),
        size,
        ExtendedColorType::Rgb8,
    )?;
    let mut pbr = json!({
        "baseColorTexture": image(&mut buffer, "base colour", base),
        "metallicFactor": 0.0,
        "roughnessFactor": 1.0,
    });
    let mut material = json!({"name": texture.source_name()});
    let mut extensions_used = Vec::new();
    if let Some(maps) = texture.reflectance() {
        let orm = encode_map_png(
            "roughness",
            &orm_levels(maps.roughness()),
            size,
            ExtendedColorType::Rgb8,
        )?;
        pbr["metallicRoughnessTexture"] = image(&mut buffer, "occlusion roughness metallic", orm);
        let largest = maps
            .specular()
            .as_slice()
            .iter()
            .filter(|v| v.is_finite())
            .fold(GLTF_DIELECTRIC_F0, |m, &v| m.max(v))
            .min(1.0);
        let alpha = super::maps::unit_levels(maps.specular(), 1.0 / largest);
        let rgba: Vec<u8> = alpha.into_iter().flat_map(|a| [255, 255, 255, a]).collect();
        let specular = encode_map_png("specular", &rgba, size, ExtendedColorType::Rgba8)?;
        let factor = (largest / GLTF_DIELECTRIC_F0) as f64;
        material["extensions"] = json!({"KHR_materials_specular": {
            "specularFactor": 1.0,
            "specularTexture": image(&mut buffer, "specular F0", specular),
            "specularColorFactor": [factor, factor, factor],
        }});
        extensions_used.push("KHR_materials_specular");
    }
    material["pbrMetallicRoughness"] = pbr;
    if geometry.tangents.is_some() {
        let normal = encode_map_png(
            "normals",
            &normal_levels8(texture.normals()),
            size,
            ExtendedColorType::Rgb8,
        )?;
        material["normalTexture"] = image(&mut buffer, "normals", normal);
    }
    let textures: Vec<Value> = (0..images.len())
        .map(|i| json!({"sampler": 0, "source": i}))
        .collect();

    let (dx, dy) = texture.spacing_mm();
    let (w, h) = size;
    let mut document = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("microtexture ", env!("CARGO_PKG_VERSION")),
            "extras": {
                "unit": "metre (positions are the texture's mm × 0.001)",
                "tile_size_mm": [w as f64 * dx, h as f64 * dy],
                "pixel_size_mm": [dx, dy],
            },
        },
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": texture.source_name()}],
        "meshes": [{"primitives": [{
            "attributes": attributes, "indices": index_accessor, "material": 0, "mode": 4,
        }]}],
        "materials": [material],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}],
        "textures": textures,
        "images": images,
        "accessors": buffer.accessors,
        "bufferViews": buffer.views,
        "buffers": [{"byteLength": buffer.bytes.len()}],
    });
    if !extensions_used.is_empty() {
        document["extensionsUsed"] = json!(extensions_used);
    }
    let mut text = serde_json::to_vec(&document).expect("JSON value");
    text.resize(text.len().next_multiple_of(4), b' ');
    let total = 12 + 8 + text.len() + 8 + buffer.bytes.len();
    let total = u32::try_from(total).map_err(|_| {
        Error::parameter(
            "glTF binary",
            format!("{total} bytes; a .glb holds at most 4 GiB (use a smaller texture)"),
        )
    })?;
    let mut glb = Vec::with_capacity(total as usize);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&total.to_le_bytes());
    for (kind, chunk) in [(b"JSON", &text), (b"BIN\0", &buffer.bytes)] {
        glb.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        glb.extend_from_slice(kind);
        glb.extend_from_slice(chunk);
    }
    let summary = GlbSummary {
        vertices: geometry.positions.len(),
        triangles: geometry.triangles.len(),
        deviation_um: geometry.deviation_um,
        bounds_m: bounds_of(&geometry.positions),
        measured_reflectance: texture.reflectance().is_some(),
        bytes: glb.len(),
    };
    Ok((glb, summary))
}
