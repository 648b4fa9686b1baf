//! The serde bridge: Python keyword arguments (and the dicts, lists and numbers in them) into
//! the core's option structs (`EnvOptions`, `FlyOptions`, `TuneOptions`, `ReproduceOptions`),
//! which hold every default and the one validation.
//!
//! A strict [`serde::Deserializer`] over Python objects, written here rather than taken from
//! `pythonize`, whose conversions are lenient where the binding must not be: its
//! `deserialize_bool` takes any object's truth value (`ground="no"` would be `True`) and its
//! `deserialize_f64` extracts through `float()` (`True` would be 1.0), and its errors do not say
//! which field they are in. Here:
//!
//! * `None`, `bool`, `int`, `float`, `str`, `list`/`tuple`, `dict`, numpy scalars
//!   (`np.float32(400)`, `np.int64(3)`, `np.bool_`) and 1-D numpy arrays are read by their type
//!   (`deserialize_any`); serde's own visitors then refuse what does not fit: a `bool` or `str`
//!   for a number, a number or string for a bool, a float for a count, a negative count or seed
//!   (the last as `ValueError`). NaN and infinities pass through to the core's validation,
//!   which names them.
//! * A keyword set to `None` is left out (its default, as in a Python signature; every optional
//!   field defaults to `None`); inside a value, `None` for a dict-valued field (`reward`,
//!   `params`, ...) is an empty dict (its defaults); a dict where a list of pairs is expected
//!   (`bound`, `fix`) is its items in order.
//! * Every error names the field as the user spelt it, with its path (`termination.max_tilt`,
//!   `altitude[1]`): `TypeError` for a value of the wrong type, `ValueError` otherwise, as
//!   `invalid value for `field`: ...`. Unknown top-level keywords are a `TypeError` naming them
//!   and listing the known ones; unknown nested fields are the core's `deny_unknown_fields`
//!   error, with the path.
//!
//! A front end's keywords are one flat namespace, while a core struct keeps a shared section
//! (the simulator's [`quadsmc_env::SimOptions`]) as one nested field: [`options`] routes the
//! section's keywords into it (`{"omega_max": 500}` → `{"sim": {"omega_max": 500}}`) and leaves
//! the section out of error paths, so that each field is defined once and named as typed.
//!
//! (One file of about 680 lines: the deserializer, its sequence, map and enum accesses and its
//! error type are one unit, which only [`options`], [`from_py`] and [`defaults`] leave.)

use std::fmt;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::de::{self, DeserializeOwned, DeserializeSeed, Visitor};

use crate::error::Error;

/// One step of a field's path.
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Whether a value had the wrong type (`TypeError`) or a wrong value (`ValueError`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Type,
    Value,
}

/// A conversion error with the path of the field it is in (innermost last).
#[derive(Debug)]
pub struct DeError {
    kind: Kind,
    message: String,
    /// `Some((variant, expected))` for an unknown enum name: the message names the field's kind.
    unknown_variant: Option<(String, &'static [&'static str])>,
    path: Vec<Seg>,
}

