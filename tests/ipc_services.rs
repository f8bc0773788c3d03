//! navd's iceoryx2 services in one process (threads stand for processes: each has its own
//! node and ports): delivery and wake-up, history for late subscribers, overflow that never
//! blocks the publisher, settings that must agree, and the three waiting modes.

mod ipc_common;

use std::sync::mpsc;
use std::thread;
use std::time::Duration;

use ipc_common::{settings, solution, status};
use navd::formats::solution::same_bits;
use navd::ipc::abi::{NavSolution, NavStatus};
use navd::ipc::{
    IpcError, NavdNode, Overflow, SolutionClient, SolutionPublisher, SolutionSubscriber,
    StatusClient, StatusPublisher, WaitMode,
};

const LONG: Duration = Duration::from_secs(10);

#[test]
fn a_blocked_subscriber_wakes_for_a_sample_from_another_thread() {
    let s = settings("wake");
    for mode in [
        WaitMode::Block,
        WaitMode::BusyPoll,
        WaitMode::SpinThenBlock { spin_us: 200 },
    ] {
        let node = NavdNode::new(&s, "sub").unwrap();
        let sub = SolutionSubscriber::new(&node).unwrap();
        let (ready_tx, ready_rx) = mpsc::channel();
        let s2 = s.clone();
        let t = thread::spawn(move || {
            let node = NavdNode::new(&s2, "pub").unwrap();
            let publisher = SolutionPublisher::new(&node).unwrap();
            ready_tx.send(()).unwrap();
            thread::sleep(Duration::from_millis(30));
            publisher.publish(&solution(42)).unwrap();
            // Keep the publisher until the sample is taken.
            thread::sleep(Duration::from_millis(300));
        });
        ready_rx.recv().unwrap();
        let got = sub.receive(mode, LONG).unwrap().expect("a sample");
        assert!(same_bits(&got, &solution(42)), "{mode:?}");
        t.join().unwrap();
    }
}

#[test]
fn nothing_published_times_out() {
    let s = settings("timeout");
    let node = NavdNode::new(&s, "sub").unwrap();
    let sub = SolutionSubscriber::new(&node).unwrap();
    for mode in [
        WaitMode::Block,
        WaitMode::BusyPoll,
        WaitMode::SpinThenBlock { spin_us: 100 },
    ] {
        assert!(
            sub.receive(mode, Duration::from_millis(20))
                .unwrap()
                .is_none()
        );
    }
    assert!(sub.try_receive().unwrap().is_none());
}

