//! LEDs at two elevations against one, on rendered glossy captures with cast shadows (8-bit
//! sRGB, noise σ 0.003): the second ring's gain with the existing solvers, measured against the
//! render's analytic ground truth (`microtexture::sim::elevations`; the README's table is
//! `microtexture eval-diligent --rings --markdown`).

use microtexture::sim::elevations::{measure, Device};
use microtexture::sim::glossy::{Gloss, Material, GLOSSES};
use microtexture::solve::Solver;

/// Normal error (°) and height RMSE over the true RMS relief of each solver, per device.
fn errors(material: Material, gloss: Gloss) -> Vec<[(f64, f64); 2]> {
    Device::ALL
        .iter()
        .map(|&device| {
            let m = measure(
                material,
                gloss,
                device,
                (320, 240),
                &Solver::all().collect::<Vec<_>>(),
            )
            .unwrap();
            let pair = |s: usize| {
                (
                    m[s].mean_angular_error_deg,
                    m[s].height_rmse_mm / m[s].true_rms_mm,
                )
            };
            eprintln!(
                "{} {device:?}: least squares {:?}, robust {:?}",
                m[0].case,
                pair(0),
                pair(1)
            );
            [pair(0), pair(1)]
        })
        .collect()
}

fn assert_two_rings_win(material: Material, gloss: Gloss) {
    let devices = errors(material, gloss);
    let [one, sixteen, two] = [&devices[0], &devices[1], &devices[2]];
    for (s, solver) in ["least squares", "robust"].iter().enumerate() {
        // Measured at 640×480: two rings leave 0.17–0.35 of the one-ring normal error, and
        // 0.05–0.18 of its height error; asserted with margin.
        assert!(
            two[s].0 < 0.5 * one[s].0,
            "{solver}: normals {:.2}° with two rings vs {:.2}° with one",
            two[s].0,
            one[s].0
        );
        assert!(
            two[s].1 < 0.4 * one[s].1,
            "{solver}: height {:.2} with two rings vs {:.2} with one",
            two[s].1,
            one[s].1
        );
        // It is the second elevation, not the doubled LED count: 16 LEDs on the one ring
        // keep most of the error.
        assert!(
            two[s].0 < 0.6 * sixteen[s].0,
            "{solver}: normals {:.2}° with two rings vs {:.2}° with 16 LEDs on one",
            two[s].0,
            sixteen[s].0
        );
    }
}

#[test]
fn a_second_ring_cuts_the_normal_and_height_error_on_a_near_grey_glossy_material() {
    assert_two_rings_win(Material::Abrasive, GLOSSES[0]);
}

#[test]
fn a_second_ring_cuts_the_normal_and_height_error_on_a_coloured_glossy_material() {
    assert_two_rings_win(Material::Leather, GLOSSES[1]);
}

#[test]
fn with_two_rings_the_auto_solver_meets_the_glossy_targets_on_both_materials_and_highlights() {
    // The glossy-material targets: coloured glossy ≤ 1.5°, near-grey glossy ≤ 3°, height RMSE after
    // plane removal ≤ 30 % of the true RMS relief (measured at 640×480: 0.77°, 0.25–0.29°,
    // ≤ 4 %).
    for (material, limit_deg) in [(Material::Leather, 1.5), (Material::Abrasive, 3.0)] {
        for gloss in GLOSSES {
            let m = measure(
                material,
                gloss,
                Device::TwoRings,
                (320, 240),
                &[Solver::named("auto").unwrap()],
            )
            .unwrap()
            .remove(0);
            let height = m.height_rmse_mm / m.true_rms_mm;
            assert!(
                m.mean_angular_error_deg <= limit_deg && height <= 0.3,
                "{}: {:.2}° (limit {limit_deg}°), height {:.0} %",
                m.case,
                m.mean_angular_error_deg,
                100.0 * height
            );
        }
    }
}
