//! `hilo param list|set --session S`: the tunable parameters of a running session's
//! controller, over its `hilo/<session>/params` request-response service. The
//! controller validates and applies (between two cycles) and answers; this side only
//! asks, waits a bounded time, and prints.

use std::time::{Duration, Instant};

use hilo_wire::params::{status, ParamRequest, ParamResponse, MAX_TUNABLES};
use hilo_wire::session::{ParamClient, Session};
use hilo_wire::WireError;

#[derive(clap::Args, Debug, Clone)]
pub struct ParamArgs {
    #[command(subcommand)]
    pub command: ParamCommand,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum ParamCommand {
    /// Each tunable parameter of the session's control law: unit, range, default, current value.
    List(Target),
    /// Change parameters between two cycles, all or none: `hilo param set --session S kp=120 kd=20`.
    /// Prints the cycle the change took effect at.
    Set {
        #[command(flatten)]
        target: Target,
        /// `name=value` pairs.
        #[arg(required = true, value_name = "NAME=VALUE")]
        pairs: Vec<String>,
        /// Send the same change this many times (a load for measuring what tuning costs
        /// the loop: scripts/param-cost.sh).
        #[arg(long, default_value_t = 1, hide = true)]
        repeat: u32,
        /// Pause between repeats, ms.
        #[arg(long, default_value_t = 10, hide = true)]
        interval_ms: u64,
    },
}

#[derive(clap::Args, Debug, Clone)]
pub struct Target {
    /// Session whose controller to ask.
    #[arg(long, default_value = "default")]
    pub session: String,
    /// Give up when the controller has not answered within this many ms (it answers
    /// between two cycles, so a loop that does not cycle does not answer).
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    #[error("argument `{arg}`: {reason}")]
    Pair { arg: String, reason: &'static str },
    #[error("at most {MAX_TUNABLES} parameters per request")]
    TooMany,
    #[error(transparent)]
    Wire(#[from] WireError),
    #[error("session `{session}`: no controller serves parameters (the service is there, its controller is not)")]
    NoServer { session: String },
    #[error("session `{session}`: no answer within {ms} ms: the controller answers between cycles, and its loop is not cycling (no plant, or paused)")]
    Timeout { session: String, ms: u64 },
    #[error("session `{session}`: the controller refused: {reason}; nothing changed")]
    Refused { session: String, reason: String },
    #[error("session `{session}`: {what} failed: {reason}")]
    Ipc {
        session: String,
        what: &'static str,
        reason: String,
    },
}

impl ParamError {
    /// 2 for bad input (a malformed pair, a refused value), 1 for a runtime failure.
    fn exit_code(&self) -> i32 {
        match self {
            ParamError::Pair { .. } | ParamError::TooMany | ParamError::Refused { .. } => 2,
            ParamError::Wire(e) => e.exit_code(),
            _ => 1,
        }
    }
}

pub fn run(args: &ParamArgs) -> i32 {
    let (result, session) = match &args.command {
        ParamCommand::List(t) => (
            Asker::new(t)
                .and_then(|a| a.ask(&ParamRequest::list()))
                .map(|r| print_list(&t.session, &r)),
            &t.session,
        ),
        ParamCommand::Set {
            target,
            pairs,
            repeat,
            interval_ms,
        } => (
            set(target, pairs, *repeat, Duration::from_millis(*interval_ms)),
            &target.session,
        ),
    };
    // Joining made the session's management file if there was no session: the last
    // process of a session removes it, and that may be this one.
    shared::leftovers::remove_if_unused(session);
    match result {
        Ok(()) => 0,
        Err(e) => {
            shared::say!("hilo param: error: {e}");
            e.exit_code()
        }
    }
}

/// `kp=120 kd=20` as a request (values as Rust parses them: `nan`, `inf` included, so
/// the controller's refusal is the one the user sees).
fn parse_pairs(pairs: &[String]) -> Result<ParamRequest, ParamError> {
    let mut parsed: Vec<(&str, f64)> = Vec::with_capacity(pairs.len());
    for arg in pairs {
        let pair = |reason| ParamError::Pair {
            arg: arg.clone(),
            reason,
        };
        let (name, value) = arg
            .split_once('=')
            .ok_or_else(|| pair("expected name=value"))?;
        if name.is_empty() || name.len() >= hilo_wire::params::PARAM_NAME_LEN {
            return Err(pair("the name must have 1 to 23 bytes"));
        }
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| pair("the value is not a number"))?;
        parsed.push((name, v));
    }
    ParamRequest::set(&parsed).ok_or(ParamError::TooMany)
}

fn set(t: &Target, pairs: &[String], repeat: u32, pause: Duration) -> Result<(), ParamError> {
    let req = parse_pairs(pairs)?;
    let asker = Asker::new(t)?;
    for i in 0..repeat.max(1) {
        if i > 0 {
            std::thread::sleep(pause);
        }
        print_set(&t.session, pairs, &asker.ask(&req)?);
    }
    Ok(())
}

/// A client of the session's parameter service (its node lives as long as it).
struct Asker<'a> {
    t: &'a Target,
    _sess: Session,
    client: ParamClient,
}

impl<'a> Asker<'a> {
    fn new(t: &'a Target) -> Result<Self, ParamError> {
        let sess = Session::join(&t.session, "param")?;
        let client = sess
            .params(false)?
            .client_builder()
            .create()
            .map_err(|e| ipc(t, "creating the client", &e))?;
        Ok(Asker {
            t,
            _sess: sess,
            client,
        })
    }