impl DeError {
    fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            unknown_variant: None,
            path: Vec::new(),
        }
    }

    fn type_error(message: impl Into<String>) -> Self {
        Self::new(Kind::Type, message)
    }

    /// The error, inside `seg` of its parent.
    fn at(mut self, seg: Seg) -> Self {
        self.path.insert(0, seg);
        self
    }

    fn path_str(&self) -> String {
        let mut s = String::new();
        for seg in &self.path {
            match seg {
                Seg::Key(k) if s.is_empty() => s.push_str(k),
                Seg::Key(k) => {
                    s.push('.');
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        s
    }

    /// The Python exception: `invalid value for `path`: message`, the path defaulting to
    /// `what`.
    pub fn into_error(self, what: &str) -> Error {
        let path = self.path_str();
        let field = if path.is_empty() { what } else { &path };
        let message = match &self.unknown_variant {
            Some((v, expected)) => {
                // Named after the field: "unknown backend `mujoco` (expected one of: ...)".
                let kind = match self.path.iter().rev().find_map(|s| match s {
                    Seg::Key(k) => Some(k.replace('_', " ")),
                    Seg::Index(_) => None,
                }) {
                    Some(k) => k,
                    None => "name".to_string(),
                };
                format!(
                    "unknown {kind} `{v}` (expected one of: {})",
                    expected.join(", ")
                )
            }
            None => self.message.clone(),
        };
        let text = format!("invalid value for `{field}`: {message}");
        match self.kind {
            Kind::Type => Error::Py(PyTypeError::new_err(text)),
            Kind::Value => Error::Py(PyValueError::new_err(text)),
        }
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self::new(Kind::Value, msg.to_string())
    }

    fn invalid_type(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        Self::type_error(format!("invalid type: {unexp}, expected {exp}"))
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        let mut e = Self::new(
            Kind::Value,
            format!("unknown variant `{variant}`, expected one of {expected:?}"),
        );
        e.unknown_variant = Some((variant.to_string(), expected));
        e
    }
}

impl From<PyErr> for DeError {
    fn from(e: PyErr) -> Self {
        Self::type_error(e.to_string())
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// Keywords and their values, in order.
type Entries<'py> = Vec<(String, Bound<'py, PyAny>)>;

/// A Python value, or a section: keywords routed into one nested struct field.
enum Value<'py> {
    Py(Bound<'py, PyAny>),
    Section(Entries<'py>),
}

/// A Python object as a serde deserializer (see the module).
struct PyDe<'py>(Bound<'py, PyAny>);

impl<'py> PyDe<'py> {
    /// Numpy scalars and 1-D arrays as the Python objects they hold (`item()`, `tolist()`);
    /// anything else unchanged.
    fn plain(&self) -> Result<Bound<'py, PyAny>, DeError> {
        let obj = &self.0;
        let py = obj.py();
        let np = match py.import("numpy") {
            Ok(np) => np,
            Err(_) => return Ok(obj.clone()),
        };
        if obj.is_instance(&np.getattr("generic")?)? {
            return Ok(obj.call_method0("item")?);
        }
        if obj.is_instance(&np.getattr("ndarray")?)? {
            let ndim: usize = obj.getattr("ndim")?.extract()?;
            if ndim != 1 {
                return Err(DeError::type_error(format!(
                    "invalid type: a {ndim}-dimensional array, expected a list (1-D)"
                )));
            }
            return Ok(obj.call_method0("tolist")?);
        }
        Ok(obj.clone())
    }
}

macro_rules! forward {
    ($($name:ident)*) => {$(
        fn $name<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
            self.deserialize_any(v)
        }
    )*};
}

impl<'de, 'py> de::Deserializer<'de> for PyDe<'py> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        let obj = &self.0;
        if obj.is_none() {
            return v.visit_none();
        }
        if obj.is_instance_of::<PyBool>() {
            return v.visit_bool(obj.extract::<bool>()?);
        }
        if obj.is_instance_of::<PyInt>() {
            if let Ok(u) = obj.extract::<u64>() {
                return v.visit_u64(u);
            }
            if let Ok(i) = obj.extract::<i64>() {
                return v.visit_i64(i);
            }
            // Past 64 bits: out of range of every count, seed and index (serde would call it
            // a type error).
            return Err(DeError::new(
                Kind::Value,
                format!(
                    "integer {} is out of range (at most 64 bits; write a float for a real)",
                    obj.repr()?
                ),
            ));
        }
        if obj.is_instance_of::<PyFloat>() {
            return v.visit_f64(obj.extract::<f64>()?);
        }
        if obj.is_instance_of::<PyString>() {
            return v.visit_str(&obj.extract::<String>()?);
        }
        if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
            let items: Vec<Bound<'py, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
            return Seq {
                items: items.into_iter(),
                index: 0,
                keys: None,
            }
            .visit_all(v);
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            return v.visit_map(Map::of_dict(d)?);
        }
        let plain = self.plain()?;
        if !plain.is(obj) {
            return PyDe(plain).deserialize_any(v);
        }
        Err(DeError::type_error(format!(
            "invalid type: {} ({}), expected {}",
            type_name(obj),
            obj.repr().map(|r| r.to_string()).unwrap_or_default(),
            Expecting(&v)
        )))
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if self.0.is_none() {
            v.visit_none()
        } else {
            v.visit_some(self)
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        // Only a dict (or None, the defaults): serde's structs would also take a list of
        // the fields in order.
        if !self.0.is_none() && !self.0.is_instance_of::<PyDict>() {
            let plain = self.plain()?;
            return Err(DeError::type_error(format!(
                "invalid type: {} ({}), expected a dict",
                type_name(&plain),
                plain.repr().map(|r| r.to_string()).unwrap_or_default(),
            )));
        }
        self.deserialize_map(v)
    }

    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if self.0.is_none() {
            return v.visit_map(Map {
                entries: Vec::new().into_iter(),
                value: None,
            });
        }
        self.deserialize_any(v)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if let Ok(d) = self.0.cast::<PyDict>() {
            // A dict where a list of (name, value) pairs is expected: its items in order.
            let mut items = Vec::new();
            let mut keys = Vec::new();
            for (k, val) in d.iter() {
                keys.push(key_str(&k)?);
                items.push(PyTuple::new(d.py(), [k, val])?.into_any());
            }
            return Seq {
                items: items.into_iter(),
                index: 0,
                keys: Some(keys),
            }
            .visit_all(v);
        }
        self.deserialize_any(v)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        let plain = self.plain()?;
        if plain.is_instance_of::<PyString>() {
            let s: String = plain.extract()?;
            return v.visit_enum(de::value::StringDeserializer::<DeError>::new(s));
        }
        if let Ok(d) = plain.cast::<PyDict>() {
            // `{"variant": value}`: serde's externally tagged form.
            if d.len() == 1 {
                let (k, val) = d.iter().next().expect("one entry");
                let key = key_str(&k)?;
                return v
                    .visit_enum(Enum {
                        key: key.clone(),
                        value: val,
                    })
                    .map_err(|e| e.at(Seg::Key(key)));
            }
        }
        Err(DeError::type_error(format!(
            "invalid type: {}, expected a name (str)",
            type_name(&self.0)
        )))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, DeError> {
        v.visit_newtype_struct(self)
    }

    forward! {
        deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
        deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
        deserialize_u128 deserialize_f32 deserialize_f64 deserialize_char deserialize_str
        deserialize_string deserialize_bytes deserialize_byte_buf deserialize_unit
        deserialize_identifier deserialize_ignored_any
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, DeError> {
        self.deserialize_any(v)
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, DeError> {
        self.deserialize_any(v)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _len: usize,
        v: V,
    ) -> Result<V::Value, DeError> {
        self.deserialize_any(v)
    }
}

/// An externally tagged enum value `{"variant": value}`.
struct Enum<'py> {
    key: String,
    value: Bound<'py, PyAny>,
}

