# Broadcast on /swarm/pbest by every learner after each evaluation round.
std_msgs/Header header
string robot
uint64 seq                   # sender's wall clock (ns), strictly increasing (swarm_pso_node/auth.py): replays and far-ahead seqs are dropped
uint8[64] auth               # sender's Ed25519 signature of the serialised message without these 64 bytes (all 0: unsigned)
uint32 robot_index
uint32 epoch                 # incarnation: increases when a learner restarts from its checkpoint
uint32 iteration
uint32 round                 # evaluation round within the iteration (OCBA allocation steps)
bool final                   # the sender's last message: learning done, these are its final bests
Candidate[] candidates
