//! The loop's own services (`state`, `torque`, `telemetry`) have the room the session
//! asks for: one more subscriber is refused with a line naming the service and what
//! gives more room, and a process asking for more room than the creator set is told
//! to start every process alike.

mod common;

use common::{remove_session_files, session_name};
use hilo_wire::error::WireError;
use hilo_wire::session::{self, Session, LOOP_SUBSCRIBERS};
use iceoryx2::prelude::PortFactory;

#[test]
fn the_state_service_takes_as_many_subscribers_as_it_has_room_for_and_says_so_past_that() {
    let name = session_name("room-full");
    let sess = Session::join(&name, "observer").unwrap();
    assert_eq!(
        sess.loop_subscribers, LOOP_SUBSCRIBERS,
        "no HILO_LOOP_SUBSCRIBERS here"
    );
    let svc = sess.state().unwrap();
    assert_eq!(svc.static_config().max_subscribers(), LOOP_SUBSCRIBERS);
    let n = session::service_name(&name, "state");
    let subs: Vec<_> = (0..LOOP_SUBSCRIBERS)
        .map(|_| session::subscriber(&svc, &n, 4).unwrap())
        .collect();
    let e = session::subscriber(&svc, &n, 4).unwrap_err();
    assert!(
        matches!(
            e,
            WireError::SubscribersFull {
                max: LOOP_SUBSCRIBERS,
                ..
            }
        ),
        "{e}"
    );
    let line = e.to_string();
    assert!(
        line.contains(&n) && line.contains("HILO_LOOP_SUBSCRIBERS=N"),
        "{line}"
    );
    // The monitor feed is sized on its own: the loop's room does not limit it.
    let feed = sess.monitor_feed().unwrap();
    assert!(feed.static_config().max_subscribers() > LOOP_SUBSCRIBERS);
    drop((subs, svc, feed, sess));
    remove_session_files(&name);
}

#[test]
fn asking_for_more_room_than_the_creator_set_is_refused_with_the_remedy() {
    let name = session_name("room-ask");
    let creator = Session::join(&name, "plant").unwrap();
    let _svc = creator.torque().unwrap();
    let mut asker = Session::join(&name, "controller").unwrap();
    // As a process started with HILO_LOOP_SUBSCRIBERS=24 would ask.
    asker.loop_subscribers = 24;
    let e = asker.torque().unwrap_err();
    assert!(
        matches!(e, WireError::SubscriberRoom { asked: 24, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("HILO_LOOP_SUBSCRIBERS"), "{e}");
    // Asking for less than the creator set is fine (and gets the creator's room).
    asker.loop_subscribers = 2;
    let svc = asker.torque().unwrap();
    assert_eq!(svc.static_config().max_subscribers(), LOOP_SUBSCRIBERS);
    drop((svc, _svc, asker, creator));
    remove_session_files(&name);
}
