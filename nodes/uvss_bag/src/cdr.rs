//! Decoding any recorded message from its `ros2msg` schema: plain CDR (XCDR1) after the 4-byte
//! encapsulation header, little- or big-endian, alignment counted from the end of the header.

use std::collections::HashMap;
use std::sync::Arc;

use uvss_msgs::msgdef::{self, Arity, BaseType, Field};

/// A decoded value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    UInt(u64),
    Float(f64),
    Str(String),
    List(Vec<Value>),
    /// Fields in order; the names are shared with the decoder (a copy per field of every
    /// message was a tenth of reading a bag).
    Struct(Vec<(Arc<str>, Value)>),
}

impl Value {
    /// The value at dotted `path` (`header.stamp.sec`, `covariance.3`).
    pub fn get(&self, path: &str) -> Option<&Value> {
        path.split('.').try_fold(self, |v, key| match v {
            Value::Struct(_) => v.field(key),
            Value::List(items) => key.parse::<usize>().ok().and_then(|i| items.get(i)),
            _ => None,
        })
    }

    /// The field `name` of a struct (no path: cheaper than [`Value::get`] for one level).
    pub fn field(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Struct(fields) => fields.iter().find(|(n, _)| &**n == name).map(|(_, v)| v),
            _ => None,
        }
    }

    /// A number as f64 (booleans as 0/1).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Bool(b) => Some(f64::from(u8::from(b))),
            Value::Int(i) => Some(i as f64),
            Value::UInt(u) => Some(u as f64),
            Value::Float(f) => Some(f),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    /// Leaves as `(dotted path, text)`, in field order; list elements are numbered.
    pub fn flatten(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        self.flatten_into("", &mut out);
        out
    }

    fn flatten_into(&self, prefix: &str, out: &mut Vec<(String, String)>) {
        let join = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match self {
            Value::Struct(fields) => fields
                .iter()
                .for_each(|(k, v)| v.flatten_into(&join(k), out)),
            Value::List(items) => items
                .iter()
                .enumerate()
                .for_each(|(i, v)| v.flatten_into(&join(&i.to_string()), out)),
            Value::Bool(b) => out.push((prefix.into(), b.to_string())),
            Value::Int(i) => out.push((prefix.into(), i.to_string())),
            Value::UInt(u) => out.push((prefix.into(), u.to_string())),
            // Shortest text that reads back to the same f64.
            Value::Float(f) => out.push((prefix.into(), format!("{f:?}"))),
            Value::Str(s) => out.push((prefix.into(), s.clone())),
        }
    }
}

/// Why a message did not decode.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    #[error("schema of {0}: {1}")]
    Schema(String, String),
    #[error("the data ends at byte {0} inside field `{1}`")]
    Truncated(usize, String),
    #[error("encapsulation {0:02x} {1:02x} is not plain CDR")]
    Encapsulation(u8, u8),
    #[error("field `{0}`: {1}")]
    Invalid(String, String),
}

/// A decoder for one message type, built from its schema.
#[derive(Debug, Clone)]
pub struct Decoder {
    top: String,
    /// Each type's fields, with each field's name as the values share it.
    types: HashMap<String, Vec<(Arc<str>, Field)>>,
}

/// Deeper nesting than this is a schema that refers to itself.
const MAX_DEPTH: usize = 32;

impl Decoder {
    /// From the `ros2msg` schema text of `type_name` (`pkg/msg/Type`); every type it names must be
    /// in the schema.
    pub fn new(type_name: &str, schema: &str) -> Result<Self, DecodeError> {
        let err = |e: msgdef::DefinitionError| DecodeError::Schema(type_name.into(), e.0);
        let sections = msgdef::split_schema(type_name, schema).map_err(err)?;
        let top = sections[0].0.clone();
        let mut types = HashMap::new();
        for (name, text) in sections {
            let package = name.split('/').next().unwrap_or("").to_string();
            let fields = msgdef::parse_fields(&package, &text).map_err(err)?;
            let named = fields.into_iter().map(|f| (Arc::from(f.name.as_str()), f));
            types.insert(name, named.collect::<Vec<_>>());
        }
        for fields in types.values() {
            for (_, f) in fields {
                if let BaseType::Message(t) = &f.base {
                    if !types.contains_key(t) {
                        return Err(DecodeError::Schema(
                            type_name.into(),
                            format!("`{t}` (field `{}`) has no definition", f.name),
                        ));
                    }
                }
            }
        }
        Ok(Self { top, types })
    }

