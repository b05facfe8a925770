"""The sim bridge trusts a learner's `done` only from a status signed by that learner
(sim_bridge/bridge_node.py, swarm_pso_node/ros/cdr.py verified_status): forged ones are
dropped and counted in status_rejected (/bridge/status and the summary line)."""
from __future__ import annotations

import signal

from rclpy.serialization import serialize_message
from swarm_msgs.msg import LearnerStatus

from swarm_pso_node import auth, keyring
from swarm_pso_node.ros.cdr import sign_status
from swarm_pso_node.ros.qos import STATUS_QOS
from test_bridge import Observer, context, domain, observer, start, summary_of  # noqa: F401


def test_only_a_signed_done_parks_a_robot(start, observer: Observer, tmp_path) -> None:
    rings = keyring.generate(2)
    paths = keyring.write_all(tmp_path, rings)
    bridge, responder = start
    for k in range(2):
        responder(k, f"keys_file:={paths[f'robot_{k}']}")
    proc = bridge('robots:=2', 'bridge.startup_timeout:=30.0', 'auth:=true',
                  f"keys_file:={paths['bridge']}")
    proc.wait_for_output(r'start: 2/2 robot\(s\) live', timeout=90)
    pub = observer.node.create_publisher(LearnerStatus, '/robot_0/status', STATUS_QOS)
    assert observer.spin_until(lambda: pub.get_subscription_count() > 0, 30)
    done = bytes(serialize_message(LearnerStatus(robot='robot_0', phase='done')))
    far = auth.Signer(rings['robot_0'].signing_key(), auth.STATUS)
    far.last_seq = 2**63 - 100
    insider = auth.Signer(rings['robot_1'].signing_key(), auth.STATUS)    # robot_1's file
    forged = (done,                                  # unsigned
              sign_status(done, insider),            # robot_1 signing for robot_0
              sign_status(done, far))                # robot_0's key, seq near 2**63

    def rejected() -> int:
        s = observer.latest_status()
        return s.status_rejected if s is not None else -1
    assert observer.spin_until(lambda: rejected() == 0, 30)
    for data in forged:                  # one at a time: the status QoS keeps the last only
        before = rejected()
        pub.publish(data)
        assert observer.spin_until(lambda: rejected() == before + 1, 30), observer.latest_status()
    assert 'robot_0 finished' not in proc.output()
    s = observer.latest_status()
    assert list(s.live_robots) == ['robot_0', 'robot_1']
    # The real learner's done (signed, its clock): robot_0 is parked.
    pub.publish(sign_status(done, auth.Signer(rings['robot_0'].signing_key(), auth.STATUS)))
    proc.wait_for_output(r'robot_0 finished', timeout=30)
    proc.send_signal(signal.SIGINT)
    assert proc.proc.wait(timeout=30) == 0, proc.output()
    summary = summary_of(proc)
    assert summary['status_rejected'] == 3 and summary['finished'] == ['robot_0'], summary
