//! Live tuning, the controller's side: a `hilo param` request checked against the
//! law's declarations ([`ParamTable::validate`]), applied between two cycles
//! ([`ParamTable::apply`]), and answered with the declarations and current values
//! ([`ParamTable::fill`]). A plain struct, so the rules are unit-tested without a
//! process; nothing here allocates (reasons are written into the response's fixed
//! buffer), because it runs on the loop's thread.

use std::fmt::{self, Write as _};

use hilo_wire::messages::put_str;
use hilo_wire::params::{
    op, status, trim_nul, ParamRequest, ParamResponse, MAX_TUNABLES, PARAM_NAME_LEN,
};

use crate::law::Tunable;
use crate::tuning::Tunables;

/// Why a request changed nothing (one line; the law keeps its values).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("law `{law}` declares no tunable parameters")]
    NoTunables { law: &'static str },
    #[error("nothing to set: give name=value pairs")]
    Empty,
    #[error("unknown parameter `{}`", Lossy(name))]
    Unknown { name: [u8; PARAM_NAME_LEN] },
    #[error("{name} = {value}: not a finite number")]
    NonFinite { name: &'static str, value: f64 },
    #[error("{name} = {value}: out of range [{min}, {max}] {unit}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("{name} is given twice")]
    Twice { name: &'static str },
    #[error("unknown request (op {op})")]
    BadOp { op: u32 },
}

/// A NUL-padded name shown as text, invalid UTF-8 replaced (no allocation).
struct Lossy<'a>(&'a [u8; PARAM_NAME_LEN]);

impl fmt::Display for Lossy<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for chunk in trim_nul(self.0).utf8_chunks() {
            f.write_str(chunk.valid())?;
            if !chunk.invalid().is_empty() {
                f.write_char('\u{fffd}')?;
            }
        }
        Ok(())
    }
}

/// A checked set request: the parameters' indices and new values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Changes {
    n: usize,
    index: [usize; MAX_TUNABLES],
    value: [f64; MAX_TUNABLES],
}

impl Changes {
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.n).map(|k| (self.index[k], self.value[k]))
    }
}

/// The law's declarations, their defaults, and the changes applied so far.
#[derive(Clone, Debug)]
pub struct ParamTable {
    law: &'static str,
    decl: &'static [Tunable],
    default: [f64; MAX_TUNABLES],
    /// Changes applied so far.
    rev: u32,
    /// The first cycle computed with change `rev` (valid once `rev > 0` and acked).
    effective_seq: u64,
}

