//! The glTF 2.0 binary of a texture (`microtexture::formats::gltf`): the file taken apart here
//! by its specification (the GLB header and chunks, the JSON, the accessors read from the BIN
//! chunk, the embedded PNGs decoded by the `image` crate) against the texture it was written
//! from; validated by the Khronos glTF validator (npm `gltf-validator`) and read back by trimesh.

use std::path::{Path, PathBuf};

use microtexture::formats::gltf::{write_glb, GltfMesh, GLTF_DIELECTRIC_F0};
use microtexture::grid::Grid;
use microtexture::heightfield::Edges;
use microtexture::mesh::AdaptiveOptions;
use microtexture::texture::{Provenance, Reflectance, Texture};
use microtexture::HeightField;
use serde_json::Value;

const PIXEL_MM: f64 = 0.015;
const SIZE: (usize, usize) = (96, 64);

/// A non-periodic, non-symmetric relief with an albedo, `F₀` and roughness that vary across it
/// (each along another direction), so a flipped or transposed map shows.
fn texture() -> Texture {
    let (w, h) = SIZE;
    let height = HeightField::square(
        Grid::from_fn(w, h, |c, r| {
            let (x, y) = (c as f64 * PIXEL_MM, r as f64 * PIXEL_MM);
            (0.01 * (9.0 * x + 0.4).sin() * (6.0 * y).cos() + 0.003 * x) as f32
        }),
        PIXEL_MM,
    );
    let normals = height.normals(Edges::OneSided);
    let albedo = Grid::from_fn(w, h, |c, r| {
        [
            0.1 + 0.8 * c as f32 / w as f32,
            0.1 + 0.8 * r as f32 / h as f32,
            0.3,
        ]
    });
    let f0 = Grid::from_fn(w, h, |c, r| {
        0.02 + 0.07 * ((c + 2 * r) as f32 / (w + 2 * h) as f32)
    });
    let roughness = Grid::from_fn(w, h, |c, _| 0.2 + 0.7 * c as f32 / w as f32);
    Texture::new(height, normals, albedo, Provenance::new("test"))
        .unwrap()
        .with_reflectance(Some(Reflectance::new(f0, roughness, None).unwrap()))
        .unwrap()
}

/// A GLB taken apart: its JSON and BIN chunks, the header checked.
struct Glb {
    json: Value,
    bin: Vec<u8>,
}

