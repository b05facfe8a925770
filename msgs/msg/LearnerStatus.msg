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
string[] flood_senders       # claimed senders of more than 10 /swarm/pbest messages in one control step