impl ParamTable {
    /// The law's declarations (at most [`MAX_TUNABLES`] are served) and their values
    /// now, which become the defaults.
    pub fn new<L: Tunables>(law: &L) -> Self {
        let decl = law.tunables();
        let decl = &decl[..decl.len().min(MAX_TUNABLES)];
        let mut default = [f64::NAN; MAX_TUNABLES];
        for (i, d) in default.iter_mut().enumerate().take(decl.len()) {
            *d = law.param(i);
        }
        ParamTable {
            law: law.name(),
            decl,
            default,
            rev: 0,
            effective_seq: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.decl.len()
    }
    pub fn is_empty(&self) -> bool {
        self.decl.is_empty()
    }
    pub fn rev(&self) -> u32 {
        self.rev
    }
    pub fn effective_seq(&self) -> u64 {
        self.effective_seq
    }

    /// All of the request's pairs, checked; any bad one refuses the whole request.
    pub fn validate(&self, req: &ParamRequest) -> Result<Changes, Refusal> {
        if req.op != op::SET {
            return Err(Refusal::BadOp { op: req.op });
        }
        if self.decl.is_empty() {
            return Err(Refusal::NoTunables { law: self.law });
        }
        if req.is_empty() {
            return Err(Refusal::Empty);
        }
        let mut c = Changes {
            n: 0,
            index: [0; MAX_TUNABLES],
            value: [0.0; MAX_TUNABLES],
        };
        for k in 0..req.len() {
            let name = req.name(k);
            let Some(i) = self.decl.iter().position(|t| t.name.as_bytes() == name) else {
                return Err(Refusal::Unknown { name: req.names[k] });
            };
            let (t, v) = (&self.decl[i], req.values[k]);
            if !v.is_finite() {
                return Err(Refusal::NonFinite {
                    name: t.name,
                    value: v,
                });
            }
            if !(t.min..=t.max).contains(&v) {
                return Err(Refusal::OutOfRange {
                    name: t.name,
                    value: v,
                    min: t.min,
                    max: t.max,
                    unit: t.unit,
                });
            }
            if c.index[..c.n].contains(&i) {
                return Err(Refusal::Twice { name: t.name });
            }
            c.index[c.n] = i;
            c.value[c.n] = v;
            c.n += 1;
        }
        Ok(c)
    }

    /// Give the law the checked values (between two cycles); the change's effective
    /// cycle is set by [`Self::took_effect`] once a cycle has used them.
    pub fn apply<L: Tunables>(&mut self, law: &mut L, changes: &Changes) {
        for (i, v) in changes.iter() {
            law.set_param(i, v);
        }
        self.rev += 1;
    }

    /// Cycle `seq` was the first computed with change `rev`.
    pub fn took_effect(&mut self, seq: u64) {
        self.effective_seq = seq;
    }

    /// The current values, in declaration order, into `out` (returns the count).
    pub fn values<L: Tunables>(&self, law: &L, out: &mut [f64; MAX_TUNABLES]) -> usize {
        for (i, o) in out.iter_mut().enumerate().take(self.decl.len()) {
            *o = law.param(i);
        }
        self.decl.len()
    }

    /// The answer: declarations, defaults, current values, this revision and, for a
    /// refusal, its reason.
    pub fn fill<L: Tunables>(&self, law: &L, refusal: Option<&Refusal>, r: &mut ParamResponse) {
        r.n = self.decl.len() as u32;
        r.rev = self.rev as u64;
        r.effective_seq = self.effective_seq;
        for (i, t) in self.decl.iter().enumerate() {
            put_str(&mut r.names[i], t.name);
            put_str(&mut r.units[i], t.unit);
            (r.min[i], r.max[i]) = (t.min, t.max);
            r.default[i] = self.default[i];
            r.current[i] = law.param(i);
        }
        r.status = status::OK;
        r.reason = [0; hilo_wire::params::PARAM_REASON_LEN];
        if let Some(e) = refusal {
            r.status = status::REFUSED;
            let mut w = FixedWriter {
                buf: &mut r.reason,
                len: 0,
            };
            let _ = write!(w, "{e}");
        }
    }
}

/// `fmt::Write` into a fixed (zeroed) byte buffer, truncating on a char boundary and
/// leaving its last byte for the NUL.
struct FixedWriter<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl fmt::Write for FixedWriter<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.buf.len().saturating_sub(1 + self.len);
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.buf[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{Command, ControlError, ControlLaw, LawInput};
    use hilo_model::model::Vec4;

    /// A law with two tunables, kp ∈ [0, 1000] and kd ∈ [0, 100].
    struct Two {
        kp: f64,
        kd: f64,
    }
    const DECL: &[Tunable] = &[
        Tunable {
            name: "kp",
            unit: "1/s²",
            min: 0.0,
            max: 1000.0,
        },
        Tunable {
            name: "kd",
            unit: "1/s",
            min: 0.0,
            max: 100.0,
        },
    ];
    impl ControlLaw for Two {
        fn name(&self) -> &'static str {
            "two"
        }
        fn start(&mut self, _: &LawInput) {}
        fn update(&mut self, _: &LawInput, _: f64) -> Result<Command, ControlError> {
            Ok(Command {
                tau: Vec4::zeros(),
                q_des: None,
                x_des: None,
            })
        }
        fn tunables(&self) -> &'static [Tunable] {
            DECL
        }
        fn param(&self, i: usize) -> f64 {
            [self.kp, self.kd][i]
        }
        fn set_param(&mut self, i: usize, v: f64) {
            *[&mut self.kp, &mut self.kd][i] = v;
        }
    }

    fn refused(t: &ParamTable, law: &Two, pairs: &[(&str, f64)]) -> String {
        let e = t.validate(&ParamRequest::set(pairs).unwrap()).unwrap_err();
        let mut r = ParamResponse::zeroed();
        t.fill(law, Some(&e), &mut r);
        assert_eq!(r.status, status::REFUSED);
        r.reason()
    }

    #[test]
    fn a_valid_set_applies_every_pair_and_counts_a_revision() {
        let mut law = Two {
            kp: 100.0,
            kd: 20.0,
        };
        let mut t = ParamTable::new(&law);
        let c = t
            .validate(&ParamRequest::set(&[("kp", 120.0), ("kd", 25.0)]).unwrap())
            .unwrap();
        t.apply(&mut law, &c);
        t.took_effect(42);
        assert_eq!(
            (law.kp, law.kd, t.rev(), t.effective_seq()),
            (120.0, 25.0, 1, 42)
        );
        let mut r = ParamResponse::zeroed();
        t.fill(&law, None, &mut r);
        let e = r.entries();
        assert_eq!((r.status, r.rev, r.effective_seq), (status::OK, 1, 42));
        assert_eq!((e[0].name.as_str(), e[0].unit.as_str()), ("kp", "1/s²"));
        assert_eq!((e[0].default, e[0].current), (100.0, 120.0));
        assert_eq!((e[1].min, e[1].max, e[1].current), (0.0, 100.0, 25.0));
    }

    #[test]
    fn refusals_name_the_reason_and_change_nothing() {
        let law = Two {
            kp: 100.0,
            kd: 20.0,
        };
        let t = ParamTable::new(&law);
        assert_eq!(refused(&t, &law, &[("ki", 1.0)]), "unknown parameter `ki`");
        assert_eq!(
            refused(&t, &law, &[("kp", 1e9)]),
            "kp = 1000000000: out of range [0, 1000] 1/s²"
        );
        assert_eq!(
            refused(&t, &law, &[("kd", -1.0)]),
            "kd = -1: out of range [0, 100] 1/s"
        );
        assert_eq!(
            refused(&t, &law, &[("kp", f64::NAN)]),
            "kp = NaN: not a finite number"
        );
        assert_eq!(
            refused(&t, &law, &[("kd", f64::INFINITY)]),
            "kd = inf: not a finite number"
        );
        assert_eq!(
            refused(&t, &law, &[("kp", 1.0), ("kp", 2.0)]),
            "kp is given twice"
        );
        assert_eq!(
            refused(&t, &law, &[]),
            "nothing to set: give name=value pairs"
        );
        // One bad pair refuses the good one with it: all or nothing.
        assert!(t
            .validate(&ParamRequest::set(&[("kp", 120.0), ("kd", 1e3)]).unwrap())
            .is_err());
        let mut r = ParamResponse::zeroed();
        t.fill(&law, None, &mut r);
        assert_eq!((r.current[0], r.current[1], r.rev), (100.0, 20.0, 0));
    }

    #[test]
    fn a_law_without_tunables_refuses_and_long_reasons_are_cut_on_a_char_boundary() {
        struct None0;
        impl ControlLaw for None0 {
            fn name(&self) -> &'static str {
                "fixed"
            }
            fn start(&mut self, _: &LawInput) {}
            fn update(&mut self, _: &LawInput, _: f64) -> Result<Command, ControlError> {
                Err(ControlError::NonFiniteInput)
            }
        }
        let t = ParamTable::new(&None0);
        let e = t
            .validate(&ParamRequest::set(&[("kp", 1.0)]).unwrap())
            .unwrap_err();
        assert_eq!(e.to_string(), "law `fixed` declares no tunable parameters");
        let mut buf = [0xffu8; 8];
        let mut w = FixedWriter {
            buf: &mut buf,
            len: 0,
        };
        let _ = write!(w, "ééééé");
        assert_eq!(std::str::from_utf8(&buf[..6]).unwrap(), "ééé");
        assert_eq!(
            buf[6..],
            [0xff, 0xff],
            "no half character, and room for the NUL"
        );
    }
}
