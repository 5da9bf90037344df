//! Which outputs a run writes: the files of a texture's output folder ([`OUTPUT_FILES`]) and
//! whether `report.json` carries the default analysis — one selection ([`Outputs`]) that the
//! command line's `--outputs` and `--meshes`, the C ABI and the C# shim all spell in the same
//! text form.
//!
//! Text form of [`Outputs`]: comma-separated items applied left to right; an item adds, `-item`
//! takes away, and a list whose first item takes away starts from `all`. Items: a file name of
//! [`OUTPUT_FILES`] (`mesh.obj` brings its material `mesh.mtl`; `report.json` is always written
//! and may not be named), or a group — `all` (the default: every file and the analysis), `maps`
//! (the normal, albedo and height maps, and the specular maps of a texture that has them:
//! `roughness.png`, `specular.png`, `orm.png`, `reflectance.tiff`), `diagnostics` (`residual.tiff`, `confidence.tiff`,
//! `solver_model.png`),
//! `meshes` (`obj`, `ply`, `stl`), `obj`, `ply`, `stl`, `preview`, `analysis`.

use std::fmt;
use std::str::FromStr;

/// Every file a texture's output folder can hold, in the order `report.json` lists them.
pub const OUTPUT_FILES: &[&str] = &[
    "normals.tiff",
    "normals.png",
    "albedo.png",
    "height.tiff",
    "height.png",
    "roughness.png",
    "specular.png",
    "orm.png",
    "reflectance.tiff",
    "residual.tiff",
    "confidence.tiff",
    "solver_model.png",
    "mesh.obj",
    "mesh.mtl",
    "mesh.ply",
    "mesh.stl",
    "preview.png",
    "report.json",
];

/// The files only a reconstruction's diagnostics add.
pub(crate) const DIAGNOSTIC_FILES: [&str; 3] =
    ["residual.tiff", "confidence.tiff", "solver_model.png"];

/// The files only a texture with specular maps adds ([`crate::texture::Reflectance`]).
pub(crate) const REFLECTANCE_FILES: [&str; 4] = [
    "roughness.png",
    "specular.png",
    "orm.png",
    "reflectance.tiff",
];

/// The files of the `maps` group.
const MAP_FILES: [&str; 9] = [
    "normals.tiff",
    "normals.png",
    "albedo.png",
    "height.tiff",
    "height.png",
    "roughness.png",
    "specular.png",
    "orm.png",
    "reflectance.tiff",
];

/// Which mesh files are written. Text form (`--meshes`): `obj,ply,stl` (any subset,
/// comma-separated) or `none`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshFormats {
    /// `mesh.obj` with its material `mesh.mtl` (the albedo and the normal map as textures).
    pub obj: bool,
    /// `mesh.ply`: binary, with vertex colours and UVs.
    pub ply: bool,
    /// `mesh.stl`: binary.
    pub stl: bool,
}

impl MeshFormats {
    /// Every mesh format.
    pub const ALL: MeshFormats = MeshFormats {
        obj: true,
        ply: true,
        stl: true,
    };
    /// No mesh file.
    pub const NONE: MeshFormats = MeshFormats {
        obj: false,
        ply: false,
        stl: false,
    };

    /// Whether any mesh file is written.
    pub fn any(self) -> bool {
        self.obj || self.ply || self.stl
    }

    /// The names of the formats, as the text form lists them.
    pub fn names(self) -> Vec<&'static str> {
        [("obj", self.obj), ("ply", self.ply), ("stl", self.stl)]
            .into_iter()
            .filter_map(|(name, on)| on.then_some(name))
            .collect()
    }

    /// The files of these formats.
    fn files(self) -> Vec<&'static str> {
        let mut files = Vec::new();
        if self.obj {
            files.extend(["mesh.obj", "mesh.mtl"]);
        }
        if self.ply {
            files.push("mesh.ply");
        }
        if self.stl {
            files.push("mesh.stl");
        }
        files
    }
}

impl Default for MeshFormats {
    fn default() -> MeshFormats {
        MeshFormats::ALL
    }
}

impl fmt::Display for MeshFormats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.names().as_slice() {
            [] => f.write_str("none"),
            names => f.write_str(&names.join(",")),
        }
    }
}

impl FromStr for MeshFormats {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim() == "none" {
            return Ok(MeshFormats::NONE);
        }
        let mut formats = MeshFormats::NONE;
        for name in s.split(',').map(str::trim) {
            let format = match name {
                "obj" => &mut formats.obj,
                "ply" => &mut formats.ply,
                "stl" => &mut formats.stl,
                _ => {
                    return Err(format!(
                        "`{s}`: expected `none` or mesh formats among obj, ply, stl separated by commas (e.g. `obj,stl`)"
                    ))
                }
            };
            *format = true;
        }
        Ok(formats)
    }
}

