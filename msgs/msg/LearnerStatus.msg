# Published by each learner on /robot_<k>/status at every phase change.
std_msgs/Header header
string robot
uint32 epoch
string algorithm
string phase                 # evaluating, waiting, final_wait, final_test, deploy, done
uint32 iteration
uint32 round
uint64 evaluations
float64 best_fitness         # best personal-best estimate known to the robot (NaN before any)
string[] neighbours
uint64 messages_rejected     # every rejected input: the counts below + invalid /swarm/pbest
uint64 readings_rejected     # malformed proximity readings
uint64 poses_rejected        # tracked poses with an unknown name or non-finite coordinates
uint64 own_name_rejected     # /swarm/pbest messages under this robot's name it did not send
uint64 pbest_superseded      # /swarm/pbest messages replaced by a newer one of their sender before use
uint64 pbest_unauthenticated # /swarm/pbest messages without a tag (or from a sender without a key)
uint64 pbest_bad_tag         # /swarm/pbest messages whose tag does not verify (tampered, wrong key)
uint64 pbest_replayed        # /swarm/pbest messages whose seq is not above the sender's last one
uint64 pbest_ahead           # /swarm/pbest messages whose seq is more than max_clock_skew_s ahead of this clock
uint64 bridge_status_rejected  # /bridge/status messages not signed by the bridge, replayed or far ahead (not taken as liveness)
string[] flood_senders       # claimed senders of more than 10 /swarm/pbest messages in one control step
# Last, so that the signature is the message's last 64 bytes (ros/cdr.py sign_status):
uint64 seq                   # learner's wall clock (ns), strictly increasing: replays and far-ahead seqs are dropped
uint8[64] auth               # learner's Ed25519 signature of the serialised message without these 64 bytes (all 0: unsigned)
