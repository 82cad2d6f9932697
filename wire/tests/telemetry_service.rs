//! The `telemetry` service over real iceoryx2 (one process, one session): samples sent
//! with `send_telemetry` come back whole through `next_telemetry`, and a sample whose
//! header does not match its slice (as a foreign or broken publisher could send) is
//! skipped and counted, not read and not a stop.

mod common;

use common::{remove_session_files, session_name};

use hilo_wire::messages::{MsgError, TelemetryMsg};
use hilo_wire::session::{self, Refused, Session};
use hilo_wire::telemetry::{values_len, MAX_TELEMETRY_VALUES};

fn sample(seq: u64, n: usize, n_theta: usize) -> TelemetryMsg {
    let mut t = TelemetryMsg::zeroed();
    t.seq = seq;
    let q_des: Vec<f64> = (0..n).map(|i| seq as f64 + 0.1 * i as f64).collect();
    let err: Vec<f64> = (0..n).map(|i| -(i as f64)).collect();
    t.set_joints(&q_des, &err);
    t.set_theta_hat(&(0..n_theta).map(|i| 100.0 + i as f64).collect::<Vec<_>>());
    t.set_params(&[7.0, 8.0]);
    t
}

#[test]
fn a_malformed_sample_is_skipped_and_counted_and_the_next_one_read() {
    let name = session_name("tel");
    {
        let sess = Session::join(&name, "test").unwrap();
        let svc = sess.telemetry().unwrap();
        let svc_name = session::service_name(&name, "telemetry");
        let publ = session::telemetry_publisher(&svc, &svc_name, MAX_TELEMETRY_VALUES).unwrap();
        let sub = session::subscriber(&svc, &svc_name, 16).unwrap();

        let good = sample(1, 7, 70);
        session::send_telemetry(&publ, &good).unwrap();
        // A header that says 4 joints over a slice of 3 values.
        let bad = publ.loan_slice_uninit(3).unwrap();
        let mut bad = bad.write_from_fn(|i| i as f64);
        *bad.user_header_mut() = sample(2, 4, 0).head();
        bad.send().unwrap();
        let last = sample(3, 4, 0);
        session::send_telemetry(&publ, &last).unwrap();

        let mut out = TelemetryMsg::zeroed();
        let mut refused = Refused::default();
        assert!(session::next_telemetry(&sub, &mut out, &mut refused).unwrap());
        assert_eq!((out.seq, out.n(), out.theta_hat().len()), (1, 7, 70));
        assert_eq!(out.q_des(), good.q_des());
        assert_eq!(out.joint_err(), good.joint_err());
        assert_eq!(out.theta_hat(), good.theta_hat());
        assert_eq!(out.params(), &[7.0, 8.0]);
        assert_eq!(refused, Refused::default());

        assert!(session::next_telemetry(&sub, &mut out, &mut refused).unwrap());
        assert_eq!((out.seq, out.n(), out.theta_hat().len()), (3, 4, 0));
        assert_eq!(out.q_des(), last.q_des());
        let expected = values_len(4, 0, 2);
        assert_eq!(
            refused,
            Refused {
                count: 1,
                first: Some(MsgError::TelemetryLength { expected, got: 3 }),
            }
        );
        assert!(!session::next_telemetry(&sub, &mut out, &mut refused).unwrap());
    }
    remove_session_files(&name);
}

#[test]
fn a_publisher_refuses_a_sample_larger_than_it_was_opened_for() {
    let name = session_name("tel-max");
    {
        let sess = Session::join(&name, "test").unwrap();
        let svc = sess.telemetry().unwrap();
        let svc_name = session::service_name(&name, "telemetry");
        let small = values_len(4, 0, 2);
        let publ = session::telemetry_publisher(&svc, &svc_name, small).unwrap();
        let sub = session::subscriber(&svc, &svc_name, 16).unwrap();
        session::send_telemetry(&publ, &sample(1, 4, 0)).unwrap();
        assert!(session::send_telemetry(&publ, &sample(2, 4, 10)).is_err());
        let mut out = TelemetryMsg::zeroed();
        let mut refused = Refused::default();
        assert!(session::next_telemetry(&sub, &mut out, &mut refused).unwrap());
        assert_eq!(out.seq, 1);
        assert!(!session::next_telemetry(&sub, &mut out, &mut refused).unwrap());
    }
    remove_session_files(&name);
}