/// The outputs a run writes (module doc); the default is every one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outputs {
    /// Bit `i`: `OUTPUT_FILES[i]` is written (`report.json`'s bit is always set).
    files: u32,
    /// `report.json` carries the default analysis.
    analysis: bool,
}

impl Outputs {
    /// Every file and the analysis.
    pub const ALL: Outputs = Outputs {
        files: (1 << OUTPUT_FILES.len()) - 1,
        analysis: true,
    };

    /// Whether `file` (one of [`OUTPUT_FILES`]) is written.
    pub fn contains(self, file: &str) -> bool {
        bit(file).is_some_and(|b| self.files & b != 0)
    }

    /// Whether `report.json` carries the default analysis.
    pub fn analysis(self) -> bool {
        self.analysis
    }

    /// The mesh files written.
    pub fn mesh_formats(self) -> MeshFormats {
        MeshFormats {
            obj: self.contains("mesh.obj"),
            ply: self.contains("mesh.ply"),
            stl: self.contains("mesh.stl"),
        }
    }

    /// These outputs with no mesh file but those of `formats` (the command line's `--meshes`
    /// and the C ABI's per-format flags narrow a selection this way).
    pub fn with_meshes_only(self, formats: MeshFormats) -> Outputs {
        let mut outputs = self;
        for file in MeshFormats::ALL.files() {
            if !formats.files().contains(&file) {
                outputs.files &= !bit(file).expect("a mesh file");
            }
        }
        outputs
    }

    /// The files written, in the order of [`OUTPUT_FILES`]; without `diagnostics` (a texture
    /// that is not a reconstruction) the diagnostic maps are left out.
    pub fn files(self, diagnostics: bool) -> Vec<&'static str> {
        OUTPUT_FILES
            .iter()
            .copied()
            .filter(|f| self.contains(f))
            .filter(|f| diagnostics || !DIAGNOSTIC_FILES.contains(f))
            .collect()
    }

    /// The files and the analysis flag an item of the text form stands for, or `None`.
    fn item(name: &str) -> Option<Outputs> {
        let of = |files: &[&str], analysis: bool| Outputs {
            files: files.iter().map(|f| bit(f).expect("an output file")).sum(),
            analysis,
        };
        Some(match name {
            "all" => Outputs::ALL,
            "maps" => of(&MAP_FILES, false),
            "diagnostics" => of(&DIAGNOSTIC_FILES, false),
            "meshes" => of(&MeshFormats::ALL.files(), false),
            "obj" | "mesh.obj" | "mesh.mtl" => of(&["mesh.obj", "mesh.mtl"], false),
            "ply" => of(&["mesh.ply"], false),
            "stl" => of(&["mesh.stl"], false),
            "preview" => of(&["preview.png"], false),
            "analysis" => of(&[], true),
            "report.json" => return None,
            file => of(&[OUTPUT_FILES.iter().find(|f| **f == file)?], false),
        })
    }
}

/// The bit of `file` in [`Outputs::files`].
fn bit(file: &str) -> Option<u32> {
    OUTPUT_FILES.iter().position(|f| *f == file).map(|i| 1 << i)
}

impl Default for Outputs {
    fn default() -> Outputs {
        Outputs::ALL
    }
}

impl FromStr for Outputs {
    type Err = String;
    fn from_str(s: &str) -> Result<Outputs, String> {
        let items: Vec<&str> = s.split(',').map(str::trim).collect();
        let report = bit("report.json").expect("an output file");
        let mut outputs = if items[0].starts_with('-') {
            Outputs::ALL
        } else {
            Outputs {
                files: report,
                analysis: false,
            }
        };
        for item in items {
            let (remove, name) = match item.strip_prefix('-') {
                Some(name) => (true, name.trim()),
                None => (false, item),
            };
            let Some(selected) = Outputs::item(name) else {
                return Err(format!(
                    "`{item}` in `{s}`: expected output files ({}; report.json is always \
                     written) or groups (all, maps, diagnostics, meshes, obj, ply, stl, preview, \
                     analysis), comma-separated, each optionally preceded by `-` to leave it out \
                     (e.g. `maps,stl` or `-meshes,-preview`)",
                    OUTPUT_FILES[..OUTPUT_FILES.len() - 1].join(", ")
                ));
            };
            if remove {
                outputs.files &= !selected.files | report;
                outputs.analysis &= !selected.analysis;
            } else {
                outputs.files |= selected.files;
                outputs.analysis |= selected.analysis;
            }
        }
        Ok(outputs)
    }
}

