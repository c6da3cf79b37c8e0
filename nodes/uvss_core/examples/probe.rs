use uvss_core::sim::paper::{run_case, PaperCase};
fn main() {
    for case in PaperCase::all() {
        let r = run_case(case, &case.default_set(), 1000.0).unwrap();
        let m = r.metrics;
        println!(
            "{:28} C={:.2} mu={:.3} os={:.4} static={:.5} tail={:.4} settle={:.3} cyc={}",
            case.file_stem(),
            m.c_final,
            m.mu_final,
            m.overshoot,
            m.static_error,
            m.tail_error,
            m.settle_time,
            m.cycles
        );
    }
}
