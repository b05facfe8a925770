"""QoS profiles of the topic contract (DESIGN section 4), in one place."""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

# Sensors and commands: reliable, small depth; lockstep means at most a step or two in flight.
SENSOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
COMMAND_QOS = SENSOR_QOS

# Personal bests: a robot that joins late gets every neighbour's latest message.
# Depth 1 per writer: each learner is its own writer, so every sender's last message is kept.
PBEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The reader needs a deep history: the topic has no key, so KEEP_LAST counts samples of
# all writers together and depth 1 would drop one of two robots' messages that arrive
# between two takes (a barrier would then time out). 4096: under a flood of 35k msg/s a
# robot's message stays ~0.1 s in the history before newer ones push it out, longer
# than a learner on a loaded 2-core machine is kept from running (with 256, ~7 ms, the
# swarm's messages were lost and robots went stale); learners re-send while waiting too.
PBEST_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4096,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Status topics: latest value for late joiners (tools, tests).
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)

# /clock as rclpy's time source expects it.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)

TRACKING_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
