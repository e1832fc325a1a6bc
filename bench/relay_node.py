#!/usr/bin/env python3
"""A plain rospy relay: velDes -> velDesFil, TwistStamped, nothing else.
The baseline that path_filter_node's latency is compared with."""
import rospy
from geometry_msgs.msg import TwistStamped

rospy.init_node("relay")
pub = rospy.Publisher("velDesFil", TwistStamped, queue_size=10)
rospy.Subscriber("velDes", TwistStamped, pub.publish, queue_size=10,
                 tcp_nodelay=rospy.get_param("~tcp_nodelay", False))
rospy.spin()
