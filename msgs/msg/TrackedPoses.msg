# Poses of all tracked robots at one instant (like an overhead camera).
std_msgs/Header header
RobotPose2D[] poses
uint8[16] session            # the session of the pose source (bridge or tracker)
uint8[] tags                 # links.poses_tags: 16 bytes per robot, index order (empty without auth)
