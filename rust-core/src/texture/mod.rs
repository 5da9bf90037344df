//! [`Texture`]: the one currency of the library — a surface's height (mm), unit normals and
//! linear RGB albedo on one pixel grid of known pixel size, optionally with per-pixel specular
//! maps ([`Reflectance`]), and the [`Provenance`] that says how it was made. Reconstruction and simulation produce Textures; export, meshing and
//! analysis ([`statistics`]) consume them, whatever made them.
//!
//! Frame as everywhere: x = columns (right), y = up (against the row index), z toward the
//! camera; heights positive toward the camera. Row 0 of every grid is the image top.
//!
//! A texture read from another instrument's file may have non-square pixels and non-measured
//! points (NaN heights and normals; [`HeightField`]). [`Texture::filled`] fills them by the
//! documented method ([`crate::fill`]); [`Texture::require_square`] and
//! [`Texture::require_measured`] refuse them by name where an operation needs neither.

pub mod reflectance;
pub mod statistics;

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::fill::{laplace_fill, Fill};
use crate::grid::Grid;
use crate::heightfield::{Edges, HeightField};
use crate::lights::SamplePlane;
pub use reflectance::Reflectance;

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

/// Height, normals and albedo of one surface patch on one grid, and its specular maps when it
/// has them.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    height: HeightField,
    normals: Grid<[f32; 3]>,
    albedo: Grid<[f32; 3]>,
    /// Boxed: most textures have none, and a texture travels by value.
    reflectance: Option<Box<Reflectance>>,
    provenance: Provenance,
}

