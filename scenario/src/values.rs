//! Value shapes the schema shares: a per-joint setting given as one number or one per
//! joint, and a list given as one number or one per parameter.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

/// `N` numbers given as one number for all of them or a list of exactly `N`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerJoint<const N: usize>(pub [f64; N]);

impl<'de, const N: usize> Deserialize<'de> for PerJoint<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumbersVisitor::<Self>::new(Some(N), true))
    }
}

impl<const N: usize> FromNumbers for PerJoint<N> {
    fn from_scalar(x: f64) -> Self {
        PerJoint([x; N])
    }
    fn from_list(v: Vec<f64>) -> Self {
        let mut out = [0.0; N];
        out.copy_from_slice(&v);
        PerJoint(out)
    }
}

/// One number for every entry, or an explicit list whose length is checked later
/// (against the robot's parameter count, which the schema alone does not know).
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    All(f64),
    Each(Vec<f64>),
}

impl Values {
    /// The list for `n` entries; `None` if an explicit list has another length.
    pub fn for_n(&self, n: usize) -> Option<Vec<f64>> {
        match self {
            Values::All(x) => Some(vec![*x; n]),
            Values::Each(v) if v.len() == n => Some(v.clone()),
            Values::Each(_) => None,
        }
    }
    /// Every number given, for range checks (`[i]` is the list index).
    pub fn as_slice(&self) -> &[f64] {
        match self {
            Values::All(x) => std::slice::from_ref(x),
            Values::Each(v) => v,
        }
    }
}

impl<'de> Deserialize<'de> for Values {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumbersVisitor::<Self>::new(None, true))
    }
}

impl FromNumbers for Values {
    fn from_scalar(x: f64) -> Self {
        Values::All(x)
    }
    fn from_list(v: Vec<f64>) -> Self {
        Values::Each(v)
    }
}

/// What a "number or list of numbers" visitor builds.
trait FromNumbers: Sized {
    fn from_scalar(x: f64) -> Self;
    fn from_list(v: Vec<f64>) -> Self;
}

/// Accepts a list of numbers (of `len` entries, if given) and, if `scalar`, one
/// integer or float for all of them.
struct NumbersVisitor<T> {
    len: Option<usize>,
    scalar: bool,
    _out: PhantomData<T>,
}

impl<T> NumbersVisitor<T> {
    fn new(len: Option<usize>, scalar: bool) -> Self {
        NumbersVisitor {
            len,
            scalar,
            _out: PhantomData,
        }
    }
    fn one<E: de::Error>(&self, x: f64, as_found: de::Unexpected) -> Result<T, E>
    where
        T: FromNumbers,
    {
        if self.scalar {
            Ok(T::from_scalar(x))
        } else {
            Err(E::invalid_type(as_found, self))
        }
    }
}

impl<'de, T: FromNumbers> Visitor<'de> for NumbersVisitor<T> {
    type Value = T;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let either = if self.scalar { "a number or " } else { "" };
        match self.len {
            Some(n) => write!(f, "{either}an array of {n} numbers"),
            None => write!(f, "{either}an array of numbers"),
        }
    }
    fn visit_f64<E: de::Error>(self, x: f64) -> Result<T, E> {
        self.one(x, de::Unexpected::Float(x))
    }
    fn visit_i64<E: de::Error>(self, x: i64) -> Result<T, E> {
        self.one(x as f64, de::Unexpected::Signed(x))
    }
    fn visit_u64<E: de::Error>(self, x: u64) -> Result<T, E> {
        self.one(x as f64, de::Unexpected::Unsigned(x))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<T, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            v.push(x);
        }
        if let Some(n) = self.len {
            if v.len() != n {
                return Err(de::Error::custom(format!(
                    "expected {n} values, found {}",
                    v.len()
                )));
            }
        }
        Ok(T::from_list(v))
    }
}

/// Exactly `N` numbers, as a list (`[f64; N]` itself reports a long list without
/// saying how long it should be).
struct Exactly<const N: usize>([f64; N]);

impl<const N: usize> FromNumbers for Exactly<N> {
    fn from_scalar(x: f64) -> Self {
        Exactly([x; N])
    }
    fn from_list(v: Vec<f64>) -> Self {
        let mut out = [0.0; N];
        out.copy_from_slice(&v);
        Exactly(out)
    }
}

/// Deserialize `[f64; N]` from a list of exactly `N` numbers.
pub fn exactly<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    d.deserialize_any(NumbersVisitor::<Exactly<N>>::new(Some(N), false))
        .map(|e| e.0)
}

/// Deserialize `[f64; N]` from one number (for every entry) or a list of `N`.
pub fn per_joint<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    PerJoint::<N>::deserialize(d).map(|p| p.0)
}