    /// Decode one message: encapsulation header, then the body.
    pub fn decode(&self, data: &[u8]) -> Result<Value, DecodeError> {
        if data.len() < 4 {
            return Err(DecodeError::Truncated(
                data.len(),
                "encapsulation header".into(),
            ));
        }
        let little = match (data[0], data[1]) {
            (0x00, 0x01) => true,
            (0x00, 0x00) => false,
            (a, b) => return Err(DecodeError::Encapsulation(a, b)),
        };
        let mut cursor = Cursor {
            body: &data[4..],
            pos: 0,
            little,
        };
        self.decode_struct(&self.top, &mut cursor, 0)
    }

    fn decode_struct(
        &self,
        name: &str,
        c: &mut Cursor,
        depth: usize,
    ) -> Result<Value, DecodeError> {
        if depth > MAX_DEPTH {
            return Err(DecodeError::Schema(name.into(), "nesting too deep".into()));
        }
        let fields = self
            .types
            .get(name)
            .ok_or_else(|| DecodeError::Schema(name.into(), "no definition".into()))?;
        let mut out = Vec::with_capacity(fields.len());
        for (shared_name, f) in fields {
            let v = match f.arity {
                Arity::Single => self.decode_one(&f.base, &f.name, c, depth)?,
                Arity::Fixed(n) => self.decode_list(&f.base, &f.name, n, c, depth)?,
                Arity::Sequence => {
                    let n = c.u32(&f.name)? as usize;
                    // Every element takes at least one byte: a larger count is a lie.
                    if n > c.remaining() {
                        return Err(DecodeError::Invalid(
                            f.name.clone(),
                            format!("sequence of {n} elements in {} bytes", c.remaining()),
                        ));
                    }
                    self.decode_list(&f.base, &f.name, n, c, depth)?
                }
            };
            out.push((Arc::clone(shared_name), v));
        }
        Ok(Value::Struct(out))
    }

    fn decode_list(
        &self,
        base: &BaseType,
        field: &str,
        n: usize,
        c: &mut Cursor,
        depth: usize,
    ) -> Result<Value, DecodeError> {
        let mut items = Vec::with_capacity(n.min(c.remaining() + 1));
        for _ in 0..n {
            items.push(self.decode_one(base, field, c, depth)?);
        }
        Ok(Value::List(items))
    }

    fn decode_one(
        &self,
        base: &BaseType,
        field: &str,
        c: &mut Cursor,
        depth: usize,
    ) -> Result<Value, DecodeError> {
        Ok(match base {
            BaseType::Bool => Value::Bool(c.take::<1>(field)?[0] != 0),
            BaseType::U8 => Value::UInt(u64::from(c.take::<1>(field)?[0])),
            BaseType::I8 => Value::Int(i64::from(c.take::<1>(field)?[0] as i8)),
            BaseType::I16 => Value::Int(i64::from(i16::from_le_bytes(c.ordered::<2>(field)?))),
            BaseType::U16 => Value::UInt(u64::from(u16::from_le_bytes(c.ordered::<2>(field)?))),
            BaseType::I32 => Value::Int(i64::from(i32::from_le_bytes(c.ordered::<4>(field)?))),
            BaseType::U32 => Value::UInt(u64::from(c.u32(field)?)),
            BaseType::I64 => Value::Int(i64::from_le_bytes(c.ordered::<8>(field)?)),
            BaseType::U64 => Value::UInt(u64::from_le_bytes(c.ordered::<8>(field)?)),
            BaseType::F32 => Value::Float(f64::from(f32::from_le_bytes(c.ordered::<4>(field)?))),
            BaseType::F64 => Value::Float(f64::from_le_bytes(c.ordered::<8>(field)?)),
            BaseType::String => {
                let n = c.u32(field)? as usize;
                let bytes = c.bytes(n, field)?;
                // The count includes the terminating NUL.
                let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
                Value::Str(String::from_utf8_lossy(text).into_owned())
            }
            BaseType::Message(t) => self.decode_struct(t, c, depth + 1)?,
        })
    }
}

struct Cursor<'a> {
    body: &'a [u8],
    pos: usize,
    little: bool,
}

