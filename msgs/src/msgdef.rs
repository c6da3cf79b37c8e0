//! The `.msg` interface language, parsed: the fields of a definition (constants and comments
//! dropped) and the `ros2msg` schema text MCAP carries (a type, then each dependency after a line of
//! 80 `=` and `MSG: pkg/Type`). Used to build schemas and, in bag tools, to decode any recorded
//! CDR from its schema.

/// A field's element type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    Bool,
    /// `byte`, `char`, `uint8`.
    U8,
    I8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    /// `string` or `string<=N`.
    String,
    /// Another message, as `pkg/Type`.
    Message(String),
}

/// How many elements a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    Single,
    /// `T[N]`: exactly N, no count on the wire.
    Fixed(usize),
    /// `T[]` or `T[<=N]`: a u32 count, then the elements.
    Sequence,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub base: BaseType,
    pub arity: Arity,
}

/// Why a definition could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DefinitionError(pub String);

impl std::fmt::Display for DefinitionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DefinitionError {}

fn base_type(package: &str, name: &str) -> Result<BaseType, DefinitionError> {
    Ok(match name {
        "bool" => BaseType::Bool,
        "byte" | "char" | "uint8" => BaseType::U8,
        "int8" => BaseType::I8,
        "int16" => BaseType::I16,
        "uint16" => BaseType::U16,
        "int32" => BaseType::I32,
        "uint32" => BaseType::U32,
        "int64" => BaseType::I64,
        "uint64" => BaseType::U64,
        "float32" => BaseType::F32,
        "float64" => BaseType::F64,
        "string" => BaseType::String,
        s if s.starts_with("string<=") => BaseType::String,
        "wstring" => return Err(DefinitionError("wstring is not supported".into())),
        s if s.starts_with("wstring<=") => {
            return Err(DefinitionError("wstring is not supported".into()))
        }
        // ROS 1 leftovers some definitions still name.
        "time" => BaseType::Message("builtin_interfaces/Time".into()),
        "duration" => BaseType::Message("builtin_interfaces/Duration".into()),
        "Header" => BaseType::Message("std_msgs/Header".into()),
        s => BaseType::Message(normalize_type(package, s)?),
    })
}

/// `pkg/msg/Type`, `pkg/Type` or (inside `package`) `Type`, as `pkg/Type`.
pub fn normalize_type(package: &str, name: &str) -> Result<String, DefinitionError> {
    let parts: Vec<&str> = name.split('/').collect();
    let valid = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    match parts.as_slice() {
        [t] if valid(t) && valid(package) => Ok(format!("{package}/{t}")),
        [p, t] if valid(p) && valid(t) => Ok(format!("{p}/{t}")),
        [p, "msg", t] if valid(p) && valid(t) => Ok(format!("{p}/{t}")),
        _ => Err(DefinitionError(format!("`{name}` is not a message type"))),
    }
}

/// The fields of definition `text` of a type in `package`, in order.
pub fn parse_fields(package: &str, text: &str) -> Result<Vec<Field>, DefinitionError> {
    let mut fields = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else {
            return Err(DefinitionError(format!(
                "line {}: `{line}` has no field name",
                n + 1
            )));
        };
        // A constant (`int8 FOO=1`, `int8 FOO = 1`) is not on the wire; a default value
        // (`float64 x 0.0`) is.
        if line
            .split_once('=')
            .is_some_and(|(left, _)| left.split_whitespace().count() == 2)
        {
            continue;
        }
        let (elem, arity) = match ty.split_once('[') {
            None => (ty, Arity::Single),
            Some((elem, rest)) => {
                let inside = rest.strip_suffix(']').ok_or_else(|| {
                    DefinitionError(format!("line {}: bad array type `{ty}`", n + 1))
                })?;
                let arity = if inside.is_empty() || inside.starts_with("<=") {
                    Arity::Sequence
                } else {
                    Arity::Fixed(inside.parse().map_err(|_| {
                        DefinitionError(format!("line {}: bad array size in `{ty}`", n + 1))
                    })?)
                };
                (elem, arity)
            }
        };
        fields.push(Field {
            name: name.to_string(),
            base: base_type(package, elem)
                .map_err(|e| DefinitionError(format!("line {}: {e}", n + 1)))?,
            arity,
        });
    }
    Ok(fields)
}

/// The message types a definition names, as `pkg/Type`, in order of first use.
pub fn dependencies(package: &str, text: &str) -> Result<Vec<String>, DefinitionError> {
    let mut out: Vec<String> = Vec::new();
    for f in parse_fields(package, text)? {
        if let BaseType::Message(t) = f.base {
            if !out.contains(&t) {
                out.push(t);
            }
        }
    }
    Ok(out)
}

/// The sections of a `ros2msg` schema of `top` (`pkg/Type`): `(pkg/Type, text)`, the top type
/// first.
pub fn split_schema(top: &str, schema: &str) -> Result<Vec<(String, String)>, DefinitionError> {
    let top = normalize_type("", top)?;
    let mut sections = vec![(top, String::new())];
    for line in schema.lines() {
        let line = line.trim_end_matches('\r');
        if line.len() >= 3 && line.chars().all(|c| c == '=') {
            sections.push((String::new(), String::new()));
            continue;
        }
        let Some(last) = sections.last_mut() else {
            continue;
        };
        if last.0.is_empty() {
            if let Some(name) = line.strip_prefix("MSG: ") {
                last.0 = normalize_type("", name.trim())?;
                continue;
            }
        }
        last.1.push_str(line);
        last.1.push('\n');
    }
    if sections.iter().any(|(n, _)| n.is_empty()) {
        return Err(DefinitionError(
            "a schema section has no `MSG: pkg/Type` line".into(),
        ));
    }
    Ok(sections)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_arrays_constants_and_comments() {
        let text = "# comment\nint8 FOO=1\nint8 BAR = 2\nstring NAME=\"x\"\n\
                    float64[36] covariance # fixed\nTime[] stamps\nuint8[<=4] small\n\
                    string<=8 s\nHeader header\ngeometry_msgs/msg/Vector3 v 0.0\n";
        let f = parse_fields("builtin_interfaces", text).unwrap();
        let names: Vec<&str> = f.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["covariance", "stamps", "small", "s", "header", "v"]);
        assert_eq!(f[0].arity, Arity::Fixed(36));
        assert_eq!(
            f[1].base,
            BaseType::Message("builtin_interfaces/Time".into())
        );
        assert_eq!(f[1].arity, Arity::Sequence);
        assert_eq!(f[2].arity, Arity::Sequence);
        assert_eq!(f[3].base, BaseType::String);
        assert_eq!(f[4].base, BaseType::Message("std_msgs/Header".into()));
        assert_eq!(f[5].base, BaseType::Message("geometry_msgs/Vector3".into()));
    }

    #[test]
    fn bad_definitions_are_errors() {
        assert!(parse_fields("p", "float64").is_err());
        assert!(parse_fields("p", "float64[x] a").is_err());
        assert!(parse_fields("p", "a/b/c/d x").is_err());
        assert!(parse_fields("p", "wstring w").is_err());
    }

    #[test]
    fn schema_sections() {
        let schema = format!(
            "Header header\nfloat64 x\n{}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\n",
            "=".repeat(80)
        );
        let s = split_schema("pkg/msg/T", &schema).unwrap();
        assert_eq!(s[0].0, "pkg/T");
        assert_eq!(s[1].0, "std_msgs/Header");
        assert!(
            split_schema("pkg/T", &format!("x y\n{}\nnot a header\n", "=".repeat(80))).is_err()
        );
    }
}
