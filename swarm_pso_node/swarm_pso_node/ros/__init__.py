"""ROS glue shared by every node: hand-written CDR codecs, QoS profiles, the learner's
wait loop, node start-up and exit, message <-> library conversion and parameter
descriptors. Sits between the ROS-free library (``swarm_pso_node.learning``, ``auth``)
and the nodes (docs/architecture.md section 3)."""
