//! What the figures show: the paper's Fig. 1–3 and an overview of its table, and per DOF of a
//! bag the stacked step response and tuning. Drawn by [`crate::plot`].

use uvss_core::presets::{DragLaw, PaperVehicle};
use uvss_core::sim::metrics::Sample;
use uvss_core::sim::paper::{PaperRun, ThrusterCase};

use crate::plot::{Figure, Line, Marker, Panel, BLUE, GREEN, ORANGE, RED};

const TIME: &str = "t [s]";

/// Unit of a DOF's velocity: linear DOFs in m/s, rotational ones in rad/s.
pub fn velocity_unit(dof: &str) -> &'static str {
    match dof {
        "roll" | "pitch" | "yaw" => "rad/s",
        _ => "m/s",
    }
}

/// Times at which adaptation stopped (C frozen, or tuning ended because sliding was lost).
pub fn freeze_times(samples: &[Sample]) -> Vec<f64> {
    samples
        .windows(2)
        .filter(|w| !w[0].stopped && w[1].stopped)
        .map(|w| w[1].t)
        .collect()
}

fn series(samples: &[Sample], get: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|x| (x.t, get(x))).collect()
}

/// μ as two lines: while it steers C, and after adaptation stopped, when it no longer does.
fn mu_lines(samples: &[Sample], label: &str, color: plotters::style::RGBColor) -> [Line; 2] {
    let part = |used: bool| series(samples, |x| if x.stopped != used { x.mu } else { f64::NAN });
    [
        Line {
            label: label.to_string(),
            color,
            points: part(true),
            faint: false,
        },
        Line {
            label: format!("{label} after adaptation stopped (unused)"),
            color,
            points: part(false),
            faint: true,
        },
    ]
}

fn line(label: &str, color: plotters::style::RGBColor, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.to_string(),
        color,
        points,
        faint: false,
    }
}

fn frozen_marks(samples: &[Sample], who: &str, color: plotters::style::RGBColor) -> Vec<Marker> {
    freeze_times(samples)
        .into_iter()
        .map(|at| Marker {
            label: format!("{who}adaptation froze"),
            at,
            color,
        })
        .collect()
}

fn mu_max_level(mu_max: f64) -> Marker {
    Marker {
        label: format!("μ_max = {mu_max:.2}"),
        at: mu_max,
        color: GREEN,
    }
}

fn vehicle_style(v: PaperVehicle) -> (&'static str, plotters::style::RGBColor) {
    match v {
        PaperVehicle::Light => ("1: light", RED),
        PaperVehicle::Heavy => ("2: heavy", BLUE),
    }
}

/// The paper's Fig. 1–3 for one drag law and thruster case, light and heavy: `(file stem,
/// figure)`. `mu_max` of the light and the heavy vehicle's surge controller.
pub fn paper_figures(
    runs: &[&PaperRun],
    drag: DragLaw,
    thruster: ThrusterCase,
    mu_max: [f64; 2],
) -> Vec<(String, Figure)> {
    let case = format!("{} drag, {} thrusters", drag.name(), thruster.name());
    let single = |title: &str, panel: Panel| Figure {
        title: format!("{title} ({case})"),
        x_label: TIME.into(),
        panels: vec![panel],
        columns: 1,
        size: (900, 520),
    };
    let mut mu = Panel {
        y_label: "μ [–]".into(),
        ..Default::default()
    };
    let mut c = Panel {
        y_label: "C [1/s]".into(),
        ..Default::default()
    };
    let mut e = Panel {
        y_label: "e [m/s]".into(),
        ..Default::default()
    };
    for r in runs {
        let (name, color) = vehicle_style(r.case.vehicle);
        mu.lines.extend(mu_lines(&r.samples, name, color));
        let marks = frozen_marks(&r.samples, &format!("{name}: "), color);
        mu.marks.extend(marks.iter().cloned());
        c.marks.extend(marks);
        c.lines.push(line(name, color, series(&r.samples, |x| x.c)));
        e.lines.push(line(name, color, series(&r.samples, |x| x.e)));
    }
    let mut levels: Vec<f64> = mu_max.to_vec();
    levels.dedup();
    mu.levels = levels.into_iter().map(mu_max_level).collect();
    let stem = |s: &str| format!("{s}_{}_{}", drag.name(), thruster.name());
    vec![
        (stem("mu"), single("Fig. 1: μ during self-tuning", mu)),
        (stem("c"), single("Fig. 2: slope C during self-tuning", c)),
        (stem("e"), single("Fig. 3: velocity error e", e)),
    ]
}

