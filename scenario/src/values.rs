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

/// Most joints a scenario can describe (the messages' limit, `rbd::MAX_DOF`).
pub const MAX_JOINTS: usize = hilo_model::rbd::MAX_DOF;

/// A per-joint setting for a robot whose joint count the schema does not know yet
/// (a URDF's n comes from the file): one number for every joint, or a list of up to
/// [`MAX_JOINTS`]. [`Joints::size_for`] fixes it to the robot's n once that is known;
/// from then on it is exactly n numbers. `Copy`, no heap: the plant and the laws keep
/// it by value.
#[derive(Clone, Copy, PartialEq)]
pub struct Joints {
    /// One number given for every joint (not yet sized).
    broadcast: bool,
    len: usize,
    /// The list's length as written (it may exceed the capacity).
    written: usize,
    v: [f64; MAX_JOINTS],
}

impl Joints {
    /// `x` for every joint (sized by [`Self::size_for`]).
    pub const fn all(x: f64) -> Joints {
        let mut v = [0.0; MAX_JOINTS];
        v[0] = x;
        Joints {
            broadcast: true,
            len: 1,
            written: 1,
            v,
        }
    }
    /// Exactly these values.
    pub fn from_slice(xs: &[f64]) -> Joints {
        let mut v = [0.0; MAX_JOINTS];
        v[..xs.len()].copy_from_slice(xs);
        Joints {
            broadcast: false,
            len: xs.len(),
            written: xs.len(),
            v,
        }
    }
    /// The values (after [`Self::size_for`]: one per joint).
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.len]
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The seed robots' view. Their scenarios are sized for 4 joints by validation,
    /// so this is those four numbers.
    pub fn four(&self) -> [f64; 4] {
        debug_assert!(self.len == 4 || self.broadcast, "sized for {}", self.len);
        if self.broadcast {
            [self.v[0]; 4]
        } else {
            [self.v[0], self.v[1], self.v[2], self.v[3]]
        }
    }
    /// Fix to `n` joints: a single number is repeated; a list must have `n` entries.
    pub fn size_for(
        &mut self,
        n: usize,
        field: &str,
        c: &crate::check::Check,
    ) -> crate::check::Checked {
        if self.broadcast {
            let x = self.v[0];
            self.v[..n].fill(x);
            self.len = n;
            self.written = n;
            self.broadcast = false;
            return Ok(());
        }
        if self.written != n {
            return Err(c.err(
                field,
                format!("expected {n} values, found {}", self.written),
            ));
        }
        Ok(())
    }
}

impl fmt::Debug for Joints {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.broadcast {
            write!(f, "all({})", self.v[0])
        } else {
            self.as_slice().fmt(f)
        }
    }
}

impl Default for Joints {
    fn default() -> Self {
        Joints::all(0.0)
    }
}

impl From<[f64; 4]> for Joints {
    fn from(v: [f64; 4]) -> Self {
        Joints::from_slice(&v)
    }
}

impl serde::Serialize for Joints {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.as_slice().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Joints {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumbersVisitor::<Self>::new(None, true))
    }
}

impl FromNumbers for Joints {
    fn from_scalar(x: f64) -> Self {
        Joints::all(x)
    }
    fn from_list(v: Vec<f64>) -> Self {
        // A longer list keeps its first MAX_JOINTS numbers and its written length,
        // which `size_for` reports against the robot's n (never more than MAX_JOINTS).
        let mut j = Joints::from_slice(&v[..v.len().min(MAX_JOINTS)]);
        j.written = v.len();
        j
    }
}

/// Joints given only as a list (`[initial] q`: no broadcast).
pub fn joint_list<'de, D: Deserializer<'de>>(d: D) -> Result<Joints, D::Error> {
    d.deserialize_any(NumbersVisitor::<Joints>::new(None, false))
}

impl std::ops::Deref for Joints {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        self.as_slice()
    }
}