impl fmt::Display for Outputs {
    /// `all`, or the files (`mesh.mtl` implied by `mesh.obj`) then `analysis`, comma-separated.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if *self == Outputs::ALL {
            return f.write_str("all");
        }
        let mut items: Vec<&str> = self
            .files(true)
            .into_iter()
            .filter(|file| !matches!(*file, "mesh.mtl" | "report.json"))
            .collect();
        if self.analysis {
            items.push("analysis");
        }
        if items.is_empty() {
            // Only report.json: remove everything else.
            return f.write_str("-all");
        }
        f.write_str(&items.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_formats_read_and_print_as_the_command_line_writes_them() {
        for text in ["obj,ply,stl", "none", "stl", "obj,stl"] {
            let formats: MeshFormats = text.parse().unwrap();
            assert_eq!(formats.to_string(), text);
        }
        assert_eq!(
            "ply, obj".parse(),
            Ok(MeshFormats {
                stl: false,
                ..MeshFormats::ALL
            })
        );
        let error = "obj,fbx".parse::<MeshFormats>().unwrap_err();
        assert!(
            error.contains("`obj,fbx`") && error.contains("obj, ply, stl"),
            "{error}"
        );
        assert!("".parse::<MeshFormats>().is_err());
    }

    #[test]
    fn items_add_removals_take_away_and_a_leading_removal_starts_from_everything() {
        let maps_and_stl: Outputs = "maps,stl".parse().unwrap();
        assert_eq!(
            maps_and_stl.files(true),
            [
                "normals.tiff",
                "normals.png",
                "albedo.png",
                "height.tiff",
                "height.png",
                "roughness.png",
                "specular.png",
                "orm.png",
                "reflectance.tiff",
                "mesh.stl",
                "report.json"
            ]
        );
        assert!(!maps_and_stl.analysis());

        let no_meshes: Outputs = "-meshes, -preview".parse().unwrap();
        assert_eq!(no_meshes.mesh_formats(), MeshFormats::NONE);
        assert!(!no_meshes.contains("preview.png") && no_meshes.contains("residual.tiff"));
        assert!(no_meshes.analysis());

        let obj: Outputs = "height.tiff,mesh.obj,analysis".parse().unwrap();
        assert_eq!(
            obj.files(true),
            ["height.tiff", "mesh.obj", "mesh.mtl", "report.json"]
        );
        // Left to right: the later item wins.
        let readded: Outputs = "-analysis,analysis".parse().unwrap();
        assert_eq!(readded, Outputs::ALL);
        // The report cannot be removed.
        let report_only: Outputs = "-all".parse().unwrap();
        assert_eq!(report_only.files(true), ["report.json"]);
    }

    #[test]
    fn a_selection_prints_as_text_that_reads_back_as_itself() {
        for text in [
            "all",
            "-all",
            "maps",
            "height.tiff,mesh.obj,analysis",
            "-stl",
            "diagnostics,preview",
        ] {
            let outputs: Outputs = text.parse().unwrap();
            assert_eq!(
                outputs.to_string().parse::<Outputs>(),
                Ok(outputs),
                "{text}"
            );
        }
    }

    #[test]
    fn diagnostics_are_left_out_of_a_texture_that_is_not_a_reconstruction() {
        let files = Outputs::ALL.files(false);
        assert_eq!(files.len(), OUTPUT_FILES.len() - DIAGNOSTIC_FILES.len());
        assert!(DIAGNOSTIC_FILES.iter().all(|f| !files.contains(f)));
    }

    #[test]
    fn per_format_mesh_flags_narrow_a_selection_without_adding_to_it() {
        let stl = "stl".parse().unwrap();
        assert_eq!(
            Outputs::ALL.with_meshes_only(stl).mesh_formats(),
            MeshFormats {
                obj: false,
                ply: false,
                stl: true
            }
        );
        let maps: Outputs = "maps".parse().unwrap();
        assert_eq!(maps.with_meshes_only(stl), maps);
    }

    #[test]
    fn unknown_items_and_the_report_are_refused_with_the_valid_names() {
        for text in ["maps,fbx", "report.json", "", "maps,,stl", "-"] {
            let error = text.parse::<Outputs>().unwrap_err();
            assert!(
                error.contains("height.tiff") && error.contains("meshes"),
                "{text}: {error}"
            );
        }
    }
}
