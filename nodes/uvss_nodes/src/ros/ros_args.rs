//! The ROS 2 command line: `--ros-args` with `-r from:=to` (and `__ns`, `__node`), `-p name:=value`,
//! `--params-file FILE`, `--log-level LEVEL`, ended by `--` or the end of the line. What comes
//! outside `--ros-args` belongs to the program.

use std::fmt;

/// A parsed `-p name:=value`: the value as YAML would read it (`1.5`, `true`, `surge`, `[1, 2]`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamOverride {
    pub name: String,
    pub value: String,
}

/// Everything `--ros-args` said.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-r from:=to` for topic names, in order.
    pub remaps: Vec<(String, String)>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    pub params: Vec<ParamOverride>,
    pub params_files: Vec<String>,
    pub log_level: Option<String>,
}

/// A command line the parser refused, with the offending argument.
#[derive(Debug, Clone, PartialEq)]
pub struct RosArgsError(pub String);

impl fmt::Display for RosArgsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "--ros-args: {}", self.0)
    }
}

impl std::error::Error for RosArgsError {}

fn split_assignment(arg: &str, what: &str) -> Result<(String, String), RosArgsError> {
    match arg.split_once(":=") {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(RosArgsError(format!(
            "{what} `{arg}` is not of the form name:=value"
        ))),
    }
}

/// Split `args` (without the program name) into the program's own arguments and the ROS ones.
pub fn parse(args: &[String]) -> Result<(Vec<String>, RosArgs), RosArgsError> {
    let mut own = Vec::new();
    let mut ros = RosArgs::default();
    let mut i = 0;
    let mut in_ros = false;
    while i < args.len() {
        let a = args[i].as_str();
        if !in_ros {
            if a == "--ros-args" {
                in_ros = true;
            } else {
                own.push(a.to_string());
            }
            i += 1;
            continue;
        }
        let next = |i: usize| {
            args.get(i + 1)
                .cloned()
                .ok_or_else(|| RosArgsError(format!("`{a}` needs a value")))
        };
        match a {
            "--" => in_ros = false,
            "--ros-args" => {}
            "-r" | "--remap" => {
                let (from, to) = split_assignment(&next(i)?, "remap")?;
                match from.as_str() {
                    "__ns" => ros.namespace = Some(to),
                    "__node" | "__name" => ros.node_name = Some(to),
                    _ => ros.remaps.push((from, to)),
                }
                i += 1;
            }
            "-p" | "--param" => {
                let (name, value) = split_assignment(&next(i)?, "parameter")?;
                ros.params.push(ParamOverride { name, value });
                i += 1;
            }
            "--params-file" => {
                ros.params_files.push(next(i)?);
                i += 1;
            }
            "--log-level" => {
                ros.log_level = Some(next(i)?);
                i += 1;
            }
            "--enable-rosout-logs"
            | "--disable-rosout-logs"
            | "--disable-stdout-logs"
            | "--enable-stdout-logs"
            | "--disable-external-lib-logs" => {}
            other => return Err(RosArgsError(format!("unknown argument `{other}`"))),
        }
        i += 1;
    }
    Ok((own, ros))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn splits_program_and_ros_arguments() {
        let (own, ros) = parse(&v(
            "--dof surge --ros-args -r __ns:=/auv -r __node:=vc -r cmd_vel:=/teleop/cmd \
             -p mu_max:=0.85 --params-file p.yaml --log-level warn -- --extra",
        ))
        .unwrap();
        assert_eq!(own, v("--dof surge --extra"));
        assert_eq!(ros.namespace.as_deref(), Some("/auv"));
        assert_eq!(ros.node_name.as_deref(), Some("vc"));
        assert_eq!(
            ros.remaps,
            vec![("cmd_vel".to_string(), "/teleop/cmd".to_string())]
        );
        assert_eq!(
            ros.params,
            vec![ParamOverride {
                name: "mu_max".into(),
                value: "0.85".into()
            }]
        );
        assert_eq!(ros.params_files, vec!["p.yaml".to_string()]);
        assert_eq!(ros.log_level.as_deref(), Some("warn"));
    }

    #[test]
    fn bad_arguments_are_named() {
        assert!(parse(&v("--ros-args -p mu_max"))
            .unwrap_err()
            .0
            .contains("mu_max"));
        assert!(parse(&v("--ros-args -r")).unwrap_err().0.contains("-r"));
        assert!(parse(&v("--ros-args --bogus"))
            .unwrap_err()
            .0
            .contains("--bogus"));
    }
}