fn read_glb(path: &Path) -> Glb {
    let bytes = std::fs::read(path).unwrap();
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(word(4), 2, "version");
    assert_eq!(word(8), bytes.len(), "the header's length");
    let json_len = word(12);
    assert_eq!(&bytes[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let at = 20 + json_len;
    let bin_len = word(at);
    assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
    assert_eq!(at + 8 + bin_len, bytes.len());
    Glb {
        json,
        bin: bytes[at + 8..].to_vec(),
    }
}

impl Glb {
    fn view(&self, index: &Value) -> &[u8] {
        let view = &self.json["bufferViews"][index.as_u64().unwrap() as usize];
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        &self.bin[offset..offset + view["byteLength"].as_u64().unwrap() as usize]
    }

    /// An accessor of f32 `N`-vectors.
    fn floats<const N: usize>(&self, accessor: &Value) -> Vec<[f32; N]> {
        let a = &self.json["accessors"][accessor.as_u64().unwrap() as usize];
        assert_eq!(a["componentType"], 5126);
        let data = self.view(&a["bufferView"]);
        let values: Vec<f32> = data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(values.len(), N * a["count"].as_u64().unwrap() as usize);
        values
            .chunks_exact(N)
            .map(|c| c.try_into().unwrap())
            .collect()
    }

    /// The image a material's texture reference `{"index": i}` samples, decoded.
    fn image(&self, reference: &Value) -> image::DynamicImage {
        let texture = &self.json["textures"][reference["index"].as_u64().unwrap() as usize];
        let image = &self.json["images"][texture["source"].as_u64().unwrap() as usize];
        assert_eq!(image["mimeType"], "image/png");
        image::load_from_memory(self.view(&image["bufferView"])).unwrap()
    }
}

#[test]
fn the_plane_spans_the_tile_in_metres_and_its_maps_are_the_textures_in_gltf_conventions() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plane.glb");
    let texture = texture();
    let summary = write_glb(&path, &texture, GltfMesh::Plane).unwrap();
    let glb = read_glb(&path);
    assert_eq!(
        summary.bytes,
        std::fs::metadata(&path).unwrap().len() as usize
    );
    let primitive = &glb.json["meshes"][0]["primitives"][0];
    let attributes = &primitive["attributes"];
    let positions: Vec<[f32; 3]> = glb.floats(&attributes["POSITION"]);
    let uvs: Vec<[f32; 2]> = glb.floats(&attributes["TEXCOORD_0"]);
    // The tile from pixel edge to pixel edge: 96 × 0.015 mm = 1.44 mm = 0.00144 m.
    let (half_x, half_y) = (0.5 * 96.0 * PIXEL_MM * 1e-3, 0.5 * 64.0 * PIXEL_MM * 1e-3);
    let position_accessor =
        &glb.json["accessors"][attributes["POSITION"].as_u64().unwrap() as usize];
    for (k, half) in [(0, half_x), (1, half_y), (2, 0.0)] {
        let lo = position_accessor["min"][k].as_f64().unwrap();
        let hi = position_accessor["max"][k].as_f64().unwrap();
        assert!(
            (lo + half).abs() < 1e-9 && (hi - half).abs() < 1e-9,
            "axis {k}: {lo}..{hi}"
        );
        let data_lo = positions.iter().map(|p| p[k]).fold(f32::MAX, f32::min) as f64;
        let data_hi = positions.iter().map(|p| p[k]).fold(f32::MIN, f32::max) as f64;
        assert_eq!((lo, hi), (data_lo, data_hi), "min/max are the data's");
    }
    // glTF's UV origin is the image's top-left: the vertex of uv (0, 0) is the top-left corner
    // (x −, y +), the one of (1, 1) the bottom-right.
    for (p, uv) in positions.iter().zip(&uvs) {
        let expected_x = if uv[0] == 0.0 { -half_x } else { half_x };
        let expected_y = if uv[1] == 0.0 { half_y } else { -half_y };
        assert!((p[0] as f64 - expected_x).abs() < 1e-9, "{p:?} at {uv:?}");
        assert!((p[1] as f64 - expected_y).abs() < 1e-9, "{p:?} at {uv:?}");
    }
    // Triangles counter-clockwise seen from +z (glTF's front faces).
    let indices = glb.view(
        &glb.json["accessors"][primitive["indices"].as_u64().unwrap() as usize]["bufferView"],
    );
    let indices: Vec<usize> = indices
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
        .collect();
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i]);
        let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        assert!(cross > 0.0, "{t:?}");
    }

    let material = &glb.json["materials"][0];
    let pbr = &material["pbrMetallicRoughness"];
    assert_eq!(pbr["metallicFactor"], 0.0);
    assert_eq!(pbr["roughnessFactor"], 1.0);
    let (w, h) = SIZE;
    let maps = texture.reflectance().unwrap();
    let base = glb.image(&pbr["baseColorTexture"]).to_rgb8();
    let orm = glb.image(&pbr["metallicRoughnessTexture"]).to_rgb8();
    let normal = glb.image(&material["normalTexture"]).to_rgb8();
    let specular = &material["extensions"]["KHR_materials_specular"];
    let specular_alpha = glb.image(&specular["specularTexture"]).to_rgba8();
    let colour_factor = specular["specularColorFactor"][0].as_f64().unwrap();
    assert_eq!(base.dimensions(), (w as u32, h as u32));
    for (c, r) in [(0, 0), (w - 1, 0), (0, h - 1), (17, 41), (w - 1, h - 1)] {
        // Row 0 of every image is the top, as glTF samples it.
        let srgb = base.get_pixel(c as u32, r as u32).0;
        let linear = texture.albedo().get(c, r);
        for (k, (&level, &truth)) in srgb.iter().zip(linear).enumerate() {
            let decoded = srgb_to_linear(level as f64 / 255.0);
            assert!(
                (decoded - truth as f64).abs() < 0.01,
                "({c}, {r}) {k}: {decoded} vs {linear:?}"
            );
        }
        // glTF roughness in G, metalness 0 in B: the roughness map's own value (α = r²).
        let rgb = orm.get_pixel(c as u32, r as u32).0;
        let roughness = *maps.roughness().get(c, r) as f64;
        assert!((rgb[1] as f64 / 255.0 - roughness).abs() <= 0.5 / 255.0 + 1e-9);
        assert_eq!(rgb[2], 0);
        // F₀ = min(0.04 · specularColorFactor, 1) · specularTexture.a (KHR_materials_specular).
        let f0 = (GLTF_DIELECTRIC_F0 as f64 * colour_factor).min(1.0)
            * specular_alpha.get_pixel(c as u32, r as u32).0[3] as f64
            / 255.0;
        let truth = *maps.specular().get(c, r) as f64;
        assert!(
            (f0 - truth).abs() < 0.003 * truth.max(0.04) + 1e-4,
            "F₀ {f0} vs {truth}"
        );
        // The tangent-space normal, OpenGL (+Y up, glTF's): the plane's frame is the image's.
        let n = normal
            .get_pixel(c as u32, r as u32)
            .0
            .map(|v| v as f64 / 127.5 - 1.0);
        let truth = texture.normals().get(c, r);
        for (k, (&got, &truth)) in n.iter().zip(truth).enumerate() {
            assert!((got - truth as f64).abs() < 0.01, "({c}, {r}) normal {k}");
        }
    }
    assert_eq!(glb.json["extensionsUsed"][0], "KHR_materials_specular");
    assert_eq!(glb.json["asset"]["version"], "2.0");
}

fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn the_adaptive_mesh_is_the_relief_in_metres_with_the_measured_normals_and_no_normal_map() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("relief.glb");
    let texture = texture();
    let summary = write_glb(
        &path,
        &texture,
        GltfMesh::Adaptive(AdaptiveOptions::default()),
    )
    .unwrap();
    let glb = read_glb(&path);
    let attributes = &glb.json["meshes"][0]["primitives"][0]["attributes"];
    let positions: Vec<[f32; 3]> = glb.floats(&attributes["POSITION"]);
    let normals: Vec<[f32; 3]> = glb.floats(&attributes["NORMAL"]);
    let uvs: Vec<[f32; 2]> = glb.floats(&attributes["TEXCOORD_0"]);
    assert_eq!(positions.len(), summary.vertices);
    assert!(glb.json["materials"][0].get("normalTexture").is_none());
    let (w, h) = SIZE;
    let (heights, measured) = (&texture.height_field().heights_mm, texture.normals());
    for ((p, n), uv) in positions.iter().zip(&normals).zip(&uvs) {
        // Each vertex is a pixel centre: its uv names the pixel, its position is that pixel's
        // x, y and height, mm × 0.001.
        let c = (uv[0] as f64 * w as f64 - 0.5).round() as usize;
        let r = (uv[1] as f64 * h as f64 - 0.5).round() as usize;
        let x = (c as f64 + 0.5 - w as f64 / 2.0) * PIXEL_MM * 1e-3;
        let y = (h as f64 / 2.0 - r as f64 - 0.5) * PIXEL_MM * 1e-3;
        let z = *heights.get(c, r) as f64 * 1e-3;
        assert!(
            (p[0] as f64 - x).abs() < 1e-9 && (p[1] as f64 - y).abs() < 1e-9,
            "{p:?} at ({c}, {r})"
        );
        assert!(
            (p[2] as f64 - z).abs() < 1e-10,
            "{p:?} at ({c}, {r}): z {z}"
        );
        let truth = measured.get(c, r);
        let length = n.iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt();
        assert!((length - 1.0).abs() < 1e-6);
        for (&got, &truth) in n.iter().zip(truth) {
            assert!((got - truth).abs() < 1e-6);
        }
    }
}

/// The Khronos validator's package: `target/oracles/node_modules/gltf-validator` of the
/// workspace (where `.ci/run` installs it), or the folder `GLTF_VALIDATOR` names.
fn validator() -> PathBuf {
    std::env::var_os("GLTF_VALIDATOR").map_or_else(
        || microtexture_e2e::workspace().join("target/oracles/node_modules/gltf-validator"),
        PathBuf::from,
    )
}

/// Validates each file named on the command line; prints one JSON report per file.
const VALIDATE: &str = r#"
const validator = require(process.argv[1]);
const fs = require('fs');
(async () => {
  const reports = [];
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    reports.push(report.issues);
  }
  console.log(JSON.stringify(reports));
})().catch(e => { console.error(e); process.exit(2); });
"#;

fn written_files(dir: &Path) -> Vec<PathBuf> {
    let texture = texture();
    let matte = texture.clone().with_reflectance(None).unwrap();
    let mut files = Vec::new();
    for (name, texture, mesh) in [
        ("plane.glb", &texture, GltfMesh::Plane),
        (
            "relief.glb",
            &texture,
            GltfMesh::Adaptive(AdaptiveOptions::default()),
        ),
        ("matte.glb", &matte, GltfMesh::Plane),
    ] {
        let path = dir.join(name);
        write_glb(&path, texture, mesh).unwrap();
        files.push(path);
    }
    files
}

