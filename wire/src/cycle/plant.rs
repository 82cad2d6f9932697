//! The plant's side of the cycle protocol.

use crate::messages::TorqueMsg;

/// What a received torque is to the current cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The answer to this cycle: integrate it (after validation).
    Accept,
    /// The same answer again from the same controller (it answered a re-sent state
    /// from its cache): benign, not a second answer.
    Repeat,
    /// A further answer to the handshake state, re-sent while a controller attached:
    /// expected, not counted.
    HandshakeExtra,
    /// An answer to an earlier cycle of this run (it came too late).
    Stale,
    /// A torque of another plant run (a controller still answering our predecessor).
    Foreign,
    /// A second, different answer to this cycle, or one to a cycle not yet published.
    Duplicate,
    /// A torque from another controller than the one the run is bound to (the one it
    /// shook hands with): refused whatever it answers, until that controller falls
    /// silent and another may take over.
    Unbound,
}

/// Changes in whether a controller answers (iceoryx2 does not report peer death;
/// silence does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    /// No answer for `silent_ns`: the controller is gone or stuck.
    Silent,
    /// A controller answers again after a silence.
    Back,
}

/// The protocol's timing constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantTiming {
    /// While waiting for a first (or a restarted) controller, re-send cycle 0 this often.
    pub resend_handshake_ns: u64,
    /// In lockstep, after the handshake: re-send only after this long without an answer.
    pub resend_lockstep_ns: u64,
    /// No answer for this long means the controller is gone.
    pub silent_ns: u64,
    /// No answer from the bound controller for this long releases the run to another
    /// (a restarted controller takes over after this, not after `silent_ns`).
    pub release_ns: u64,
}

impl Default for PlantTiming {
    fn default() -> Self {
        PlantTiming {
            resend_handshake_ns: 20_000_000,
            resend_lockstep_ns: 200_000_000,
            silent_ns: 1_000_000_000,
            release_ns: 50_000_000,
        }
    }
}

/// One plant run's cycle protocol: which cycle is open, whether it is answered, and
/// the last answer taken (to recognise benign repeats).
#[derive(Debug, Clone)]
pub struct PlantCycle {
    run_id: u64,
    lockstep: bool,
    timing: PlantTiming,
    seq: u64,
    answered: bool,
    accepted: Option<TorqueMsg>,
    silent: bool,
    last_answer_ns: u64,
    /// The controller whose answer was accepted last: only its torques count while it
    /// answers. Released when it falls silent, so a restarted controller can take over.
    bound: Option<u64>,
}

impl PlantCycle {
    /// A new run `run_id` (its start time), cycle 0 open; `now` starts the silence clock.
    pub fn new(run_id: u64, lockstep: bool, timing: PlantTiming, now: u64) -> Self {
        PlantCycle {
            run_id,
            lockstep,
            timing,
            seq: 0,
            answered: false,
            accepted: None,
            silent: false,
            last_answer_ns: now,
            bound: None,
        }
    }

    pub fn run_id(&self) -> u64 {
        self.run_id
    }
    /// The open cycle.
    pub fn seq(&self) -> u64 {
        self.seq
    }
    /// Cycle 0 is the handshake: no deadline, re-sent until answered.
    pub fn is_handshake(&self) -> bool {
        self.seq == 0
    }
    pub fn answered(&self) -> bool {
        self.answered
    }
    /// The answer taken this cycle, if any.
    pub fn answer(&self) -> Option<&TorqueMsg> {
        self.accepted.as_ref().filter(|_| self.answered)
    }

    /// When the open cycle's answer is due (`u64::MAX`: wait for it, re-sending).
    pub fn due(&self, t_tick_ns: u64, deadline_ns: u64) -> u64 {
        if self.lockstep || self.is_handshake() {
            u64::MAX
        } else {
            t_tick_ns.saturating_add(deadline_ns)
        }
    }

    /// Re-publish the open cycle's state now? Only while waiting without a deadline,
    /// after the handshake's short or lockstep's long silence since the last send.
    pub fn should_resend(&self, due: u64, now: u64, last_send_ns: u64) -> bool {
        let after = if self.is_handshake() {
            self.timing.resend_handshake_ns
        } else {
            self.timing.resend_lockstep_ns
        };
        !self.answered && due == u64::MAX && now.saturating_sub(last_send_ns) > after
    }

    /// The controller the run takes torques from (none before the handshake or after
    /// its silence).
    pub fn bound_controller(&self) -> Option<u64> {
        self.bound
    }

