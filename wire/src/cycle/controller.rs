//! The controller's side of the cycle protocol.

use crate::messages::{flags, StateMsg, TorqueMsg};

/// What to do with a received state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The first state of a plant run this controller has not seen (a first or a
    /// restarted plant): start the law afresh from this state, then compute.
    NewRun {
        /// The run followed so far, if any.
        previous: Option<u64>,
    },
    /// The next state of the run: compute and answer it.
    Compute,
    /// The plant re-sent a state already answered: send this (the cached answer with
    /// the re-send's `t_pub_ns` echoed), do not compute again.
    Resend(TorqueMsg),
    /// The plant's last state: the run is over.
    Final,
}

/// One controller process's view of the protocol: the run it follows and its last
/// answer (for re-sent states).
#[derive(Debug, Clone)]
pub struct ControllerCycle {
    controller_id: u64,
    run_id: Option<u64>,
    last: Option<TorqueMsg>,
    resent: u64,
}

impl ControllerCycle {
    /// `controller_id` identifies this process run (its start time).
    pub fn new(controller_id: u64) -> Self {
        ControllerCycle {
            controller_id,
            run_id: None,
            last: None,
            resent: 0,
        }
    }

    pub fn controller_id(&self) -> u64 {
        self.controller_id
    }
    /// The plant run followed, if any.
    pub fn run_id(&self) -> Option<u64> {
        self.run_id
    }
    /// Answers sent again from the cache.
    pub fn resent(&self) -> u64 {
        self.resent
    }

    /// Classify a received state.
    pub fn on_state(&mut self, s: &StateMsg) -> Event {
        if s.flags & flags::FINAL != 0 {
            self.last = None;
            return Event::Final;
        }
        if self.run_id != Some(s.run_id) {
            let previous = self.run_id.replace(s.run_id);
            self.last = None;
            return Event::NewRun { previous };
        }
        match self.last {
            Some(prev) if prev.seq == s.seq && prev.run_id == s.run_id => {
                let mut again = prev;
                again.t_state_pub_ns = s.t_pub_ns;
                self.resent += 1;
                Event::Resend(again)
            }
            _ => Event::Compute,
        }
    }

    /// The answer about to be sent for the state just classified: echoes seq, run id,
    /// p_k and the receive time, with τ still to fill.
    pub fn answer_for(&self, s: &StateMsg, t_recv_ns: u64) -> TorqueMsg {
        let mut t = TorqueMsg::answering(s, self.controller_id);
        t.t_recv_ns = t_recv_ns;
        t
    }

    /// Remember the answer sent (re-sent states get it again).
    pub fn sent(&mut self, t: &TorqueMsg) {
        self.last = Some(*t);
    }

    /// The plant went away: forget the cache; a new plant is a new run.
    pub fn plant_gone(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(seq: u64, run_id: u64, t_pub_ns: u64) -> StateMsg {
        let mut s = StateMsg::with_joints(4);
        s.seq = seq;
        s.run_id = run_id;
        s.t_pub_ns = t_pub_ns;
        s
    }

    fn answer(c: &mut ControllerCycle, s: &StateMsg, tau0: f64) -> TorqueMsg {
        let mut t = c.answer_for(s, s.t_pub_ns + 1);
        t.set_tau(&[tau0; 4]);
        c.sent(&t);
        t
    }

    #[test]
    fn the_first_state_starts_a_run() {
        let mut c = ControllerCycle::new(9);
        assert_eq!(
            c.on_state(&state(0, 5, 10)),
            Event::NewRun { previous: None }
        );
        assert_eq!(c.run_id(), Some(5));
        let t = answer(&mut c, &state(0, 5, 10), 1.0);
        assert_eq!(
            (t.seq, t.run_id, t.t_state_pub_ns, t.t_recv_ns),
            (0, 5, 10, 11)
        );
        assert_eq!((t.controller_id, t.n_joints), (9, 4));
        assert_eq!(c.on_state(&state(1, 5, 20)), Event::Compute);
    }

    #[test]
    fn a_resent_state_gets_the_cached_answer_again() {
        let mut c = ControllerCycle::new(9);
        c.on_state(&state(0, 5, 10));
        let first = answer(&mut c, &state(0, 5, 10), 2.5);
        match c.on_state(&state(0, 5, 30)) {
            Event::Resend(again) => {
                assert_eq!(again.tau(), first.tau());
                assert_eq!(again.t_state_pub_ns, 30, "echoes the re-send's p_k");
                assert!(again.same_answer(&first));
            }
            e => panic!("expected a re-send, got {e:?}"),
        }
        assert_eq!(c.resent(), 1);
    }

    #[test]
    fn a_restarted_plant_is_a_new_run_and_clears_the_cache() {
        let mut c = ControllerCycle::new(9);
        c.on_state(&state(0, 5, 10));
        answer(&mut c, &state(0, 5, 10), 1.0);
        // New plant, same seq 0: must compute (not re-send the old run's answer).
        assert_eq!(
            c.on_state(&state(0, 6, 40)),
            Event::NewRun { previous: Some(5) }
        );
        assert_eq!(
            c.on_state(&state(0, 6, 50)),
            Event::Compute,
            "nothing cached yet"
        );
    }

    #[test]
    fn final_ends_the_run_and_a_stay_waits_for_the_next() {
        let mut c = ControllerCycle::new(9);
        c.on_state(&state(0, 5, 10));
        answer(&mut c, &state(0, 5, 10), 1.0);
        let mut fin = state(1, 5, 20);
        fin.flags = flags::FINAL | flags::LOCKSTEP;
        assert_eq!(c.on_state(&fin), Event::Final);
        assert_eq!(
            c.on_state(&state(0, 8, 60)),
            Event::NewRun { previous: Some(5) }
        );
    }

    #[test]
    fn after_the_plant_is_gone_nothing_is_resent() {
        let mut c = ControllerCycle::new(9);
        c.on_state(&state(0, 5, 10));
        answer(&mut c, &state(0, 5, 10), 1.0);
        c.plant_gone();
        assert_eq!(c.on_state(&state(0, 5, 70)), Event::Compute);
        assert_eq!(c.resent(), 0);
    }
}
