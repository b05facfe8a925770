"""The topic contract (docs/architecture.md section 4) in one place: the topic and
service names and their QoS profiles."""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

# Topic names. The swarm's topics are absolute; a robot's own are relative to its
# namespace (/robot_<k>/proximity: ``robot_topic``).
CLOCK = '/clock'
TRACKING = '/tracking/poses'
BRIDGE_STATUS = '/bridge/status'
PBEST = '/swarm/pbest'
PROXIMITY = 'proximity'
RANGE_BEARING = 'range_bearing'
CMD_VEL = 'cmd_vel'
STATUS = 'status'
HW_STATUS = 'hw_status'
# What viewers draw (RViz2, Foxglove): the robots as markers in the arena frame.
MARKERS = '/swarm/markers'
# ... and as TF frames: arena -> robot_<k>/base_link (tf2_msgs/TFMessage, the standard name).
TF = '/tf'
# The sim bridge's services.
BRIDGE_PAUSE = '/bridge/pause'
BRIDGE_RESET = '/bridge/reset'


def robot_topic(robot: str, name: str) -> str:
    """The absolute name of robot ``robot``'s topic ``name`` (e.g. /robot_0/cmd_vel)."""
    return f'/{robot}/{name}'


# Sensors and commands: reliable, small depth; lockstep means at most a step or two in flight.
SENSOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
COMMAND_QOS = SENSOR_QOS
# The readers of a flooded topic (the bridge's cmd_vel, the learner's proximity): a deep
# reader history, so that a burst of forged messages arriving while the reader is busy
# (stepping, or descheduled on a loaded host) does not push the one authentic message
# out before it is taken and checked. The writers keep SENSOR_QOS.
FLOODED_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=256,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)

# Personal bests: a robot that joins late gets every neighbour's latest messages.
# Each learner is its own writer. Depth 4, not 1: a reliable KEEP_LAST writer drops an
# unacknowledged sample when the next one is written, and at the end of learning a robot
# sends its last share, its final announcement and its re-test results in quick
# succession, and a slow reader could then miss the announcement (not observed yet).
PBEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A reader that wants every message (tools, the bag recorder, a learner catching up)
# needs a deep history: the topic has no key, so KEEP_LAST counts samples of all writers
# together and depth 1 would drop one of two robots' messages that arrive between two
# takes. 4096: under a flood of 35k msg/s a robot's message stays ~0.1 s in the history
# before newer ones push it out, longer than a learner on a loaded 2-core machine is kept
# from running (with 256, ~7 ms, the swarm's messages were lost and robots went stale).
PBEST_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4096,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A learner's own reader: best effort, so a flood's samples cost no acknowledgements or
# repairs (a 35k msg/s flood slowed a smoke run 2.3-2.7x with a reliable reader, 1.5-1.7x
# with this one; docs/architecture.md section 9.2). It gets none of the
# writers' history and what it loses is not repaired: a learner that is behind opens a
# PBEST_SUB_QOS reader as well until it has caught up (learner_node.py, catch-up reader).
PBEST_HOT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4096,
                           reliability=ReliabilityPolicy.BEST_EFFORT,
                           durability=DurabilityPolicy.VOLATILE)

# Status topics: latest value for late joiners (tools, tests).
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A learner's /bridge/status reader (liveness: only the bridge's signed status counts):
# a deeper queue, so that forged statuses arriving between two takes do not push the
# bridge's one out as easily as with depth 1.
BRIDGE_STATUS_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=64,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Markers: a viewer wants the latest picture; RViz2's default reader is reliable, volatile.
MARKERS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

# /tf as tf2_ros's broadcaster and listener use it (reliable, volatile, depth 100).
TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

# /clock as rclpy's time source expects it.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)

TRACKING_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)

# The topic contract (docs/architecture.md section 4): name ('{robot}' for each robot's
# namespace) -> (type, the QoS a reader that wants every message uses). Tools that must
# not wait for graph discovery (the bag recorder of `run_swarm.sh --record`) subscribe
# from this table.
CONTRACT = {
    CLOCK: ('rosgraph_msgs/msg/Clock', CLOCK_QOS),
    TRACKING: ('swarm_msgs/msg/TrackedPoses', TRACKING_QOS),
    BRIDGE_STATUS: ('swarm_msgs/msg/BridgeStatus', STATUS_QOS),
    MARKERS: ('visualization_msgs/msg/MarkerArray', MARKERS_QOS),
    TF: ('tf2_msgs/msg/TFMessage', TF_QOS),
    PBEST: ('swarm_msgs/msg/PersonalBests', PBEST_SUB_QOS),
    robot_topic('{robot}', PROXIMITY): ('swarm_msgs/msg/Proximity', SENSOR_QOS),
    robot_topic('{robot}', RANGE_BEARING): ('swarm_msgs/msg/RangeBearing', SENSOR_QOS),
    robot_topic('{robot}', CMD_VEL): ('geometry_msgs/msg/TwistStamped', COMMAND_QOS),
    robot_topic('{robot}', STATUS): ('swarm_msgs/msg/LearnerStatus', STATUS_QOS),
    robot_topic('{robot}', HW_STATUS): ('std_msgs/msg/String', STATUS_QOS),
}


def contract_topics(robots: int) -> dict[str, tuple[str, QoSProfile]]:
    """Every topic of the contract for robots robot_0 ... robot_{robots-1}."""
    out: dict[str, tuple[str, QoSProfile]] = {}
    for pattern, spec in CONTRACT.items():
        if '{robot}' in pattern:
            for k in range(robots):
                out[pattern.format(robot=f'robot_{k}')] = spec
        else:
            out[pattern] = spec
    return out
