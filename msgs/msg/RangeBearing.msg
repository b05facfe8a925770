# Range-and-bearing readings of the other robots in sensing range (aggregation task).
std_msgs/Header header
string robot
string[] names
float64[] ranges             # metres
float64[] bearings           # radians, robot frame
uint8[16] session            # the bridge's session
uint8[32] auth               # links.rab_auth: HMAC under the robot's link key (zero without auth)