impl<'de, 'py> de::EnumAccess<'de> for Enum<'py> {
    type Error = DeError;
    type Variant = PyDe<'py>;

    fn variant_seed<S: DeserializeSeed<'de>>(
        self,
        seed: S,
    ) -> Result<(S::Value, PyDe<'py>), DeError> {
        let variant = seed.deserialize(de::value::StrDeserializer::<DeError>::new(
            self.key.as_str(),
        ))?;
        Ok((variant, PyDe(self.value)))
    }
}

impl<'de, 'py> de::VariantAccess<'de> for PyDe<'py> {
    type Error = DeError;

    fn unit_variant(self) -> Result<(), DeError> {
        if self.0.is_none() {
            Ok(())
        } else {
            Err(DeError::type_error(format!(
                "invalid type: {}, expected no value (None) for a unit variant",
                type_name(&self.0)
            )))
        }
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, DeError> {
        seed.deserialize(self)
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, DeError> {
        de::Deserializer::deserialize_seq(self, v)
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        de::Deserializer::deserialize_map(self, v)
    }
}

/// A visitor's `expecting` as a `Display`.
struct Expecting<'a, V>(&'a V);

impl<'de, V: Visitor<'de>> fmt::Display for Expecting<'_, V> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.expecting(f)
    }
}

