//! The measured material under lights the scan never saw (`microtexture::sim::relighting`):
//! rendered matte and glossy materials — GGX highlights (the model the reflectance fit assumes)
//! and a Blinn–Phong one (a model it does not) — captured under the 8-LED ring and the two-ring
//! device (8-bit sRGB, noise σ 0.003, cast shadows), solved, fitted, and rendered under seven
//! held-out LEDs by the project's renderer; compared with the held-out images beside the same
//! scan's Lambertian-only material. The table the README quotes is
//! `microtexture eval-diligent --relight --markdown`.

use microtexture::sim::elevations::Device;
use microtexture::sim::relighting::{measure, Relighting, Shape, CASES};
use microtexture::solve::Solver;

/// The solver whose shared lobe the fit falls back on.
fn auto() -> Solver {
    "auto".parse().unwrap()
}

fn print(m: &Relighting) {
    eprintln!(
        "{:<24} {:>2} LEDs: RMSE/σ material {:.2}, Lambertian only {:.2}, truth rendered {:.2}, maps on true normals {:.2}; roughness {:.3} (truth {}); peak weight/Ȳ median {:.3} (truth {}); own lobe {:.0} %; fit {:.0} ms, solve {:.0} ms",
        m.case,
        m.lights,
        m.material_ratio(),
        m.lambertian_ratio(),
        m.reference_ratio(),
        m.true_normals_ratio(),
        m.roughness_median,
        m.truth.map_or("-".into(), |l| format!("{:.3}", l.roughness)),
        m.peak_weight_median,
        m.truth.map_or("0".into(), |l| format!("{:.3}", l.peak_weight() as f64 / m.mean_grey_albedo)),
        100.0 * m.confident_share,
        m.fit_ms,
        m.solve_ms
    );
}

#[test]
fn roughness_is_recovered_within_15_percent_the_peak_within_2x_and_matte_stays_matte() {
    for device in [Device::OneRing, Device::TwoRings] {
        for case in &CASES {
            let m = measure(case, device, (320, 240), auto()).unwrap();
            print(&m);
            match case.highlight {
                None => {
                    // A matte surface gets no lobe (peak weight ≤ 0.02 of the albedo), and its
                    // relit images are as good as the Lambertian ones: the same material.
                    assert!(m.peak_weight_median <= 0.02, "{}", m.peak_weight_median);
                    assert!(
                        m.material_ratio() <= 1.02 * m.lambertian_ratio(),
                        "{}: {} vs {}",
                        m.case,
                        m.material_ratio(),
                        m.lambertian_ratio()
                    );
                }
                Some(highlight) => {
                    // GGX: the roughness within 15 % in glTF units (the bar).
                    if highlight.shape == Shape::Ggx {
                        let error = m.roughness_error().unwrap();
                        assert!(error <= 0.15, "{}: roughness error {error}", m.case);
                    }
                    // The lobe is found, within a factor of two of the truth's peak.
                    let truth = m.truth.unwrap().peak_weight() as f64 / m.mean_grey_albedo;
                    assert!(
                        (0.5 * truth..2.0 * truth).contains(&m.peak_weight_median),
                        "{}: peak {} vs {truth}",
                        m.case,
                        m.peak_weight_median
                    );
                }
            }
        }
    }
}

/// A real topography: the Wyko OPD interferometer file of the instrument data (640 × 480
/// square pixels, its non-measured points filled by Laplace interpolation), halved to 320 × 240,
/// as the relief of a grey material, matte and with a GGX highlight (gloss 0.2, shininess 60),
/// captured under the 8-LED ring.
#[test]
#[ignore = "needs ../shared (the instrument files)"]
fn a_real_instruments_topography_relights_with_its_measured_roughness_and_stays_matte_when_matte() {
    use microtexture::formats::source::{open_complete_texture, OpenOptions};
    use microtexture::sim::relighting::{measure_height_field, Highlight};
    let shared = microtexture_e2e::shared_data().expect("../shared is needed by this test");
    let path = shared.join("data/instruments/opd-1.opd");
    let (texture, fill) = open_complete_texture(&path, &OpenOptions::default()).unwrap();
    assert!(
        fill.is_some_and(|f| f.points > 0),
        "the file has non-measured points"
    );
    let texture = texture.downsampled(2).unwrap();
    let grey = [0.4; 3];
    let matte = measure_height_field(
        "opd matte",
        texture.height_field(),
        grey,
        None,
        Device::OneRing,
        auto(),
    )
    .unwrap();
    print(&matte);
    assert!(
        matte.peak_weight_median <= 0.02,
        "{}",
        matte.peak_weight_median
    );
    assert!(matte.material_ratio() <= 1.02 * matte.lambertian_ratio());
    let highlight = Highlight {
        shape: Shape::Ggx,
        gloss: 0.2,
        shininess: 60.0,
    };
    let glossy = measure_height_field(
        "opd ggx 0.2@60",
        texture.height_field(),
        grey,
        Some(highlight),
        Device::OneRing,
        auto(),
    )
    .unwrap();
    print(&glossy);
    let error = glossy.roughness_error().unwrap();
    assert!(error <= 0.15, "roughness error {error}");
    assert!(
        glossy.material_ratio() < glossy.lambertian_ratio(),
        "the measured material relights closer than the Lambertian one"
    );
}
