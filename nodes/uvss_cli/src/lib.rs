//! The `uvss` command line: the paper experiment, benchmarks and parameter files. The commands'
//! work is in public functions so that tests call them without a process boundary.

pub mod bag_cmd;
pub mod figures;
pub mod plot;
pub mod progress;
pub mod report;

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;
use uvss_core::nalgebra::Vector6;
use uvss_core::param_file::ParamFile;
use uvss_core::presets::{paper, DragLaw, PaperVehicle, VehicleSet};
use uvss_core::sim::paper::{run_case, PaperCase, PaperRun, ThrusterCase};
use uvss_core::sim::sensing::Sensing;

/// One row of the paper table, as `--json` prints it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PaperRow {
    pub vehicle: String,
    pub drag: String,
    pub thruster: String,
    pub c_final: f64,
    pub mu_final: f64,
    pub overshoot: f64,
    pub static_error: f64,
    pub settle_time: f64,
    pub cycles: u32,
}

impl From<&PaperRun> for PaperRow {
    fn from(r: &PaperRun) -> Self {
        let m = &r.metrics;
        Self {
            vehicle: r.case.vehicle.name().into(),
            drag: r.case.drag.name().into(),
            thruster: r.case.thruster.name().into(),
            c_final: m.c_final,
            mu_final: m.mu_final,
            overshoot: m.overshoot,
            static_error: m.static_error,
            settle_time: m.settle_time,
            cycles: m.cycles,
        }
    }
}

/// Read a vehicle parameter file over `defaults`.
pub fn load_vehicle(path: &Path, defaults: &VehicleSet) -> Result<VehicleSet> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read parameter file {}", path.display()))?;
    let file = ParamFile::parse(&path.display().to_string(), &text)?;
    Ok(file.vehicle_set(defaults)?)
}

/// The same vehicle with its drag coefficients used linearly (paper eqs. 1–2).
pub fn with_linear_drag(set: &VehicleSet) -> VehicleSet {
    let mut s = set.clone();
    for i in 0..6 {
        s.vehicle.linear_damping[i] += s.vehicle.quadratic_damping[i];
        s.vehicle.quadratic_damping[i] = 0.0;
    }
    s
}

/// Vehicles for the paper table: the presets, or user files for light and heavy.
pub fn paper_sets(light: Option<&Path>, heavy: Option<&Path>) -> Result<[VehicleSet; 2]> {
    let get = |which, file: Option<&Path>| -> Result<VehicleSet> {
        let preset = paper(which, DragLaw::Quadratic);
        match file {
            Some(p) => load_vehicle(p, &preset),
            None => Ok(preset),
        }
    };
    Ok([
        get(PaperVehicle::Light, light)?,
        get(PaperVehicle::Heavy, heavy)?,
    ])
}

/// Run every case of the paper table with odometry at `rate_hz` measured as `sensing` says,
/// calling `done` after each (progress). Both vehicles' multirate predictors are modelled on the
/// light vehicle's description, as both run on its gains: what the heavy one is, the
/// controller has to find out.
pub fn run_paper(
    sets: &[VehicleSet; 2],
    rate_hz: f64,
    sensing: &Sensing,
    done: &mut dyn FnMut(),
) -> Result<Vec<PaperRun>> {
    let mut runs = Vec::new();
    for case in PaperCase::all() {
        let by_drag = |set: &VehicleSet| match case.drag {
            DragLaw::Quadratic => set.clone(),
            DragLaw::Linear => with_linear_drag(set),
        };
        let set = by_drag(
            &sets[match case.vehicle {
                PaperVehicle::Light => 0,
                PaperVehicle::Heavy => 1,
            }],
        );
        let sensing = sensing.described_by(&by_drag(&sets[0]), 0);
        runs.push(run_case(case, &set, rate_hz, &sensing)?);
        done();
    }
    Ok(runs)
}

/// The table as text.
pub fn render_table(rows: &[PaperRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| vehicle | drag | thruster | C final | μ final | overshoot | static error | 2 % settling | cycles |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.3} | {:.2} % | {:.3} % | {:.3} s | {} |",
            r.vehicle,
            r.drag,
            r.thruster,
            r.c_final,
            r.mu_final,
            100.0 * r.overshoot,
            100.0 * r.static_error,
            r.settle_time,
            r.cycles
        );
    }
    s
}

/// Write the CSV of one run.
pub fn write_csv(path: &Path, run: &PaperRun) -> Result<()> {
    std::fs::write(path, uvss_core::sim::metrics::samples_csv(&run.samples))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The paper's Fig. 1–3 for each drag law and thruster kind (μ(t), C(t), e(t), light and
/// heavy) and one overview of the table per drag law, as PNG and SVG. `mu_max` of the light and
/// the heavy vehicle's surge controller.
pub fn write_figures(
    dir: &Path,
    runs: &[PaperRun],
    mu_max: [f64; 2],
) -> Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    for drag in [DragLaw::Quadratic, DragLaw::Linear] {
        for thruster in ThrusterCase::ALL {
            let pick: Vec<&PaperRun> = runs
                .iter()
                .filter(|r| r.case.drag == drag && r.case.thruster == thruster)
                .collect();
            for (stem, figure) in figures::paper_figures(&pick, drag, thruster, mu_max) {
                written.extend(plot::write(&figure, &dir.join(stem))?);
            }
        }
        let (stem, figure) = figures::paper_overview(runs, drag);
        written.extend(plot::write(&figure, &dir.join(stem))?);
    }
    Ok(written)
}

/// Result of the in-process 6-DOF benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub steps: u64,
    pub seconds: f64,
    pub steps_per_second: f64,
    pub real_time_factor: f64,
}

/// Control steps per second of the 6-DOF plant with six velocity and six adaptive thruster
/// controllers at `rate_hz`, on the calling thread.
pub fn bench_vehicle(set: &VehicleSet, rate_hz: f64, steps: u64) -> Result<BenchResult> {
    use uvss_core::sim::vehicle::VehicleSim;
    let mut sim = VehicleSim::new(set, &set.real_thrusters, &set.thruster_control, rate_hz, 4)?;
    // A step in every DOF at once, then back: all twelve controllers switch and adapt.
    let step = Vector6::from([-1.0, 0.3, 0.2, 0.1, 0.1, 0.3]);
    let zero = Vector6::zeros();
    let start = std::time::Instant::now();
    let mut checksum = 0.0;
    for k in 0..steps {
        let sp = if (k / 5000) % 2 == 0 { &step } else { &zero };
        let out = sim.step(sp);
        checksum += out[0].vss.c;
    }
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(checksum);
    let sps = steps as f64 / seconds;
    Ok(BenchResult {
        steps,
        seconds,
        steps_per_second: sps,
        real_time_factor: sps / rate_hz,
    })
}