#[test]
fn a_late_client_gets_the_latest_solution_and_status() {
    let s = settings("late");
    let node = NavdNode::new(&s, "navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let st = StatusPublisher::new(&node).unwrap();
    for k in 0..5 {
        sol.publish(&solution(k)).unwrap();
    }
    st.publish(&status(9)).unwrap();
    let mut sc = SolutionClient::new(&s).unwrap();
    let mut tc = StatusClient::new(&s).unwrap();
    assert!(
        sc.latest().unwrap().is_none(),
        "history comes with the publisher's update"
    );
    sol.update_connections().unwrap();
    st.update_connections().unwrap();
    // History 1: exactly the last one published before the client joined.
    let got = sc.next(LONG).unwrap().unwrap();
    assert!(same_bits(&got, &solution(4)));
    assert!(sc.latest().unwrap().is_some_and(|x| x.seq == 4));
    assert!(sc.next(Duration::from_millis(20)).unwrap().is_none());
    let got: NavStatus = tc.next(LONG).unwrap().unwrap();
    assert_eq!(got.seq, 9);
    assert_eq!(
        got.observability[3].to_bits(),
        status(9).observability[3].to_bits()
    );
    // Then in order, and latest() drains to the newest.
    for k in 5..8 {
        sol.publish(&solution(k)).unwrap();
    }
    assert_eq!(sc.next(LONG).unwrap().unwrap().seq, 5);
    assert_eq!(sc.latest().unwrap().unwrap().seq, 7);
    assert_eq!(
        sc.latest().unwrap().unwrap().seq,
        7,
        "kept when nothing new"
    );
}

/// What the stalled subscriber holds at the end, and how many subscribers each send reached.
fn overflow_case(overflow: Overflow) -> (Vec<u64>, Vec<usize>) {
    let name = match overflow {
        Overflow::DiscardOldest => "overflow-oldest",
        Overflow::DiscardNewest => "overflow-newest",
    };
    let mut s = settings(name);
    s.solution.subscriber_buffer = 4;
    s.solution.history = 0;
    s.solution.overflow = overflow;
    let node = NavdNode::new(&s, "navd").unwrap();
    let publisher = SolutionPublisher::new(&node).unwrap();
    let stalled = SolutionSubscriber::new(&node).unwrap();
    let reader = SolutionSubscriber::new(&node).unwrap();
    // The stalled subscriber never reads: 1000 sends must all go through (a blocking
    // publisher would hang here), and the reader gets each one.
    let mut reached = Vec::new();
    for k in 0..1000 {
        reached.push(publisher.publish(&solution(k)).unwrap());
        assert_eq!(reader.try_receive().unwrap().unwrap().seq, k);
    }
    let mut seen = Vec::new();
    while let Some(x) = stalled.try_receive().unwrap() {
        seen.push(x.seq);
    }
    (seen, reached)
}

#[test]
fn a_stalled_subscriber_never_blocks_the_publisher() {
    // Discard oldest: the stalled buffer holds the 4 newest samples; every send reached both.
    let (seen, reached) = overflow_case(Overflow::DiscardOldest);
    assert_eq!(seen, vec![996, 997, 998, 999]);
    assert!(reached.iter().all(|&n| n == 2));
    // Discard newest: it keeps the 4 first; later sends reach only the reader.
    let (seen, reached) = overflow_case(Overflow::DiscardNewest);
    assert_eq!(seen, vec![0, 1, 2, 3]);
    assert!(reached[..4].iter().all(|&n| n == 2));
    assert!(reached[4..].iter().all(|&n| n == 1));
}

#[test]
fn a_process_with_other_settings_cannot_open_the_service() {
    let s = settings("mismatch");
    let node = NavdNode::new(&s, "navd").unwrap();
    let _publisher = SolutionPublisher::new(&node).unwrap();

    let mut more = s.clone();
    more.solution.max_subscribers += 1;
    let other = NavdNode::new(&more, "client").unwrap();
    let e = SolutionSubscriber::new(&other).unwrap_err();
    assert!(matches!(e, IpcError::Open { .. }), "{e}");
    assert!(
        e.to_string()
            .contains(&s.service_name(navd::ipc::Topic::Solution)),
        "{e}"
    );

    let mut flip = s.clone();
    flip.solution.overflow = Overflow::DiscardNewest;
    let other = NavdNode::new(&flip, "client").unwrap();
    assert!(SolutionSubscriber::new(&other).is_err());

    // Smaller requirements than the service offers are fine (an opener asks for minimums).
    let mut fewer = s.clone();
    fewer.solution.max_subscribers -= 1;
    let other = NavdNode::new(&fewer, "client").unwrap();
    SolutionSubscriber::new(&other).unwrap();

    // Another payload type on the same name is refused.
    let (_, sn) = node.service_name(navd::ipc::Topic::Solution).unwrap();
    let wrong = node
        .node()
        .service_builder(&sn)
        .publish_subscribe::<[u64; 45]>()
        .open_or_create();
    assert!(
        wrong.is_err(),
        "a payload of the same size but another type"
    );
}

#[test]
fn publishers_stamp_the_send_time_in_the_sample() {
    let s = settings("stamp");
    let node = NavdNode::new(&s, "navd").unwrap();
    let publisher = SolutionPublisher::new(&node).unwrap();
    let sub = SolutionSubscriber::new(&node).unwrap();
    let before = navd::daemon::clock::monotonic_ns();
    publisher.publish_stamped(&solution(1)).unwrap();
    let after = navd::daemon::clock::monotonic_ns();
    let got: NavSolution = sub.try_receive().unwrap().unwrap();
    assert!((before..=after).contains(&got.t_publish_ns));
    let mut expect = solution(1);
    expect.t_publish_ns = got.t_publish_ns;
    assert!(same_bits(&got, &expect));
    // Not stamped: as given.
    publisher.publish(&solution(2)).unwrap();
    assert_eq!(
        sub.try_receive().unwrap().unwrap().t_publish_ns,
        solution(2).t_publish_ns
    );
    assert_eq!(publisher.subscriber_count(), 1);
    assert_eq!(sub.publisher_count(), 1);
}
