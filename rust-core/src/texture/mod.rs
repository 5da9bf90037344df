//! [`Texture`]: the one currency of the library — a surface's height (mm), unit normals and
//! linear RGB albedo on one pixel grid of known pixel size, with the [`Provenance`] that says
//! how it was made. Reconstruction and simulation produce Textures; export, meshing and
//! analysis ([`statistics`]) consume them, whatever made them.
//!
//! Frame as everywhere: x = columns (right), y = up (against the row index), z toward the
//! camera; heights positive toward the camera. Row 0 of every grid is the image top.

pub mod statistics;

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::{check_pixel_size_mm, HeightField};
use crate::lights::SamplePlane;

/// How a texture was made: the method, its inputs and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// What made it, e.g. `"reconstruct"` or `"synth"`.
    pub method: String,
    /// The folders it was made from (a capture, source textures); empty if none.
    pub sources: Vec<PathBuf>,
    /// The method's parameters, a JSON object with units in the names.
    pub parameters: Value,
}

impl Provenance {
    /// A provenance with no sources and no parameters.
    pub fn new(method: impl Into<String>) -> Provenance {
        Provenance {
            method: method.into(),
            sources: Vec::new(),
            parameters: json!({}),
        }
    }

    /// As written into a report.
    pub fn to_json(&self) -> Value {
        json!({
            "method": self.method,
            "sources": self.sources.iter().map(|s| s.display().to_string()).collect::<Vec<_>>(),
            "parameters": self.parameters,
        })
    }
}

/// Height, normals and albedo of one surface patch on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    height: HeightField,
    normals: Grid<[f32; 3]>,
    albedo: Grid<[f32; 3]>,
    provenance: Provenance,
}

impl Texture {
    /// Joins the maps of one surface; they must share one grid (the height field's) and the
    /// pixel size must be a positive number of mm.
    pub fn new(
        height: HeightField,
        normals: Grid<[f32; 3]>,
        albedo: Grid<[f32; 3]>,
        provenance: Provenance,
    ) -> Result<Texture> {
        let size = (height.width(), height.height());
        for (name, map_size) in [
            ("normals", (normals.width(), normals.height())),
            ("albedo", (albedo.width(), albedo.height())),
        ] {
            if map_size != size {
                return Err(Error::parameter(
                    name,
                    format!(
                        "is {}×{} but the height field is {}×{}: a texture's maps share one grid",
                        map_size.0, map_size.1, size.0, size.1
                    ),
                ));
            }
        }
        check_pixel_size_mm(height.pixel_size_mm)?;
        Ok(Texture {
            height,
            normals,
            albedo,
            provenance,
        })
    }

    /// Heights in mm with the pixel size.
    pub fn height_field(&self) -> &HeightField {
        &self.height
    }

    /// Unit normals.
    pub fn normals(&self) -> &Grid<[f32; 3]> {
        &self.normals
    }

    /// Linear RGB albedo.
    pub fn albedo(&self) -> &Grid<[f32; 3]> {
        &self.albedo
    }

    /// How the texture was made.
    pub fn provenance(&self) -> &Provenance {
        &self.provenance
    }

    /// Object-space size of one pixel, mm.
    pub fn pixel_size_mm(&self) -> f64 {
        self.height.pixel_size_mm
    }

    /// Where each pixel centre lies on the sample plane, mm.
    pub fn plane(&self) -> SamplePlane {
        self.height.plane()
    }

    /// `(columns, rows)` of the grid.
    pub fn size(&self) -> (usize, usize) {
        (self.height.width(), self.height.height())
    }
}
