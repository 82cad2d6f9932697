//! Load errors: one line each, naming the file, the element and the reason.

use thiserror::Error;

/// Why a URDF could not become a [`crate::rbd::Model`]. `file` is the path as given (or
/// `<string>`), `element` names the XML element with its line, e.g.
/// ``joint `elbow` (line 42)``.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UrdfError {
    #[error("{file}: cannot read: {reason}")]
    Io { file: String, reason: String },
    #[error("{file}: malformed XML: {reason}")]
    Xml { file: String, reason: String },
    /// A missing or invalid element or attribute.
    #[error("{file}: {element}: {reason}")]
    Invalid {
        file: String,
        element: String,
        reason: String,
    },
    #[error("{file}: {element}: joint type `{kind}` is not supported on the chain (revolute, continuous, prismatic or fixed)")]
    UnsupportedJoint {
        file: String,
        element: String,
        kind: String,
    },
    #[error("{file}: {element}: mimic joints are not supported on the chain (lock it by choosing a tip whose chain does not contain it)")]
    Mimic { file: String, element: String },
    #[error(
        "{file}: {element}: inertia is not positive semi-definite (principal moments {moments})"
    )]
    InertiaNotPositive {
        file: String,
        element: String,
        moments: String,
    },
    #[error("{file}: {element}: no <inertial> on a link of the chain that has children (a mass is needed here; write mass 0 explicitly for a massless link)")]
    MissingInertial { file: String, element: String },
    #[error("{file}: {element}: the links this joint moves have no inertia about its axis (zero mass where a mass is needed: M is singular)")]
    Massless { file: String, element: String },
    #[error("{file}: tip link `{tip}` does not exist")]
    NoSuchTip { file: String, tip: String },
    #[error("{file}: the tree has several leaves ({leaves}): choose the tip link")]
    SeveralLeaves { file: String, leaves: String },
    #[error("{file}: the chain from `{root}` to `{tip}` has no moving joint")]
    NoJoints {
        file: String,
        root: String,
        tip: String,
    },
    #[error("{file}: the chain from `{root}` to `{tip}` has {n} moving joints, more than the limit of {max}")]
    TooLong {
        file: String,
        root: String,
        tip: String,
        n: usize,
        max: usize,
    },
}
