//! Scenario documents as plain Python values: the core's TOML document (`toml::Value`) to and from
//! dicts, lists, floats, ints, bools and strings. Every dict goes back through the core's own TOML
//! reader, so a document built in Python meets the same checks, and the same error messages, as a
//! file.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use trunkrs_core::TrunkError;

/// Nesting deeper than this is refused (a scenario document is three levels deep).
const MAX_DEPTH: usize = 16;

/// The Python object of a TOML value (tables become dicts, arrays lists, datetimes strings).
pub fn to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(table) => {
            let dict = PyDict::new(py);
            for (k, item) in table {
                dict.set_item(k, to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A TOML value from a Python object; `path` names it in errors (`chain.links`, `obstacle[1].x`).
/// `None` is refused here: only `Scenario.replace` gives it a meaning (remove the key).
pub fn from_py(obj: &Bound<'_, PyAny>, path: &str) -> Result<toml::Value, TrunkError> {
    from_py_at(obj, path, 0)
}

fn from_py_at(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> Result<toml::Value, TrunkError> {
    let bad = |why: &str| {
        let shown = obj
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "<unprintable>".to_owned());
        TrunkError::invalid(path, clip(&shown), why)
    };
    if depth > MAX_DEPTH {
        return Err(bad("is nested too deeply for a scenario document"));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract().unwrap_or(false)));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| bad("must fit a 64-bit integer"));
    }
    if obj.is_instance_of::<PyFloat>() {
        return obj
            .extract::<f64>()
            .map(toml::Value::Float)
            .map_err(|_| bad("must be a number"));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return s
            .to_str()
            .map(|s| toml::Value::String(s.to_owned()))
            .map_err(|_| bad("must be valid UTF-8 text"));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(bad("must have string keys"));
            };
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            if v.is_none() {
                return Err(TrunkError::invalid(
                    &sub,
                    "None",
                    "has no value (leave the key out for its default)",
                ));
            }
            table.insert(key, from_py_at(&v, &sub, depth + 1)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, v) in obj
            .try_iter()
            .map_err(|_| bad("must be a list"))?
            .enumerate()
        {
            let v = v.map_err(|_| bad("must be a list"))?;
            items.push(from_py_at(&v, &format!("{path}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(items));
    }
    // numpy arrays and scalars: their plain Python form.
    if let Ok(plain) = obj.call_method0("tolist") {
        if !plain.is(obj) {
            return from_py_at(&plain, path, depth + 1);
        }
    }
    Err(bad("must be a number, a string, a bool, a list or a dict"))
}

/// At most 80 characters of a shown value.
fn clip(s: &str) -> String {
    if s.chars().count() <= 80 {
        s.to_owned()
    } else {
        format!("{}...", s.chars().take(77).collect::<String>())
    }
}

/// The scenario file's tables that `Scenario.replace(SECTION_KEY=...)` can reach.
pub const SECTIONS: [&str; 7] = [
    "chain", "start", "torque", "contact", "sim", "target", "plan",
];

/// Split a `replace` keyword into (table, key): `contact_friction` or `contact.friction`.
pub fn split_key(name: &str) -> Option<(&'static str, String)> {
    for s in SECTIONS {
        for sep in ['_', '.'] {
            if let Some(rest) = name.strip_prefix(s).and_then(|r| r.strip_prefix(sep)) {
                if !rest.is_empty() {
                    return Some((s, rest.to_owned()));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::split_key;

    #[test]
    fn replace_keywords_split_at_their_table() {
        assert_eq!(
            split_key("contact_friction"),
            Some(("contact", "friction".into()))
        );
        assert_eq!(split_key("sim.max_step"), Some(("sim", "max_step".into())));
        assert_eq!(
            split_key("sim_output_dt"),
            Some(("sim", "output_dt".into()))
        );
        assert_eq!(
            split_key("plan_position_bounds"),
            Some(("plan", "position_bounds".into()))
        );
        assert_eq!(split_key("chain_"), None);
        assert_eq!(split_key("obstacle_x"), None);
        assert_eq!(split_key("friction"), None);
    }
}

/// TOML text of a dict (keys in insertion order), written by the `toml` crate that also reads
/// scenario files: integers stay integers, floats keep a point or exponent, `inf` and `nan` are
/// TOML's own. Values must be dicts, lists, strings, bools, ints or floats (numpy ones too).
#[pyfunction]
pub fn toml_dumps(doc: &Bound<'_, PyAny>) -> PyResult<String> {
    if !doc.is_instance_of::<PyDict>() {
        return Err(crate::to_py_err(TrunkError::invalid(
            "doc",
            doc.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default(),
            "must be a dict",
        )));
    }
    let value = from_py(doc, "").map_err(crate::to_py_err)?;
    toml::to_string(&value).map_err(|e| {
        crate::to_py_err(TrunkError::invalid(
            "doc",
            "a dict",
            format!("cannot be written as TOML: {e}"),
        ))
    })
}
