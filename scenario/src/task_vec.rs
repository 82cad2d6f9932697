//! A task-space vector as written: 2 numbers (x, y) for the planar seed arm, 3 (x, y,
//! z) for a URDF robot's tip position. Which one a robot needs is checked once the
//! robot is known (`file.rs`), so the schema keeps the length as written.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

/// Most task coordinates a trajectory can have (a position in space).
pub const MAX_TASK_DIM: usize = 3;

/// 2 or 3 numbers, by value (`Copy`, no heap: the laws keep it).
#[derive(Clone, Copy, PartialEq)]
pub struct TaskVec {
    len: usize,
    v: [f64; MAX_TASK_DIM],
}

impl TaskVec {
    /// `n` zeros (an absent amplitude, omega or phase of an `n`-D curve).
    pub fn zeros(n: usize) -> TaskVec {
        TaskVec {
            len: n.min(MAX_TASK_DIM),
            v: [0.0; MAX_TASK_DIM],
        }
    }
    /// The numbers as written.
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.len]
    }
    /// 2 for a planar task, 3 for a spatial one.
    pub fn dim(&self) -> usize {
        self.len
    }
    /// The planar view (x, y). Validation has checked that a planar4 scenario's task
    /// vectors have exactly two entries.
    pub fn two(&self) -> [f64; 2] {
        debug_assert_eq!(self.len, 2, "a planar task vector");
        [self.v[0], self.v[1]]
    }
    /// The spatial view (x, y, z). Validation has checked that a URDF scenario's task
    /// vectors have exactly three entries.
    pub fn three(&self) -> [f64; 3] {
        debug_assert_eq!(self.len, 3, "a spatial task vector");
        self.v
    }
}

impl From<[f64; 2]> for TaskVec {
    fn from(x: [f64; 2]) -> Self {
        TaskVec {
            len: 2,
            v: [x[0], x[1], 0.0],
        }
    }
}

impl From<[f64; 3]> for TaskVec {
    fn from(v: [f64; 3]) -> Self {
        TaskVec { len: 3, v }
    }
}

impl fmt::Debug for TaskVec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.as_slice().fmt(f)
    }
}

impl<'de> Deserialize<'de> for TaskVec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(TaskVecVisitor)
    }
}

struct TaskVecVisitor;

impl<'de> Visitor<'de> for TaskVecVisitor {
    type Value = TaskVec;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of 2 numbers (planar) or 3 (x, y, z)")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<TaskVec, A::Error> {
        let mut v = [0.0; MAX_TASK_DIM];
        let mut len = 0;
        while let Some(x) = seq.next_element::<f64>()? {
            if len < MAX_TASK_DIM {
                v[len] = x;
            }
            len += 1;
        }
        if !(2..=MAX_TASK_DIM).contains(&len) {
            return Err(de::Error::custom(format!(
                "expected 2 or 3 values, found {len}"
            )));
        }
        Ok(TaskVec { len, v })
    }
}