#[test]
#[ignore = "needs node and the Khronos glTF validator (npm gltf-validator, installed by .ci/run)"]
fn the_khronos_validator_finds_no_error_in_the_plane_the_relief_or_a_matte_material() {
    let dir = tempfile::tempdir().unwrap();
    let files = written_files(dir.path());
    let output = std::process::Command::new("node")
        .args(["-e", VALIDATE])
        .arg(validator())
        .args(&files)
        .output()
        .expect("node on the PATH");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let reports: Vec<Value> = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(reports.len(), files.len());
    for (file, issues) in files.iter().zip(&reports) {
        let name = file.file_name().unwrap().to_string_lossy();
        for message in issues["messages"].as_array().unwrap() {
            eprintln!(
                "{name}: {} {} {}",
                message["severity"], message["code"], message["message"]
            );
        }
        eprintln!(
            "{name}: {} errors, {} warnings, {} infos, {} hints",
            issues["numErrors"], issues["numWarnings"], issues["numInfos"], issues["numHints"]
        );
        assert_eq!(issues["numErrors"], 0, "{name}: {issues}");
    }
}

/// trimesh's glTF reader on the written files: vertices, bounds and the material's factors.
const TRIMESH: &str = r#"
import json, sys, trimesh
out = []
for path in sys.argv[1:]:
    scene = trimesh.load(path)
    (mesh,) = scene.geometry.values()
    m = mesh.visual.material
    out.append({"vertices": len(mesh.vertices), "faces": len(mesh.faces),
                "bounds": mesh.bounds.tolist(), "roughness": m.roughnessFactor,
                "metallic": m.metallicFactor,
                "base_colour_size": list(m.baseColorTexture.size)})
print(json.dumps(out))
"#;

#[test]
#[ignore = "needs python trimesh (installed by .ci/run)"]
fn trimesh_reads_the_files_back_with_their_vertices_and_bounds_in_metres() {
    let dir = tempfile::tempdir().unwrap();
    let files = written_files(dir.path());
    let output = std::process::Command::new("python3")
        .args(["-c", TRIMESH])
        .args(&files)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let read: Vec<Value> = serde_json::from_slice(&output.stdout).unwrap();
    let texture = texture();
    let heights = texture.height_field().heights_mm.as_slice();
    let (z_lo, z_hi) = heights.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &z| {
        (lo.min(z as f64), hi.max(z as f64))
    });
    let (w, h) = SIZE;
    // The plane spans the pixel edges; the relief the pixel centres, at the heights' range.
    let plane = [
        0.5 * w as f64 * PIXEL_MM * 1e-3,
        0.5 * h as f64 * PIXEL_MM * 1e-3,
    ];
    let relief = [
        0.5 * (w - 1) as f64 * PIXEL_MM * 1e-3,
        0.5 * (h - 1) as f64 * PIXEL_MM * 1e-3,
    ];
    for (k, (r, half, z)) in [
        (&read[0], plane, (0.0, 0.0)),
        (&read[1], relief, (z_lo * 1e-3, z_hi * 1e-3)),
        (&read[2], plane, (0.0, 0.0)),
    ]
    .into_iter()
    .enumerate()
    {
        let bounds = &r["bounds"];
        let at = |i: usize, j: usize| bounds[i][j].as_f64().unwrap();
        for (axis, &half) in half.iter().enumerate() {
            assert!(
                (at(0, axis) + half).abs() < 1e-9,
                "file {k} axis {axis}: {bounds}"
            );
            assert!(
                (at(1, axis) - half).abs() < 1e-9,
                "file {k} axis {axis}: {bounds}"
            );
        }
        // The adaptive mesh keeps the highest and lowest pixels (its error is 1 µm).
        assert!(
            (at(0, 2) - z.0).abs() < 1.01e-6 && (at(1, 2) - z.1).abs() < 1.01e-6,
            "file {k}: {bounds} vs {z:?}"
        );
        assert_eq!(r["metallic"], 0.0);
        assert_eq!(r["roughness"], 1.0);
        assert_eq!(r["base_colour_size"], serde_json::json!([w, h]));
    }
    assert_eq!(read[0]["vertices"], 4);
    assert_eq!(read[0]["faces"], 2);
}