impl Texture {
    /// Joins the maps of one surface; they must share one grid (the height field's) and both
    /// spacings must be positive numbers of mm.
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
        height.check_spacing()?;
        Ok(Texture {
            height,
            normals,
            albedo,
            reflectance: None,
            provenance,
        })
    }

    /// This texture with the specular maps `reflectance` (replacing any it had); they must
    /// share its grid. `None` takes them away.
    pub fn with_reflectance(mut self, reflectance: Option<Reflectance>) -> Result<Texture> {
        if let Some(maps) = &reflectance {
            if maps.size() != self.size() {
                let ((w, h), (tw, th)) = (maps.size(), self.size());
                return Err(Error::parameter(
                    "reflectance",
                    format!(
                        "maps are {w}×{h} but the height field is {tw}×{th}: a texture's maps share one grid"
                    ),
                ));
            }
        }
        self.reflectance = reflectance.map(Box::new);
        Ok(self)
    }

    /// This texture with its albedo replaced (same grid), e.g. by the diffuse colour of a
    /// reflectance fit.
    pub fn with_albedo(mut self, albedo: Grid<[f32; 3]>) -> Result<Texture> {
        if (albedo.width(), albedo.height()) != self.size() {
            return Err(Error::parameter(
                "albedo",
                format!(
                    "is {}×{} but the height field is {}×{}: a texture's maps share one grid",
                    albedo.width(),
                    albedo.height(),
                    self.size().0,
                    self.size().1
                ),
            ));
        }
        self.albedo = albedo;
        Ok(self)
    }

    /// The per-pixel specular maps, if the texture has them.
    pub fn reflectance(&self) -> Option<&Reflectance> {
        self.reflectance.as_deref()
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

    /// Its provenance, for the step that made it to add what it chose.
    pub(crate) fn provenance_mut(&mut self) -> &mut Provenance {
        &mut self.provenance
    }

    /// Object-space size of one pixel along x, mm (along y too for square pixels).
    pub fn pixel_size_mm(&self) -> f64 {
        self.height.pixel_size_mm
    }

    /// `(along x, along y)` spacing, mm.
    pub fn spacing_mm(&self) -> (f64, f64) {
        self.height.spacing_mm()
    }

    /// What the texture came from, for messages: its first source, else "the texture".
    pub fn source_name(&self) -> String {
        self.provenance
            .sources
            .first()
            .map_or("the texture".into(), |s| s.display().to_string())
    }

    /// Refuses non-square pixels for `what` (e.g. `"remix"`), naming the source and both
    /// spacings ([`HeightField::require_square`]).
    pub fn require_square(&self, what: &str) -> Result<()> {
        self.height.require_square(&self.source_name(), what)
    }

    /// Refuses non-measured points for `what`, naming the source, their number and share.
    pub fn require_measured(&self, what: &str) -> Result<()> {
        self.height.require_measured(&self.source_name(), what)
    }

    /// This texture with its non-measured points filled ([`crate::fill`]: Laplace
    /// interpolation of the heights) and the normals of the filled heights, with what the fill
    /// did; the texture itself when every point is measured. The albedo is kept (an
    /// instrument's texture has a uniform one).
    pub fn filled(&self) -> Result<(Texture, Fill)> {
        let (w, h) = self.size();
        let mut z: Vec<f64> = self
            .height
            .heights_mm
            .as_slice()
            .iter()
            .map(|&v| v as f64)
            .collect();
        let fill = laplace_fill(&mut z, (w, h), self.spacing_mm())?;
        if fill.points == 0 {
            return Ok((self.clone(), fill));
        }
        let height = HeightField {
            heights_mm: Grid::from_vec(w, h, z.into_iter().map(|v| v as f32).collect())
                .expect("one height per pixel"),
            ..self.height.clone()
        };
        let normals = height.normals(Edges::OneSided);
        let mut provenance = self.provenance.clone();
        if let Some(parameters) = provenance.parameters.as_object_mut() {
            parameters.insert("non_measured_filled".into(), fill.to_json());
        }
        Ok((
            Texture {
                height,
                normals,
                albedo: self.albedo.clone(),
                reflectance: self.reflectance.clone(),
                provenance,
            },
            fill,
        ))
    }

    /// Where each pixel centre lies on the sample plane, mm (square pixels; see
    /// [`HeightField::plane`]).
    pub fn plane(&self) -> SamplePlane {
        self.height.plane()
    }

    /// `(columns, rows)` of the grid.
    pub fn size(&self) -> (usize, usize) {
        (self.height.width(), self.height.height())
    }

    /// This texture at `factor` times the pixel size, for previews: each output pixel is the
    /// mean of a `factor` × `factor` block (height, albedo and the reflectance maps averaged,
    /// normals averaged and renormalised, as a mipmap level; over the block's measured points,
    /// NaN where it has none), whole blocks only, so up to `factor − 1` columns and
    /// rows at the right and bottom are dropped. The provenance is `"downsample"` with the
    /// factor and the source's method and parameters. Errors name `factor`: it must be at least
    /// 1 and leave at least 2 × 2 pixels.
    pub fn downsampled(&self, factor: usize) -> Result<Texture> {
        let (w, h) = self.size();
        let (dw, dh) = (w / factor.max(1), h / factor.max(1));
        if factor == 0 || dw < 2 || dh < 2 {
            return Err(Error::parameter(
                "factor",
                format!("{factor} for a {w}×{h} texture; expected 1 up to the factor leaving 2×2 pixels"),
            ));
        }
        let heights = block_means(&self.height.heights_mm.map(|&z| [z]), factor).map(|&[z]| z);
        let albedo = block_means(&self.albedo, factor);
        let normals = block_means(&self.normals, factor).map(|&[x, y, z]| {
            let length = (x * x + y * y + z * z).sqrt();
            if length.is_nan() {
                [f32::NAN; 3]
            } else if length > 0.0 {
                [x / length, y / length, z / length]
            } else {
                [0.0, 0.0, 1.0]
            }
        });
        let mut provenance = Provenance::new("downsample");
        provenance.sources = self.provenance.sources.clone();
        provenance.parameters = json!({
            "factor": factor,
            "source_method": self.provenance.method,
            "source_parameters": self.provenance.parameters,
        });
        let reflectance = self
            .reflectance()
            .map(|maps| {
                let mean =
                    |grid: &Grid<f32>| block_means(&grid.map(|&v| [v]), factor).map(|&[v]| v);
                Reflectance::new(
                    mean(maps.specular()),
                    mean(maps.roughness()),
                    maps.confidence().map(mean),
                )
            })
            .transpose()?;
        Texture::new(
            HeightField {
                heights_mm: heights,
                pixel_size_mm: self.height.pixel_size_mm * factor as f64,
                pixel_size_y_mm: self.height.pixel_size_y_mm * factor as f64,
            },
            normals,
            albedo,
            provenance,
        )?
        .with_reflectance(reflectance)
    }
}