impl Cursor<'_> {
    fn remaining(&self) -> usize {
        self.body.len() - self.pos
    }

    fn bytes(&mut self, n: usize, field: &str) -> Result<&[u8], DecodeError> {
        if n > self.remaining() {
            return Err(DecodeError::Truncated(self.body.len() + 4, field.into()));
        }
        let out = &self.body[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    /// N bytes aligned to N.
    fn take<const N: usize>(&mut self, field: &str) -> Result<[u8; N], DecodeError> {
        let pad = (N - self.pos % N) % N;
        self.bytes(pad, field)?;
        let mut out = [0u8; N];
        out.copy_from_slice(self.bytes(N, field)?);
        Ok(out)
    }

    /// N aligned bytes in little-endian order.
    fn ordered<const N: usize>(&mut self, field: &str) -> Result<[u8; N], DecodeError> {
        let mut b = self.take::<N>(field)?;
        if !self.little {
            b.reverse();
        }
        Ok(b)
    }

    fn u32(&mut self, field: &str) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.ordered::<4>(field)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schema(t: &str) -> String {
        uvss_msgs::ros2msg_schema(t).unwrap()
    }

    #[test]
    fn decodes_a_tuning_state_written_by_hand() {
        let d = Decoder::new(
            "uvss_msgs/msg/TuningState",
            &schema("uvss_msgs/TuningState"),
        )
        .unwrap();
        let mut b = vec![0, 1, 0, 0];
        b.extend(7i32.to_le_bytes()); // stamp.sec
        b.extend(5u32.to_le_bytes()); // stamp.nanosec
        b.extend(5u32.to_le_bytes()); // frame_id "base"
        b.extend(b"base\0");
        b.extend([0, 0, 0]); // pad to 4
        b.extend(6u32.to_le_bytes());
        b.extend(b"surge\0");
        b.extend([0, 0]); // pad to 8
        for x in [-1.0f64, -0.5, -0.5, 2.0, 1.5] {
            b.extend(x.to_le_bytes());
        }
        b.push(0xff); // relay -1
        b.extend([0; 7]);
        for x in [8.3f64, 0.88, 0.9, 0.01, 0.002] {
            b.extend(x.to_le_bytes());
        }
        b.extend(42u32.to_le_bytes());
        b.push(1);
        b.extend([0; 3]);
        for x in [3.0f64, 4.0] {
            b.extend(x.to_le_bytes());
        }
        let v = d.decode(&b).unwrap();
        assert_eq!(v.get("header.frame_id").unwrap().as_str(), Some("base"));
        assert_eq!(v.get("header.stamp.sec").unwrap().as_f64(), Some(7.0));
        assert_eq!(v.get("dof").unwrap().as_str(), Some("surge"));
        assert_eq!(v.get("relay").unwrap(), &Value::Int(-1));
        assert_eq!(v.get("c").unwrap().as_f64(), Some(8.3));
        assert_eq!(v.get("cycles").unwrap(), &Value::UInt(42));
        assert_eq!(v.get("tuning").unwrap(), &Value::Bool(true));
        assert_eq!(v.get("thrust").unwrap().as_f64(), Some(4.0));
        let flat = v.flatten();
        assert_eq!(flat[0], ("header.stamp.sec".to_string(), "7".to_string()));
        assert_eq!(flat.len(), 19);
        // Every prefix is refused, never a panic.
        for n in 0..b.len() {
            assert!(d.decode(&b[..n]).is_err(), "prefix {n}");
        }
    }

    #[test]
    fn hostile_data_and_schemas_are_errors() {
        let d = Decoder::new("tf2_msgs/msg/TFMessage", &schema("tf2_msgs/TFMessage")).unwrap();
        let mut b = vec![0, 1, 0, 0];
        b.extend(u32::MAX.to_le_bytes());
        assert!(matches!(d.decode(&b), Err(DecodeError::Invalid(..))));
        assert!(matches!(
            d.decode(&[9, 9, 0, 0]),
            Err(DecodeError::Encapsulation(9, 9))
        ));
        assert!(Decoder::new("p/msg/T", "q/Missing m\n").is_err());
        let looped = format!("p/T x\n{}\nMSG: p/T\np/T x\n", "=".repeat(80));
        let d = Decoder::new("p/msg/T", &looped).unwrap();
        assert!(d.decode(&[0, 1, 0, 0]).is_err());
    }
}
