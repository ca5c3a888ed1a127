//! The VTK wake's rolled-up filaments (`filaments_NNNNN.vtp`, issue 18 item 4): one line per
//! filament segment with its circulation and core, read back from the written XML.

use wakegait_core::biot_savart::Segments;
use wakegait_core::kinematics::V3;
use wakegait_core::wake::rollup::filament_segments;
use wakegait_core::wake::{CoreGrowth, Rollup, Wake, WakeParams};
use wakegait_io::results::filament_polydata;
use wakegait_io::vtk::{polydata_xml, read_polydata};

#[test]
fn filament_file_carries_each_segment_with_gamma_and_core() {
    // Three rows of an 8-element wing (Γ elliptic-like, symmetric), 1 cm apart, all rolled up.
    let mut w = Wake::new(9);
    for step in 0..3 {
        let te: Vec<V3> = (0..9)
            .map(|j| V3::new(-0.01 * (2 - step) as f64, 0.04 * j as f64 - 0.16, 0.0))
            .collect();
        let s = 1.0 + 0.1 * step as f64;
        let g = [0.3, 0.6, 0.8, 0.9, 0.9, 0.8, 0.6, 0.3].map(|x| 0.1 * s * x);
        w.shed(step, &te, &g);
    }
    let params = WakeParams {
        core_growth: Some(CoreGrowth::bhagwat_leishman()),
        rollup: Some(Rollup { age: 1e-3 }),
        ..Default::default()
    };
    w.roll_up(params.rollup.as_ref().unwrap(), 1.0, 0.01, true);
    assert_eq!(w.rolled_rows(), 3);
    let mut segs = Segments::default();
    filament_segments(&w, &params, 0.03, 0.01, &mut segs);
    assert!(segs.len() >= 4, "{} filament segments", segs.len());
    let back = read_polydata(&polydata_xml(&filament_polydata(&segs)).unwrap()).unwrap();
    assert_eq!(back.lines.len(), segs.len());
    assert_eq!(back.points.len(), 2 * segs.len());
    let array = |name: &str| {
        back.cell_data
            .iter()
            .find(|a| a.name == name)
            .unwrap_or_else(|| panic!("no {name} array"))
            .values
            .clone()
    };
    let (gamma, core) = (array("gamma"), array("core_radius"));
    for i in 0..segs.len() {
        assert_eq!(back.points[2 * i], segs.a(i));
        assert_eq!(back.points[2 * i + 1], segs.b(i));
        assert_eq!(gamma[i], segs.gamma[i]);
        assert_eq!(core[i], segs.core_radius[i]);
        // The shed core (1 cm) grown for at most 30 ms (σ² grows by 4δν·age ≪ σ0²), times
        // the strain factor of filaments about as long as their lattice edges were.
        assert!(core[i] > 0.0095 && core[i] < 0.0105, "core {}", core[i]);
    }
}