fn key_str(k: &Bound<'_, PyAny>) -> Result<String, DeError> {
    k.extract::<String>().map_err(|_| {
        DeError::type_error(format!(
            "keys must be strings, got {} ({})",
            type_name(k),
            k.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })
}

struct Seq<'py> {
    items: std::vec::IntoIter<Bound<'py, PyAny>>,
    index: usize,
    /// The dict keys of a dict read as pairs: the path names the key, not the index.
    keys: Option<Vec<String>>,
}

impl<'py> Seq<'py> {
    /// `v` visits the sequence, which must take every element: a fixed-size array (`altitude`,
    /// a `(lo, hi)` pair) refuses a longer list instead of dropping its tail.
    fn visit_all<'de, V: Visitor<'de>>(mut self, v: V) -> Result<V::Value, DeError> {
        let value = v.visit_seq(&mut self)?;
        let left = self.items.len();
        if left > 0 {
            return Err(de::Error::invalid_length(
                self.index + left,
                &format!("{} elements", self.index).as_str(),
            ));
        }
        Ok(value)
    }
}

impl<'de, 'py> de::SeqAccess<'de> for Seq<'py> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        let Some(item) = self.items.next() else {
            return Ok(None);
        };
        let i = self.index;
        self.index += 1;
        let seg = match &self.keys {
            Some(keys) => Seg::Key(keys[i].clone()),
            None => Seg::Index(i),
        };
        let pair = self.keys.is_some();
        seed.deserialize(PyDe(item)).map(Some).map_err(|e| {
            // Inside a (name, value) pair the value is element 1: name the key alone.
            let mut e = e;
            if pair && matches!(e.path.first(), Some(Seg::Index(1))) {
                e.path.remove(0);
            }
            e.at(seg)
        })
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}

struct Map<'py> {
    entries: std::vec::IntoIter<(String, Value<'py>)>,
    value: Option<(String, Value<'py>)>,
}

impl<'py> Map<'py> {
    fn of_dict(d: &Bound<'py, PyDict>) -> Result<Self, DeError> {
        let entries = d
            .iter()
            .map(|(k, v)| Ok((key_str(&k)?, Value::Py(v))))
            .collect::<Result<Vec<_>, DeError>>()?;
        Ok(Self {
            entries: entries.into_iter(),
            value: None,
        })
    }
}

impl<'de, 'py> de::MapAccess<'de> for Map<'py> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, DeError> {
        let Some((k, v)) = self.entries.next() else {
            return Ok(None);
        };
        let key = seed.deserialize(de::value::StrDeserializer::<DeError>::new(k.as_str()))?;
        self.value = Some((k, v));
        Ok(Some(key))
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, DeError> {
        let (k, v) = self.value.take().expect("next_key_seed first");
        match v {
            Value::Py(obj) => seed.deserialize(PyDe(obj)).map_err(|e| e.at(Seg::Key(k))),
            // A section's fields are top-level keywords: its name is not in the path.
            Value::Section(entries) => seed.deserialize(SectionDe(entries)),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len())
    }
}

/// The keywords routed into a section, as a map.
struct SectionDe<'py>(Entries<'py>);

impl<'de, 'py> de::Deserializer<'de> for SectionDe<'py> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        let entries: Vec<(String, Value<'py>)> =
            self.0.into_iter().map(|(k, v)| (k, Value::Py(v))).collect();
        v.visit_map(Map {
            entries: entries.into_iter(),
            value: None,
        })
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum identifier
        ignored_any
    }
}

/// The keywords of one front-end call: the option struct's own fields, and sections (a nested
/// field of the struct whose fields are top-level keywords).
pub struct Keywords<'a> {
    /// What is being built, for errors without a field (`EnvConfig()`, `tune()`).
    pub what: &'a str,
    /// Every keyword accepted, in signature order (for the unknown-keyword error).
    pub known: &'a [&'a str],
    /// `(field, keywords)`: the keywords that go into the nested struct `field`.
    pub sections: &'a [(&'a str, &'a [&'a str])],
}