/// The mean of each whole `factor` × `factor` block of `grid`, over the values whose
/// components are all finite (NaN where none is).
fn block_means<const N: usize>(grid: &Grid<[f32; N]>, factor: usize) -> Grid<[f32; N]> {
    Grid::from_fn(grid.width() / factor, grid.height() / factor, |col, row| {
        let (mut sum, mut count) = ([0f64; N], 0usize);
        for r in row * factor..(row + 1) * factor {
            for value in &grid.row(r)[col * factor..(col + 1) * factor] {
                if value.iter().all(|v| v.is_finite()) {
                    for (total, v) in sum.iter_mut().zip(value) {
                        *total += *v as f64;
                    }
                    count += 1;
                }
            }
        }
        if count == 0 {
            [f32::NAN; N]
        } else {
            sum.map(|total| (total / count as f64) as f32)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 7 × 5 texture with heights `col + 10·row²` mm, albedo `(col, row, 1)/10` and normals
    /// tilted along x by the column.
    fn texture() -> Texture {
        let (w, h) = (7, 5);
        let height = HeightField::square(Grid::from_fn(w, h, |c, r| (c + 10 * r * r) as f32), 0.02);
        let albedo = Grid::from_fn(w, h, |c, r| [c as f32 / 10.0, r as f32 / 10.0, 0.1]);
        let normals = Grid::from_fn(w, h, |c, _| {
            let x = c as f32 / 10.0;
            [x, 0.0, (1.0 - x * x).sqrt()]
        });
        Texture::new(height, normals, albedo, Provenance::new("test")).unwrap()
    }

    #[test]
    fn downsampling_averages_whole_blocks_at_the_coarser_pixel() {
        let coarse = texture().downsampled(2).unwrap();
        // The seventh column and fifth row make no whole block.
        assert_eq!(coarse.size(), (3, 2));
        assert_eq!(coarse.pixel_size_mm(), 0.04);
        for (c, r) in [(0, 0), (2, 0), (1, 1), (2, 1)] {
            // Mean of col over 2c, 2c+1 and of 10·row² over 2r, 2r+1.
            let expected = 2.0 * c as f64
                + 0.5
                + 10.0 * ((2 * r) as f64).powi(2) / 2.0
                + 10.0 * ((2 * r + 1) as f64).powi(2) / 2.0;
            let got = *coarse.height_field().heights_mm.get(c, r) as f64;
            assert!(
                (got - expected).abs() < 1e-5,
                "({c}, {r}): {got} vs {expected}"
            );
            let [red, green, blue] = *coarse.albedo().get(c, r);
            assert!((red as f64 - (2.0 * c as f64 + 0.5) / 10.0).abs() < 1e-6);
            assert!((green as f64 - (2.0 * r as f64 + 0.5) / 10.0).abs() < 1e-6);
            assert!((blue - 0.1).abs() < 1e-7);
            let [x, y, z] = *coarse.normals().get(c, r);
            assert!(
                ((x * x + y * y + z * z).sqrt() - 1.0).abs() < 1e-6,
                "unit normals"
            );
            assert!(x > 0.0 && y == 0.0, "tilt along x kept");
        }
        assert_eq!(coarse.provenance().method, "downsample");
        assert_eq!(coarse.provenance().parameters["factor"], 2);
        assert_eq!(coarse.provenance().parameters["source_method"], "test");
    }

    #[test]
    fn downsampling_by_one_keeps_the_maps_and_bad_factors_are_named() {
        let texture = texture();
        let same = texture.downsampled(1).unwrap();
        assert_eq!(same.height_field(), texture.height_field());
        assert_eq!(same.albedo(), texture.albedo());
        for factor in [0, 3, 100] {
            let error = texture.downsampled(factor).unwrap_err().to_string();
            assert!(error.starts_with("invalid factor:"), "{factor}: {error}");
        }
    }
}
