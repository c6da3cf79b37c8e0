//! Typed node parameters that the ROS 2 parameter services may change at run time.

use super::*;

/// Typed parameters that the parameter services may change at run time.
pub struct LiveParams<T> {
    /// The values the node started with.
    pub initial: T,
    pub(super) update: Arc<Mutex<Option<T>>>,
    /// Set with `update`: whether there is one to take.
    pub(super) pending: Arc<std::sync::atomic::AtomicBool>,
}

impl<T> LiveParams<T> {
    /// A validated change accepted since the last call, if any.
    pub fn take_update(&self) -> Option<T> {
        // Asked every turn of a node's loop; a change is rare.
        if !self.pending.load(std::sync::atomic::Ordering::Relaxed)
            || !self
                .pending
                .swap(false, std::sync::atomic::Ordering::Acquire)
        {
            return None;
        }
        self.update.lock().ok().and_then(|mut u| u.take())
    }
}

pub(super) fn to_parameter(v: &serde_yaml::Value) -> Option<ParameterValue> {
    use serde_yaml::Value as V;
    Some(match v {
        V::Bool(b) => ParameterValue::Boolean(*b),
        V::Number(n) if n.is_i64() || n.is_u64() => ParameterValue::Integer(n.as_i64()?),
        V::Number(n) => ParameterValue::Double(n.as_f64()?),
        V::String(s) => ParameterValue::String(s.clone()),
        V::Sequence(items) if items.iter().all(|i| i.is_number()) && !items.is_empty() => {
            ParameterValue::DoubleArray(items.iter().filter_map(|i| i.as_f64()).collect())
        }
        V::Sequence(items) => ParameterValue::StringArray(
            items
                .iter()
                .filter_map(|i| i.as_str().map(String::from))
                .collect(),
        ),
        _ => return None,
    })
}

pub(super) fn from_parameter(v: &ParameterValue) -> serde_yaml::Value {
    use serde_yaml::Value as V;
    match v {
        ParameterValue::Boolean(b) => V::Bool(*b),
        ParameterValue::Integer(i) => V::Number((*i).into()),
        ParameterValue::Double(d) => V::Number((*d).into()),
        ParameterValue::String(s) => V::String(s.clone()),
        ParameterValue::DoubleArray(a) => {
            V::Sequence(a.iter().map(|d| V::Number((*d).into())).collect())
        }
        ParameterValue::IntegerArray(a) => {
            V::Sequence(a.iter().map(|i| V::Number((*i).into())).collect())
        }
        ParameterValue::BooleanArray(a) => V::Sequence(a.iter().map(|b| V::Bool(*b)).collect()),
        ParameterValue::StringArray(a) => {
            V::Sequence(a.iter().map(|s| V::String(s.clone())).collect())
        }
        ParameterValue::ByteArray(_) | ParameterValue::NotSet => V::Null,
    }
}
