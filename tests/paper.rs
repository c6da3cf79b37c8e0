//! Issue 2 acceptance: `uvss paper`'s table against the paper's bounds, computed by the same
//! library functions the command uses. Tolerances are the issue's; the reference numbers are the
//! study in `shared/design/self-tuning.md` §4 (light C ≈ 8.4, heavy C ≈ 6, μ ≈ 0.89).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use uvss_cli::{paper_sets, run_paper, PaperRow};
use uvss_core::sim::sensing::Sensing;

fn rows() -> Vec<PaperRow> {
    let sets = paper_sets(None, None).unwrap();
    run_paper(&sets, 1000.0, &Sensing::default(), &mut || {})
        .unwrap()
        .iter()
        .map(PaperRow::from)
        .collect()
}

fn find<'a>(rows: &'a [PaperRow], vehicle: &str, drag: &str, thruster: &str) -> &'a PaperRow {
    rows.iter()
        .find(|r| r.vehicle == vehicle && r.drag == drag && r.thruster == thruster)
        .unwrap()
}

#[test]
fn ideal_thrusters_meet_the_paper_bounds() {
    let rows = rows();
    for drag in ["quadratic", "linear"] {
        let light = find(&rows, "light", drag, "ideal");
        let heavy = find(&rows, "heavy", drag, "ideal");
        assert!(
            (7.0..=9.5).contains(&light.c_final),
            "{drag} light C {}",
            light.c_final
        );
        assert!(
            (4.5..=6.8).contains(&heavy.c_final),
            "{drag} heavy C {}",
            heavy.c_final
        );
        assert!(light.c_final > heavy.c_final);
        for r in [light, heavy] {
            assert!(r.overshoot < 0.01, "{r:?}");
            assert!(r.settle_time < 1.2, "{r:?}");
        }
    }
}

#[test]
fn ideal_thrusters_error_after_three_seconds_is_under_a_thousandth_of_the_step() {
    let sets = paper_sets(None, None).unwrap();
    for run in run_paper(&sets, 1000.0, &Sensing::default(), &mut || {}).unwrap() {
        if run.case.thruster.name() == "ideal" {
            assert!(
                run.metrics.tail_error < 0.001,
                "{}: {}",
                run.case.file_stem(),
                run.metrics.tail_error
            );
        }
    }
}

#[test]
fn ideal_thrusters_mu_final_is_within_five_hundredths_of_mu_max() {
    let rows = rows();
    for r in rows.iter().filter(|r| r.thruster == "ideal") {
        assert!((r.mu_final - 0.9).abs() <= 0.05, "{r:?}");
    }
}

#[test]
fn adaptive_thrusters_with_wrong_nominal_parameters_meet_the_bounds() {
    let rows = rows();
    for drag in ["quadratic", "linear"] {
        for vehicle in ["light", "heavy"] {
            let ideal = find(&rows, vehicle, drag, "ideal");
            let r = find(&rows, vehicle, drag, "adaptive");
            assert!((r.mu_final - 0.9).abs() <= 0.07, "{r:?}");
            assert!(
                (r.c_final / ideal.c_final - 1.0).abs() <= 0.15,
                "{r:?} vs {ideal:?}"
            );
            assert!(r.overshoot < 0.02, "{r:?}");
            assert!(r.static_error < 0.001, "{r:?}");
        }
    }
}

#[test]
fn the_paper_run_is_deterministic() {
    assert_eq!(rows(), rows());
}
