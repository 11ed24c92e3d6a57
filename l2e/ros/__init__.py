"""ROS 2 over Zenoh, as rmw_zenoh speaks it: key expressions, graph tokens, attachments and CDR.

A node of this package is a peer that a ROS 2 system running `RMW_IMPLEMENTATION=rmw_zenoh_cpp`
sees as one of its own (`ros2 node list`, `ros2 topic echo`), without ROS installed here: the
messages are CDR from `rosbags` (its typestores carry the standard message types and their
REP-2016 type hashes), and the rest follows rmw_zenoh's design document (docs/robot.md).
"""