/// The whole paper table for one drag law: a panel per vehicle and thruster case, v against
/// v_d, titled with the case's C, μ and overshoot.
pub fn paper_overview(runs: &[PaperRun], drag: DragLaw) -> (String, Figure) {
    let mut panels = Vec::new();
    for vehicle in [PaperVehicle::Light, PaperVehicle::Heavy] {
        for thruster in ThrusterCase::ALL {
            let Some(r) = runs.iter().find(|r| {
                r.case.drag == drag && r.case.vehicle == vehicle && r.case.thruster == thruster
            }) else {
                continue;
            };
            let m = &r.metrics;
            panels.push(Panel {
                title: Some(format!(
                    "{}, {}: C {:.2} 1/s, μ {:.3}, overshoot {:.2} %, static error {:.2} %",
                    vehicle.name(),
                    thruster.name(),
                    m.c_final,
                    m.mu_final,
                    100.0 * m.overshoot,
                    100.0 * m.static_error
                )),
                y_label: "v [m/s]".into(),
                lines: vec![
                    line("v", RED, series(&r.samples, |x| x.v)),
                    line("v_d", BLUE, series(&r.samples, |x| x.v_d)),
                ],
                levels: vec![],
                marks: frozen_marks(&r.samples, "", ORANGE),
            });
        }
    }
    (
        format!("overview_{}", drag.name()),
        Figure {
            title: format!(
                "Surge step −1 m/s, the paper's table ({} drag)",
                drag.name()
            ),
            x_label: TIME.into(),
            panels,
            columns: ThrusterCase::ALL.len(),
            size: (1500, 800),
        },
    )
}

/// One DOF of a bag: v against v_d, e, μ with μ_max, C; stacked on one time axis.
pub fn dof_figure(dof: &str, samples: &[Sample], mu_max: f64) -> Figure {
    let unit = velocity_unit(dof);
    let marks = || frozen_marks(samples, "", ORANGE);
    let panels = vec![
        Panel {
            y_label: format!("v [{unit}]"),
            lines: vec![
                line("v", RED, series(samples, |x| x.v)),
                line("v_d", BLUE, series(samples, |x| x.v_d)),
            ],
            marks: marks(),
            ..Default::default()
        },
        Panel {
            y_label: format!("e [{unit}]"),
            lines: vec![line("e", RED, series(samples, |x| x.e))],
            marks: marks(),
            ..Default::default()
        },
        Panel {
            y_label: "μ [–]".into(),
            lines: mu_lines(samples, "μ", RED).into(),
            levels: vec![mu_max_level(mu_max)],
            marks: marks(),
            ..Default::default()
        },
        Panel {
            y_label: "C [1/s]".into(),
            lines: vec![line("C", RED, series(samples, |x| x.c))],
            marks: marks(),
            ..Default::default()
        },
    ];
    Figure {
        title: format!("{dof}: step response and self-tuning"),
        x_label: TIME.into(),
        panels,
        columns: 1,
        size: (1000, 1100),
    }
}

/// Every DOF of a bag: v against v_d, one panel each.
pub fn bag_overview(title: &str, dofs: &[(&str, &[Sample])]) -> Figure {
    let panels = dofs
        .iter()
        .map(|&(dof, samples)| Panel {
            title: Some(dof.to_string()),
            y_label: format!("v [{}]", velocity_unit(dof)),
            lines: vec![
                line("v", RED, series(samples, |x| x.v)),
                line("v_d", BLUE, series(samples, |x| x.v_d)),
            ],
            marks: frozen_marks(samples, "", ORANGE),
            levels: vec![],
        })
        .collect();
    let columns = dofs.len().clamp(1, 2);
    let rows = dofs.len().div_ceil(columns).max(1) as u32;
    Figure {
        title: title.to_string(),
        x_label: TIME.into(),
        panels,
        columns,
        size: (700 * columns as u32, 60 + 330 * rows),
    }
}