    /// Classify a torque received at `now`; an `Accept` answers the open cycle and binds
    /// the run to its controller. Another controller is refused while the bound one has
    /// answered within `release_ns`.
    pub fn classify(&mut self, t: &TorqueMsg, now: u64) -> Verdict {
        if t.run_id != self.run_id {
            return Verdict::Foreign;
        }
        if self.bound.is_some_and(|b| b != t.controller_id) {
            if now.saturating_sub(self.last_answer_ns) <= self.timing.release_ns {
                return Verdict::Unbound;
            }
            self.bound = None;
        }
        if self.accepted.is_some_and(|a| a.same_answer(t)) {
            return Verdict::Repeat;
        }
        if t.seq < self.seq {
            return if t.seq == 0 {
                Verdict::HandshakeExtra
            } else {
                Verdict::Stale
            };
        }
        if t.seq > self.seq || self.answered {
            return Verdict::Duplicate;
        }
        self.answered = true;
        self.accepted = Some(*t);
        self.bound = Some(t.controller_id);
        Verdict::Accept
    }

    /// Close the open cycle at `now` (answered or handed to the fallback) and open the
    /// next; reports a change in the controller's liveness.
    pub fn finish(&mut self, now: u64) -> Option<Liveness> {
        let change = if self.answered {
            self.last_answer_ns = now;
            std::mem::replace(&mut self.silent, false).then_some(Liveness::Back)
        } else if !self.silent && now.saturating_sub(self.last_answer_ns) > self.timing.silent_ns {
            self.silent = true;
            self.bound = None;
            Some(Liveness::Silent)
        } else {
            None
        };
        self.seq += 1;
        self.answered = false;
        change
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RUN: u64 = 77;

    fn torque(seq: u64, run_id: u64, controller_id: u64, tau0: f64) -> TorqueMsg {
        let mut t = TorqueMsg::zeroed();
        t.seq = seq;
        t.run_id = run_id;
        t.controller_id = controller_id;
        t.set_tau(&[tau0, 0.0, 0.0, 0.0]);
        t
    }

    fn lockstep() -> PlantCycle {
        PlantCycle::new(RUN, true, PlantTiming::default(), 0)
    }

    #[test]
    fn handshake_waits_and_resends_until_answered() {
        let c = PlantCycle::new(RUN, false, PlantTiming::default(), 0);
        assert!(c.is_handshake());
        let due = c.due(1_000, 500);
        assert_eq!(due, u64::MAX, "cycle 0 has no deadline even when paced");
        assert!(!c.should_resend(due, 20_000_000, 0), "not before 20 ms");
        assert!(c.should_resend(due, 20_000_001, 0));
    }

    #[test]
    fn paced_cycles_have_a_deadline_and_no_resend() {
        let mut c = PlantCycle::new(RUN, false, PlantTiming::default(), 0);
        assert_eq!(c.classify(&torque(0, RUN, 1, 1.0), 0), Verdict::Accept);
        c.finish(10);
        let due = c.due(1_000, 500);
        assert_eq!(due, 1_500);
        assert!(!c.should_resend(due, u64::MAX / 2, 0));
    }

    #[test]
    fn lockstep_resends_only_after_a_long_silence() {
        let mut c = lockstep();
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        c.finish(0);
        let due = c.due(0, 500);
        assert_eq!(due, u64::MAX);
        assert!(!c.should_resend(due, 150_000_000, 0), "busy, not gone");
        assert!(c.should_resend(due, 200_000_001, 0));
    }

    #[test]
    fn the_first_matching_torque_is_accepted_once() {
        let mut c = lockstep();
        assert!(c.answer().is_none());
        assert_eq!(c.classify(&torque(0, RUN, 1, 1.0), 0), Verdict::Accept);
        assert!(c.answered());
        assert_eq!(c.answer().map(|t| t.tau[0]), Some(1.0));
        assert!(!c.should_resend(u64::MAX, u64::MAX / 2, 0), "answered");
        // A different second answer to the same cycle.
        assert_eq!(c.classify(&torque(0, RUN, 1, 2.0), 0), Verdict::Duplicate);
        // Another controller answering the same cycle.
        assert_eq!(c.classify(&torque(0, RUN, 2, 1.0), 0), Verdict::Unbound);
    }

    #[test]
    fn an_identical_reanswer_is_a_benign_repeat() {
        let mut c = lockstep();
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        assert_eq!(c.classify(&torque(0, RUN, 1, 1.0), 0), Verdict::Repeat);
        c.finish(0);
        // Still recognised in the next cycle (the re-answer arrives late).
        assert_eq!(c.classify(&torque(0, RUN, 1, 1.0), 0), Verdict::Repeat);
        assert!(!c.answered(), "a repeat answers nothing");
    }

    #[test]
    fn late_handshake_answers_are_expected_later_ones_stale() {
        let mut c = lockstep();
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        c.finish(0);
        assert_eq!(
            c.classify(&torque(0, RUN, 1, 5.0), 0),
            Verdict::HandshakeExtra
        );
        c.classify(&torque(1, RUN, 1, 1.0), 0);
        c.finish(0);
        c.classify(&torque(2, RUN, 1, 1.0), 0);
        c.finish(0);
        assert_eq!(c.classify(&torque(1, RUN, 1, 9.0), 0), Verdict::Stale);
    }

    #[test]
    fn torques_of_another_run_are_foreign() {
        let mut c = lockstep();
        assert_eq!(c.classify(&torque(0, RUN + 1, 1, 1.0), 0), Verdict::Foreign);
        assert!(!c.answered());
    }

    #[test]
    fn an_answer_ahead_of_the_open_cycle_is_a_duplicate() {
        let mut c = lockstep();
        assert_eq!(c.classify(&torque(3, RUN, 1, 1.0), 0), Verdict::Duplicate);
        assert!(!c.answered());
    }

    #[test]
    fn a_missed_deadline_hands_over_and_the_next_cycle_opens() {
        let mut c = PlantCycle::new(RUN, false, PlantTiming::default(), 0);
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        assert_eq!(c.finish(0), None);
        assert_eq!(c.seq(), 1);
        // Deadline passed, nothing answered cycle 1: the caller hands it to the fallback.
        assert!(c.answer().is_none());
        assert_eq!(c.finish(10), None);
        assert_eq!(c.seq(), 2);
        // The late answer to cycle 1 is stale now.
        assert_eq!(c.classify(&torque(1, RUN, 1, 1.0), 0), Verdict::Stale);
    }

    #[test]
    fn silence_and_return_are_reported_once() {
        let t = PlantTiming::default();
        let mut c = PlantCycle::new(RUN, false, t, 0);
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        c.finish(100);
        assert_eq!(c.finish(100 + t.silent_ns), None, "not yet");
        assert_eq!(c.finish(101 + t.silent_ns), Some(Liveness::Silent));
        assert_eq!(c.finish(200 + t.silent_ns), None, "said once");
        // A restarted controller answers the open cycle.
        assert_eq!(
            c.classify(&torque(c.seq(), RUN, 2, 3.0), 0),
            Verdict::Accept
        );
        assert_eq!(c.finish(300 + t.silent_ns), Some(Liveness::Back));
        assert_eq!(
            c.classify(&torque(c.seq(), RUN, 2, 3.0), 0),
            Verdict::Accept
        );
        assert_eq!(c.finish(301 + t.silent_ns), None);
    }

    #[test]
    fn only_the_controller_that_shook_hands_is_taken_until_it_falls_silent() {
        let t = PlantTiming::default();
        let mut c = PlantCycle::new(RUN, false, t, 0);
        assert_eq!(c.bound_controller(), None);
        assert_eq!(c.classify(&torque(0, RUN, 1, 1.0), 0), Verdict::Accept);
        assert_eq!(c.bound_controller(), Some(1));
        c.finish(10);
        // Another controller answers first: refused, and the open cycle stays open for
        // the bound one.
        assert_eq!(c.classify(&torque(1, RUN, 2, 9.0), 0), Verdict::Unbound);
        assert!(!c.answered());
        assert_eq!(c.classify(&torque(1, RUN, 1, 1.0), 0), Verdict::Accept);
        c.finish(20);
        // The bound controller falls silent: the run is released, and the other one
        // (a restart) takes over and is bound in its turn.
        assert_eq!(c.classify(&torque(2, RUN, 2, 9.0), 0), Verdict::Unbound);
        assert_eq!(c.finish(21 + t.silent_ns), Some(Liveness::Silent));
        assert_eq!(c.bound_controller(), None);
        assert_eq!(
            c.classify(&torque(c.seq(), RUN, 2, 3.0), 0),
            Verdict::Accept
        );
        assert_eq!(c.bound_controller(), Some(2));
        c.finish(22 + t.silent_ns);
        assert_eq!(
            c.classify(&torque(c.seq(), RUN, 1, 3.0), 0),
            Verdict::Unbound
        );
    }

    #[test]
    fn a_bound_controller_unheard_for_the_release_time_lets_another_take_over() {
        let t = PlantTiming::default();
        let mut c = lockstep();
        c.classify(&torque(0, RUN, 1, 1.0), 0);
        c.finish(1_000);
        // Lockstep: no deadline closes the cycle, so the release is judged on receipt.
        assert_eq!(
            c.classify(&torque(1, RUN, 2, 2.0), 1_000 + t.release_ns),
            Verdict::Unbound
        );
        assert_eq!(
            c.classify(&torque(1, RUN, 2, 2.0), 1_001 + t.release_ns),
            Verdict::Accept
        );
        assert_eq!(c.bound_controller(), Some(2));
    }
}
