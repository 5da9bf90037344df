//! The project's own renderer of a measured material ([`render`]): a [`Texture`] — normals,
//! albedo (the diffuse colour) and, when it has them, its specular maps — lit by any
//! [`LightModel`], with the model of [`super`] and the orthographic view along `+z`. What the
//! relighting check compares with images the scan never saw, and what the glTF export is
//! compared with.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::model::Lobe;
use super::Emitters;
use crate::grid::Grid;
use crate::lights::LightModel;
use crate::texture::Texture;

/// One linear RGB image per light of `lights`:
/// `I_c = ρ_c max(0, s·n) + E · π D G₂ F / (4 n·v)` per pixel (the module doc of [`super`]),
/// with the irradiance vector `s = E l` of [`crate::lights`] evaluated at the surface point
/// `(x, y, h)` (the texture's height, mm), and no specular term for a texture without
/// reflectance maps (Lambertian). No shadows are cast, no noise is added, values are not clamped.
pub fn render(texture: &Texture, lights: &LightModel) -> Vec<Grid<[f32; 3]>> {
    let emitters = Emitters::new(lights);
    let (width, height) = texture.size();
    let plane = texture.plane();
    let heights = &texture.height_field().heights_mm;
    let (normals, albedo) = (texture.normals(), texture.albedo());
    let maps = texture.reflectance();
    (0..emitters.len())
        .map(|k| {
            let mut pixels = vec![[0f32; 3]; width * height];
            pixels
                .par_chunks_mut(width)
                .enumerate()
                .for_each(|(row, out)| {
                    for (col, pixel) in out.iter_mut().enumerate() {
                        let (x, y) = plane.position_mm(col, row);
                        let point = Vector3::new(x, y, *heights.get(col, row) as f64);
                        let s = emitters.irradiance(k, &point);
                        let n = *normals.get(col, row);
                        let cosine = (s[0] * n[0] + s[1] * n[1] + s[2] * n[2]).max(0.0);
                        let specular = maps.map_or(0.0, |maps| {
                            let lobe = Lobe {
                                f0: *maps.specular().get(col, row),
                                roughness: *maps.roughness().get(col, row),
                            };
                            let e = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                            if e > 0.0 {
                                lobe.radiance(e, n, s.map(|c| c / e))
                            } else {
                                0.0
                            }
                        });
                        let a = albedo.get(col, row);
                        *pixel = [0, 1, 2].map(|c| a[c] * cosine + specular);
                    }
                });
            Grid::from_vec(width, height, pixels).expect("one pixel per cell")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heightfield::HeightField;
    use crate::texture::{Provenance, Reflectance};

    #[test]
    fn a_flat_glossy_card_under_a_distant_light_is_albedo_times_cosine_plus_the_lobe() {
        let (w, h) = (6, 4);
        let n = [0.2f32, -0.1, (1.0f32 - 0.05).sqrt()];
        let texture = Texture::new(
            HeightField::square(Grid::filled(w, h, 0.0), 0.01),
            Grid::filled(w, h, n),
            Grid::filled(w, h, [0.5, 0.25, 0.125]),
            Provenance::new("test"),
        )
        .unwrap()
        .with_reflectance(Some(Reflectance::uniform((w, h), 0.05, 0.4).unwrap()))
        .unwrap();
        let l = Vector3::new(0.3, 0.2, 0.9).normalize();
        let images = render(
            &texture,
            &LightModel::Distant {
                directions: vec![l],
            },
        );
        let l = [l.x as f32, l.y as f32, l.z as f32];
        let cosine = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
        let lobe = Lobe {
            f0: 0.05,
            roughness: 0.4,
        };
        let specular = lobe.radiance(1.0, n, l);
        assert!(specular > 0.01);
        let pixel = images[0].get(3, 2);
        for (c, a) in [0.5f32, 0.25, 0.125].into_iter().enumerate() {
            assert!((pixel[c] - (a * cosine + specular)).abs() < 1e-6);
        }
    }
}