/// The option struct `T` from keyword arguments `kwargs` (`None`: all defaults); errors name
/// the keyword (see the module).
pub fn options<T: DeserializeOwned + serde::Serialize + Default>(
    kwargs: Option<&Bound<'_, PyDict>>,
    kw: &Keywords<'_>,
) -> crate::error::Result<T> {
    let mut entries: Vec<(String, Value<'_>)> = Vec::new();
    let mut sections: Vec<(&str, Entries<'_>)> =
        kw.sections.iter().map(|(f, _)| (*f, Vec::new())).collect();
    let mut unknown = Vec::new();
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            let key = key_str(&k).map_err(|e| e.into_error(kw.what))?;
            if !kw.known.contains(&key.as_str()) {
                unknown.push(key);
                continue;
            }
            if v.is_none() {
                // `None` is the default, as in a Python signature (an optional field's
                // default is `None` itself).
                continue;
            }
            match kw
                .sections
                .iter()
                .position(|(_, keys)| keys.contains(&key.as_str()))
            {
                Some(i) => sections[i].1.push((key, v)),
                None => entries.push((key, Value::Py(v))),
            }
        }
    }
    if !unknown.is_empty() {
        let list = |items: &mut dyn Iterator<Item = &str>| {
            let quoted: Vec<String> = items.map(|k| format!("'{k}'")).collect();
            format!("[{}]", quoted.join(", "))
        };
        return Err(Error::type_error(format!(
            "{} got unexpected keyword argument(s) {}; known: {}",
            kw.what,
            list(&mut unknown.iter().map(String::as_str)),
            list(&mut kw.known.iter().copied())
        )));
    }
    for (field, mut items) in sections {
        if items.is_empty() {
            continue;
        }
        // The section's other fields keep `T`'s defaults (serde would take the section
        // type's own: the tuner's analytic backend would become rapier).
        let py = kwargs.expect("items come from kwargs").py();
        let defaults = to_py(py, &T::default())?
            .cast_into::<PyDict>()
            .map_err(PyErr::from)?;
        if let Some(d) = defaults.get_item(field)? {
            let d = d.cast_into::<PyDict>().map_err(PyErr::from)?;
            for (k, v) in d.iter() {
                let k: String = k.extract()?;
                if !items.iter().any(|(given, _)| *given == k) {
                    items.push((k, v));
                }
            }
        }
        entries.push((field.to_string(), Value::Section(items)));
    }
    let map = Map {
        entries: entries.into_iter(),
        value: None,
    };
    T::deserialize(de::value::MapAccessDeserializer::new(map)).map_err(|e| e.into_error(kw.what))
}

/// A serde value from one Python object (a dict, list, number, ...); errors name `what` and
/// the path inside it.
pub fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> crate::error::Result<T> {
    T::deserialize(PyDe(obj.clone())).map_err(|e| e.at(Seg::Key(what.to_string())).into_error(what))
}

/// The defaults of option struct value `value` as the flat keywords of `kw`, in their order.
pub fn defaults<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
    kw: &Keywords<'_>,
) -> crate::error::Result<Bound<'py, PyDict>> {
    let full = to_py(py, value)?;
    let full = full.cast::<PyDict>().map_err(PyErr::from)?;
    let out = PyDict::new(py);
    for key in kw.known {
        let section = kw.sections.iter().find(|(_, keys)| keys.contains(key));
        let v = match section {
            Some((field, _)) => full.get_item(*field)?.and_then(|s| s.get_item(*key).ok()),
            None => full.get_item(*key)?,
        };
        out.set_item(*key, v.unwrap_or_else(|| py.None().into_bound(py)))?;
    }
    Ok(out)
}

/// A serde value as a Python object (through JSON).
pub fn to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> crate::error::Result<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| Error::invalid("result", e))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?)
}
