# IR proximity activations of one robot, published by a bridge (sim or hardware).
# header.stamp is the time of the reading; a learner echoes it in its cmd_vel (lockstep).
std_msgs/Header header
string robot                 # e.g. "robot_0"
uint64 step                  # control step counter of the bridge (monotonic within an incarnation)
float64[] values             # measured activations in [0, 1], one per sensor in the profile's order
float64[] true_values        # unbiased activations (simulation only; empty on hardware: use values)
uint8[16] session            # the bridge's session (keyring.new_session, drawn at every start)
uint8[32] auth               # links.reading_auth: HMAC under robot's link key (zero without auth)
