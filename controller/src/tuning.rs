//! The controller's `hilo/<session>/params` server: one request taken at a time,
//! between two cycles (after a torque went out, or while waiting for the next state),
//! never inside `update()`. A list or a refusal is answered at once; a valid set is
//! applied at once and answered after the next computed cycle — the first to use
//! it, which the answer names. Preallocated; a cycle with no request costs one
//! non-blocking receive.

use hilo_wire::messages::TelemetryMsg;
use hilo_wire::params::{op, ParamResponse, MAX_TUNABLES};
use hilo_wire::session::{self, ParamActive, ParamServer, Session};
use hilo_wire::WireError;
use shared::error::Result;

use crate::law::{ControlLaw, Tunable};
use crate::params::{ParamTable, Refusal};

/// What the parameter server needs of a law: its declarations, and reading and
/// setting a value. Every [`ControlLaw`] has it; the controller loop's served law
/// (a seed law or an n-joint chain law) forwards it.
pub trait Tunables {
    fn name(&self) -> &'static str;
    fn tunables(&self) -> &'static [Tunable];
    fn param(&self, i: usize) -> f64;
    fn set_param(&mut self, i: usize, v: f64);
}

impl<L: ControlLaw> Tunables for L {
    fn name(&self) -> &'static str {
        ControlLaw::name(self)
    }
    fn tunables(&self) -> &'static [Tunable] {
        ControlLaw::tunables(self)
    }
    fn param(&self, i: usize) -> f64 {
        ControlLaw::param(self, i)
    }
    fn set_param(&mut self, i: usize, v: f64) {
        ControlLaw::set_param(self, i, v)
    }
}

pub struct Tuning {
    server: ParamServer,
    table: ParamTable,
    resp: ParamResponse,
    /// A set applied but not yet used by a cycle.
    ack: Option<ParamActive>,
    vals: [f64; MAX_TUNABLES],
}

impl Tuning {
    /// Serve `law`'s declarations in `sess` (a law without tunables is served too,
    /// so `hilo param` can say so instead of finding no controller).
    pub fn new<L: Tunables>(sess: &Session, law: &L) -> Result<Tuning> {
        let server =
            sess.params(true)?
                .server_builder()
                .create()
                .map_err(|e| WireError::Params {
                    service: session::service_name(&sess.name, "params"),
                    reason: format!("cannot create the server: {e:?}"),
                })?;
        Ok(Tuning {
            server,
            table: ParamTable::new(law),
            resp: ParamResponse::zeroed(),
            ack: None,
            vals: [0.0; MAX_TUNABLES],
        })
    }

    /// Take one request, if any (`cycles`: computed so far, for the answer).
    pub fn poll<L: Tunables>(&mut self, law: &mut L, cycles: u64) {
        if self.ack.is_some() {
            return;
        }
        let Ok(Some(req)) = self.server.receive() else {
            return;
        };
        if req.payload().op == op::LIST {
            self.respond(law, &req, None, cycles);
            return;
        }
        match self.table.validate(req.payload()) {
            Ok(changes) => {
                self.table.apply(law, &changes);
                self.ack = Some(req);
            }
            Err(e) => self.respond(law, &req, Some(&e), cycles),
        }
    }

    /// Cycle `seq` has been computed (its torque is out): if it was the first with a
    /// change, answer the change naming it.
    #[inline]
    pub fn computed<L: Tunables>(&mut self, law: &L, seq: u64, cycles: u64) {
        if let Some(req) = self.ack.take() {
            self.table.took_effect(seq);
            self.respond(law, &req, None, cycles);
        }
    }

    /// The values, revision and effective cycle into this cycle's telemetry.
    #[inline]
    pub fn fill_telemetry<L: Tunables>(&mut self, law: &L, tel: &mut TelemetryMsg) {
        let n = self.table.values(law, &mut self.vals);
        tel.set_params(&self.vals[..n]);
        tel.param_rev = self.table.rev();
        tel.param_seq = self.table.effective_seq();
    }

    /// A client that went away is no concern of the loop's: a failed send is dropped.
    fn respond<L: Tunables>(
        &mut self,
        law: &L,
        req: &ParamActive,
        refusal: Option<&Refusal>,
        cycles: u64,
    ) {
        self.table.fill(law, refusal, &mut self.resp);
        self.resp.cycles = cycles;
        let _ = req.send_copy(self.resp);
    }
}
