//! A small reader over a TOML table that tracks where it is, so every error can name
//! the file, the dotted field and the reason in one line, and unknown keys are caught.

use crate::error::{HiloError, Result};
use std::collections::BTreeSet;
use toml::{Table, Value};

pub struct Fields<'a> {
    file: &'a str,
    prefix: String,
    table: &'a Table,
    used: BTreeSet<String>,
}

impl<'a> Fields<'a> {
    pub fn new(file: &'a str, prefix: &str, table: &'a Table) -> Self {
        Fields {
            file,
            prefix: prefix.to_string(),
            table,
            used: BTreeSet::new(),
        }
    }
    pub fn path(&self, key: &str) -> String {
        format!("{}{}", self.prefix, key)
    }
    pub fn err(&self, key: &str, reason: impl Into<String>) -> HiloError {
        HiloError::config(self.file, self.path(key), reason)
    }
    pub fn file(&self) -> &'a str {
        self.file
    }
    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }
    pub fn raw(&mut self, key: &str) -> Option<&'a Value> {
        self.used.insert(key.to_string());
        self.table.get(key)
    }
    fn num(&self, key: &str, v: &Value) -> Result<f64> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(
                    key,
                    format!("expected a number, found {}", other.type_str()),
                ))
            }
        };
        if !x.is_finite() {
            return Err(self.err(key, "must be a finite number"));
        }
        Ok(x)
    }
    pub fn f64_opt(&mut self, key: &str) -> Result<Option<f64>> {
        match self.raw(key) {
            None => Ok(None),
            Some(v) => self.num(key, v).map(Some),
        }
    }
    pub fn f64_or(&mut self, key: &str, default: f64) -> Result<f64> {
        Ok(self.f64_opt(key)?.unwrap_or(default))
    }
    /// A number that must be > 0.
    pub fn positive_or(&mut self, key: &str, default: f64) -> Result<f64> {
        let v = self.f64_or(key, default)?;
        if v <= 0.0 {
            return Err(self.err(key, format!("must be > 0, got {v}")));
        }
        Ok(v)
    }
    pub fn u64_or(&mut self, key: &str, default: u64) -> Result<u64> {
        match self.raw(key) {
            None => Ok(default),
            Some(Value::Integer(i)) if *i >= 0 => Ok(*i as u64),
            Some(Value::Integer(i)) => Err(self.err(key, format!("must be ≥ 0, got {i}"))),
            Some(other) => Err(self.err(
                key,
                format!("expected an integer, found {}", other.type_str()),
            )),
        }
    }
    pub fn bool_or(&mut self, key: &str, default: bool) -> Result<bool> {
        match self.raw(key) {
            None => Ok(default),
            Some(Value::Boolean(b)) => Ok(*b),
            Some(other) => Err(self.err(
                key,
                format!("expected true or false, found {}", other.type_str()),
            )),
        }
    }
    pub fn str_opt(&mut self, key: &str) -> Result<Option<&'a str>> {
        match self.raw(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(other) => Err(self.err(
                key,
                format!("expected a string, found {}", other.type_str()),
            )),
        }
    }
    pub fn str_req(&mut self, key: &str) -> Result<&'a str> {
        self.str_opt(key)?.ok_or_else(|| self.err(key, "missing"))
    }
    /// An array of exactly `N` finite numbers.
    pub fn arr_opt<const N: usize>(&mut self, key: &str) -> Result<Option<[f64; N]>> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let Value::Array(items) = v else {
            return Err(self.err(
                key,
                format!("expected an array of {N} numbers, found {}", v.type_str()),
            ));
        };
        if items.len() != N {
            return Err(self.err(key, format!("expected {N} values, found {}", items.len())));
        }
        let mut out = [0.0; N];
        for (i, item) in items.iter().enumerate() {
            out[i] = self.num(&format!("{key}[{i}]"), item)?;
        }
        Ok(Some(out))
    }
    pub fn arr_or<const N: usize>(&mut self, key: &str, default: [f64; N]) -> Result<[f64; N]> {
        Ok(self.arr_opt(key)?.unwrap_or(default))
    }
    /// Like `arr_or` but a single number is broadcast to all entries.
    pub fn arr_or_scalar<const N: usize>(
        &mut self,
        key: &str,
        default: [f64; N],
    ) -> Result<[f64; N]> {
        match self.table.get(key) {
            Some(Value::Float(_)) | Some(Value::Integer(_)) => Ok([self.f64_or(key, 0.0)?; N]),
            _ => self.arr_or(key, default),
        }
    }
    pub fn table_opt(&mut self, key: &str) -> Result<Option<&'a Table>> {
        match self.raw(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(other) => {
                Err(self.err(key, format!("expected a table, found {}", other.type_str())))
            }
        }
    }
    /// Sub-reader for `[key]` (an empty table if absent).
    pub fn sub(&mut self, key: &str, empty: &'a Table) -> Result<Fields<'a>> {
        let t = self.table_opt(key)?.unwrap_or(empty);
        Ok(Fields::new(
            self.file,
            &format!("{}{}.", self.prefix, key),
            t,
        ))
    }
    /// Error on any key that was never asked for.
    pub fn finish(self) -> Result<()> {
        for k in self.table.keys() {
            if !self.used.contains(k) {
                return Err(self.err(k, "unknown key"));
            }
        }
        Ok(())
    }
}
