//! Layouts: which nodes share a process. A layout is data — a list of processes, each with its
//! members — that the launcher walks to start, supervise and stop the suite.

use std::path::Path;

use anyhow::{bail, Result};

use crate::host::{container_args, ComponentSpec};

/// Where the suite's nodes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Every node, and the recorder, in one container process (the default).
    #[default]
    Composed,
    /// One process per node.
    Isolated,
    /// The plant simulator (or, for an external vehicle, the vehicle interface and the thruster
    /// allocator) in one process, the controllers (and the recorder) in another: the
    /// simulator-host / vehicle-computer split.
    Split,
}

impl std::str::FromStr for Layout {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "composed" => Layout::Composed,
            "isolated" => Layout::Isolated,
            "split" => Layout::Split,
            other => bail!("layout `{other}`: expected composed, isolated or split"),
        })
    }
}

/// One node of the suite: its component kind, node name, own arguments and `-p` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    pub kind: String,
    pub name: String,
    pub own: Vec<String>,
    pub params: Vec<String>,
}

/// One process of a layout.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessPlan {
    /// `plant_simulator`, `velocity_controller_surge`, `container`, `controllers` …: what logs
    /// and reports call it.
    pub name: String,
    pub members: Vec<Member>,
}

impl ProcessPlan {
    pub fn has(&self, kind: &str) -> bool {
        self.members.iter().any(|m| m.kind == kind)
    }

    /// A node alone runs its own executable; several run in `component_container`.
    /// `ros_args` are the arguments every node gets after `--ros-args` before its own `-p`s.
    pub fn command(
        &self,
        bin_dir: &Path,
        ros_args: &[String],
    ) -> (std::path::PathBuf, Vec<String>) {
        let args_of = |m: &Member| {
            let mut a = m.own.clone();
            a.push("--ros-args".into());
            a.extend(ros_args.iter().cloned());
            for p in &m.params {
                a.push("-p".into());
                a.push(p.clone());
            }
            a
        };
        match self.members.as_slice() {
            [one] if self.name == one.name => (bin_dir.join(&one.kind), args_of(one)),
            members => {
                let specs: Vec<ComponentSpec> = members
                    .iter()
                    .map(|m| ComponentSpec {
                        kind: m.kind.clone(),
                        args: args_of(m),
                    })
                    .collect();
                (bin_dir.join("component_container"), container_args(&specs))
            }
        }
    }
}

/// The nodes that split puts beside the vehicle.
const VEHICLE_SIDE: [&str; 3] = ["plant_simulator", "vehicle_interface", "thruster_allocator"];

/// The processes of `layout` for `members` (in start order: the recorder first, the plant
/// last, so that every node is listening when the plant steps).
pub fn plan(layout: Layout, members: Vec<Member>) -> Vec<ProcessPlan> {
    match layout {
        Layout::Isolated => members
            .into_iter()
            .map(|m| ProcessPlan {
                name: m.name.clone(),
                members: vec![m],
            })
            .collect(),
        Layout::Composed => vec![ProcessPlan {
            name: "container".into(),
            members,
        }],
        Layout::Split => {
            let (plant, rest): (Vec<Member>, Vec<Member>) = members
                .into_iter()
                .partition(|m| VEHICLE_SIDE.contains(&m.kind.as_str()));
            vec![
                ProcessPlan {
                    name: "controllers".into(),
                    members: rest,
                },
                ProcessPlan {
                    name: match plant.as_slice() {
                        [one] => one.name.clone(),
                        _ => "vehicle".into(),
                    },
                    members: plant,
                },
            ]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(kind: &str, name: &str) -> Member {
        Member {
            kind: kind.into(),
            name: name.into(),
            own: vec!["--dof".into(), "surge".into()],
            params: vec!["run_mode:=lockstep".into()],
        }
    }

    #[test]
    fn each_layout_puts_every_node_in_one_process() {
        let members = vec![
            m("recorder", "recorder"),
            m("velocity_controller", "velocity_controller_surge"),
            m("plant_simulator", "plant_simulator"),
        ];
        for (layout, processes) in [
            (Layout::Isolated, 3),
            (Layout::Composed, 1),
            (Layout::Split, 2),
        ] {
            let plan = plan(layout, members.clone());
            assert_eq!(plan.len(), processes, "{layout:?}");
            let mut names: Vec<&str> = plan
                .iter()
                .flat_map(|p| p.members.iter().map(|m| m.name.as_str()))
                .collect();
            names.sort_unstable();
            assert_eq!(
                names,
                ["plant_simulator", "recorder", "velocity_controller_surge"]
            );
        }
        let split = plan(Layout::Split, members);
        assert!(split[1].has("plant_simulator") && split[1].members.len() == 1);
    }

    #[test]
    fn a_node_alone_runs_its_executable_and_several_a_container() {
        let bin = Path::new("/b");
        let alone = &plan(Layout::Isolated, vec![m("velocity_controller", "vc")])[0];
        let (exe, args) = alone.command(bin, &["--params-file".into(), "f.yaml".into()]);
        assert_eq!(exe, bin.join("velocity_controller"));
        assert_eq!(
            args,
            [
                "--dof",
                "surge",
                "--ros-args",
                "--params-file",
                "f.yaml",
                "-p",
                "run_mode:=lockstep"
            ]
        );
        let both = &plan(
            Layout::Composed,
            vec![
                m("velocity_controller", "vc"),
                m("thruster_controller", "tc"),
            ],
        )[0];
        let (exe, args) = both.command(bin, &[]);
        assert_eq!(exe, bin.join("component_container"));
        let specs = crate::host::parse_container_args(&args).unwrap_or_default();
        assert_eq!(specs.len(), 2);
        assert_eq!(specs[1].kind, "thruster_controller");
        assert_eq!(
            specs[1].args,
            ["--dof", "surge", "--ros-args", "-p", "run_mode:=lockstep"]
        );
    }
}
