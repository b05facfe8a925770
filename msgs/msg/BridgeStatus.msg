# Published by a bridge on /bridge/status.
std_msgs/Header header
string mode                  # lockstep or free_run
bool paused
uint64 step
float64 sim_time
float64 real_time_factor     # simulated seconds per wall second since start
string[] live_robots         # robots waited for in lockstep
string[] stale_robots        # robots no longer waited for until they answer again
uint64 timeouts
uint64 invalid_commands      # cmd_vel messages rejected: malformed, non-finite or out of range
uint64 unauthenticated_commands  # cmd_vel messages whose frame_id tag does not verify under the robot's key
uint64 status_rejected       # learner statuses dropped: unsigned, wrongly signed, replayed or far ahead (auth)
uint64 departed              # robots no longer waited for because their learner left
uint64 control_refused       # /bridge/pause and /bridge/reset calls refused: not the operator's tag, replayed or stale
uint64 replayed_commands     # authentic (this session) but for another step than the one waited for: replayed or late
# Last, so that the signature is the message's last 64 bytes (ros/cdr.py sign_status):
uint64 seq                   # bridge's wall clock (ns), strictly increasing: replays and far-ahead seqs are dropped
uint8[64] auth               # bridge's Ed25519 signature (label b'bridge_status') of the serialised message without these 64 bytes (all 0: unsigned)