    /// Send one request, wait (bounded) for its one answer.
    fn ask(&self, req: &ParamRequest) -> Result<ParamResponse, ParamError> {
        let t = self.t;
        let pending = self
            .client
            .send_copy(*req)
            .map_err(|e| ipc(t, "sending", &e))?;
        if pending.number_of_server_connections() == 0 {
            return Err(ParamError::NoServer {
                session: t.session.clone(),
            });
        }
        let until = Instant::now() + Duration::from_millis(t.timeout_ms);
        loop {
            if let Some(r) = pending.receive().map_err(|e| ipc(t, "receiving", &e))? {
                if r.status == status::REFUSED {
                    return Err(ParamError::Refused {
                        session: t.session.clone(),
                        reason: r.reason(),
                    });
                }
                return Ok(*r);
            }
            if Instant::now() >= until {
                return Err(ParamError::Timeout {
                    session: t.session.clone(),
                    ms: t.timeout_ms,
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn ipc(t: &Target, what: &'static str, e: &dyn std::fmt::Debug) -> ParamError {
    ParamError::Ipc {
        session: t.session.clone(),
        what,
        reason: format!("{e:?}"),
    }
}

/// A value, or "per joint" for a per-joint gain whose joints differ (NaN).
fn show(v: f64) -> String {
    if v.is_nan() {
        "per joint".into()
    } else {
        format!("{v}")
    }
}

fn print_list(session: &str, r: &ParamResponse) {
    let e = r.entries();
    if e.is_empty() {
        println!("session `{session}`: the control law declares no tunable parameters");
        return;
    }
    println!(
        "session `{session}`: {} tunable parameter(s), {} cycles computed, {} change(s) applied{}",
        e.len(),
        r.cycles,
        r.rev,
        if r.rev > 0 {
            format!(", the last at cycle {}", r.effective_seq)
        } else {
            String::new()
        }
    );
    println!(
        "{:<14} {:<10} {:>10} {:>10} {:>12} {:>12}",
        "name", "unit", "min", "max", "default", "current"
    );
    for p in &e {
        println!(
            "{:<14} {:<10} {:>10} {:>10} {:>12} {:>12}",
            p.name,
            p.unit,
            p.min,
            p.max,
            show(p.default),
            show(p.current)
        );
    }
}

fn print_set(session: &str, pairs: &[String], r: &ParamResponse) {
    println!(
        "session `{session}`: {} took effect at cycle {} (change #{})",
        pairs.join(" "),
        r.effective_seq,
        r.rev
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_parse_and_malformed_ones_name_the_argument() {
        let r = parse_pairs(&["kp=120".into(), "kd= 20".into(), "x=nan".into()]).unwrap();
        assert_eq!((r.len(), r.values[0], r.values[1]), (3, 120.0, 20.0));
        assert!(
            r.values[2].is_nan(),
            "NaN goes to the controller, which refuses it"
        );
        for (arg, reason) in [
            ("kp", "expected name=value"),
            ("=3", "the name must have 1 to 23 bytes"),
            ("kp=fast", "the value is not a number"),
        ] {
            let e = parse_pairs(&[arg.into()]).unwrap_err();
            assert_eq!(e.to_string(), format!("argument `{arg}`: {reason}"));
            assert_eq!(e.exit_code(), 2);
        }
    }
}
