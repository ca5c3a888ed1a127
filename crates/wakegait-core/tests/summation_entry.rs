//! The one summation entry point `biot_savart::induced_velocity_with` (DESIGN.md §6, issue 13).
//!
//! What it proves: the method table of `biot_savart::SumOptions` (module docs of
//! `biot_savart/sum.rs`) holds — Direct × {F64, F32} are the direct kernels, Treecode is the
//! treecode in either precision, and Auto switches at N·M ≥ its `f64_direct` threshold for F64
//! and at N·M ≥ `f32_direct` for F32, by default those of the SIMD path in use
//! (`AutoThresholds::for_path`, checked for every path) — and that the entry point's
//! output is **bitwise** that of the kernel it names (it adds no arithmetic). The defaults are
//! those the wake documents (Lamb–Oseen r_c = 0.01 m, Auto, F32). Case: 300 random targets ×
//! 900 random segments in the unit cube (`kernel_throughput_case(300, 900, 5)`), so
//! N·M = 270 000.

use wakegait_core::biot_savart::{
    CoreModel, Points, Precision, Segments, SumMethod, SumOptions, induced_velocity,
    induced_velocity_f32, induced_velocity_with,
};
use wakegait_core::fixtures::kernel_throughput_case;
use wakegait_core::simd::{SimdPath, simd_path};
use wakegait_core::treecode::{
    AutoThresholds, Summation, TreecodeParams, induced_velocity_treecode,
};

fn with(segs: &Segments, pts: &Points, opts: &SumOptions) -> Vec<[f64; 3]> {
    let mut out = vec![[f64::NAN; 3]; pts.len()];
    induced_velocity_with(segs, pts, opts, &mut out);
    out
}

#[test]
fn entry_point_runs_the_kernel_its_method_names() {
    let (segs, pts) = kernel_throughput_case(300, 900, 5);
    let core = CoreModel::default();
    let tree = TreecodeParams::default();
    let mut direct64 = vec![[0.0; 3]; pts.len()];
    induced_velocity(&segs, &pts, core, &mut direct64);
    let mut direct32 = vec![[0.0; 3]; pts.len()];
    induced_velocity_f32(&segs, &pts, core, &mut direct32);
    let mut treecode = vec![[0.0; 3]; pts.len()];
    induced_velocity_treecode(&segs, &pts, core, &tree, &mut treecode);
    // The three methods differ (round-off at least), so equality below identifies the method.
    assert_ne!(direct64, direct32);
    assert_ne!(direct64, treecode);

    let n = (segs.len() * pts.len()) as f64;
    // Thresholds f64 = a, f32 = 100 a.
    let auto = |a: f64| Summation::Auto {
        thresholds: Some(AutoThresholds {
            f64_direct: a,
            f32_direct: 100.0 * a,
        }),
        tree,
    };
    let cases = [
        (Summation::Direct, Precision::F64, SumMethod::DirectF64),
        (Summation::Direct, Precision::F32, SumMethod::DirectF32),
        (
            Summation::Treecode(tree),
            Precision::F64,
            SumMethod::Treecode(tree),
        ),
        (
            Summation::Treecode(tree),
            Precision::F32,
            SumMethod::Treecode(tree),
        ),
        // F64: the tree from N·M = f64_direct on.
        (auto(n), Precision::F64, SumMethod::Treecode(tree)),
        (auto(n.next_up()), Precision::F64, SumMethod::DirectF64),
        // F32: from N·M = f32_direct on.
        (auto(n), Precision::F32, SumMethod::DirectF32),
        (auto(n / 100.0), Precision::F32, SumMethod::Treecode(tree)),
        (
            auto((n / 100.0).next_up()),
            Precision::F32,
            SumMethod::DirectF32,
        ),
    ];
    for (summation, precision, method) in cases {
        let opts = SumOptions {
            core,
            summation,
            precision,
        };
        assert_eq!(
            opts.method(segs.len(), pts.len()),
            method,
            "{summation:?} {precision:?}"
        );
        let expected = match method {
            SumMethod::DirectF64 => &direct64,
            SumMethod::DirectF32 => &direct32,
            SumMethod::Treecode(_) => &treecode,
        };
        assert_eq!(
            &with(&segs, &pts, &opts),
            expected,
            "{summation:?} {precision:?}"
        );
    }
}

#[test]
fn defaults_are_the_wakes() {
    let d = SumOptions::default();
    assert_eq!(d.core, CoreModel::LambOseen { radius: 0.01 });
    assert_eq!(d.summation, Summation::default());
    assert_eq!(d.precision, Precision::F32);
    assert_eq!(
        SumOptions::direct_f64(CoreModel::None).method(10, 10),
        SumMethod::DirectF64
    );
    // The wake's re-export is the same item.
    assert_eq!(wakegait_core::wake::Precision::F64, Precision::F64);
}

#[test]
fn empty_inputs_give_empty_or_zero_output() {
    let (segs, pts) = kernel_throughput_case(20, 30, 2);
    for precision in [Precision::F64, Precision::F32] {
        for summation in [
            Summation::Direct,
            Summation::Treecode(TreecodeParams::default()),
        ] {
            let opts = SumOptions {
                core: CoreModel::default(),
                summation,
                precision,
            };
            assert!(with(&segs, &Points::default(), &opts).is_empty());
            let none = with(&Segments::default(), &pts, &opts);
            assert!(
                none.iter().all(|u| *u == [0.0; 3]),
                "{summation:?} {precision:?}"
            );
        }
    }
}

/// `Auto` without explicit thresholds takes the row of the path in use, and on every path
/// switches exactly at that row's thresholds (so a forced path chooses the same on every
/// machine); the rows are positive and the f32 one is never below the f64 one (the f32 direct
/// sum is never slower than the f64 one).
#[test]
fn auto_takes_the_thresholds_of_the_path() {
    let tree = TreecodeParams::default();
    let auto = Summation::default();
    assert_eq!(
        auto,
        Summation::Auto {
            thresholds: None,
            tree
        }
    );
    for path in SimdPath::ALL {
        let t = AutoThresholds::for_path(path);
        assert!(
            t.f64_direct > 0.0 && t.f32_direct >= t.f64_direct,
            "{path}: {t:?}"
        );
        for (precision, at) in [
            (Precision::F64, t.f64_direct),
            (Precision::F32, t.f32_direct),
        ] {
            // n_segments × 1 target = at exactly (the thresholds are integers).
            let n = at as usize;
            assert_eq!(n as f64, at);
            assert_eq!(
                auto.tree_on(path, n, 1, precision),
                Some(tree),
                "{path} {precision:?}"
            );
            assert_eq!(
                auto.tree_on(path, n - 1, 1, precision),
                None,
                "{path} {precision:?}"
            );
            let opts = SumOptions {
                core: CoreModel::default(),
                summation: auto,
                precision,
            };
            assert_eq!(opts.method_on(path, n, 1), SumMethod::Treecode(tree));
        }
    }
    let here = AutoThresholds::for_path(simd_path());
    for precision in [Precision::F64, Precision::F32] {
        let n = here.for_precision(precision) as usize;
        assert_eq!(auto.tree_for(n, 1, precision), Some(tree));
        assert_eq!(auto.tree_for(n - 1, 1, precision), None);
    }
}
