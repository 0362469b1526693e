"""Stand-in for ``geometry_msgs.msg``: the geometry messages with their real fields."""

import std_msgs.msg  # noqa: F401  (registers std_msgs/Header for the stamped messages)
from genpy import make_message

_XYZ = [("x", "float64"), ("y", "float64"), ("z", "float64")]
_H = ("header", "std_msgs/Header")

Vector3 = make_message("geometry_msgs", "Vector3", _XYZ)
Point = make_message("geometry_msgs", "Point", _XYZ)
Point32 = make_message("geometry_msgs", "Point32", [(n, "float32") for n in "xyz"])
Quaternion = make_message("geometry_msgs", "Quaternion", [*_XYZ, ("w", "float64")])
Pose2D = make_message("geometry_msgs", "Pose2D",
                      [("x", "float64"), ("y", "float64"), ("theta", "float64")])
Pose = make_message("geometry_msgs", "Pose", [("position", "geometry_msgs/Point"),
                                              ("orientation", "geometry_msgs/Quaternion")])
Twist = make_message("geometry_msgs", "Twist", [("linear", "geometry_msgs/Vector3"),
                                                ("angular", "geometry_msgs/Vector3")])
Accel = make_message("geometry_msgs", "Accel", [("linear", "geometry_msgs/Vector3"),
                                                ("angular", "geometry_msgs/Vector3")])
Wrench = make_message("geometry_msgs", "Wrench", [("force", "geometry_msgs/Vector3"),
                                                  ("torque", "geometry_msgs/Vector3")])
Transform = make_message("geometry_msgs", "Transform",
                         [("translation", "geometry_msgs/Vector3"),
                          ("rotation", "geometry_msgs/Quaternion")])
Polygon = make_message("geometry_msgs", "Polygon", [("points", "geometry_msgs/Point32[]")])
PoseWithCovariance = make_message("geometry_msgs", "PoseWithCovariance",
                                  [("pose", "geometry_msgs/Pose"), ("covariance", "float64[36]")])
TwistWithCovariance = make_message("geometry_msgs", "TwistWithCovariance",
                                   [("twist", "geometry_msgs/Twist"),
                                    ("covariance", "float64[36]")])
PointStamped = make_message("geometry_msgs", "PointStamped",
                            [_H, ("point", "geometry_msgs/Point")], header=True)
PoseStamped = make_message("geometry_msgs", "PoseStamped",
                           [_H, ("pose", "geometry_msgs/Pose")], header=True)
QuaternionStamped = make_message("geometry_msgs", "QuaternionStamped",
                                 [_H, ("quaternion", "geometry_msgs/Quaternion")], header=True)
Vector3Stamped = make_message("geometry_msgs", "Vector3Stamped",
                              [_H, ("vector", "geometry_msgs/Vector3")], header=True)
TwistStamped = make_message("geometry_msgs", "TwistStamped",
                            [_H, ("twist", "geometry_msgs/Twist")], header=True)
AccelStamped = make_message("geometry_msgs", "AccelStamped",
                            [_H, ("accel", "geometry_msgs/Accel")], header=True)
WrenchStamped = make_message("geometry_msgs", "WrenchStamped",
                             [_H, ("wrench", "geometry_msgs/Wrench")], header=True)
PolygonStamped = make_message("geometry_msgs", "PolygonStamped",
                              [_H, ("polygon", "geometry_msgs/Polygon")], header=True)
PoseArray = make_message("geometry_msgs", "PoseArray",
                         [_H, ("poses", "geometry_msgs/Pose[]")], header=True)
PoseWithCovarianceStamped = make_message("geometry_msgs", "PoseWithCovarianceStamped",
                                         [_H, ("pose", "geometry_msgs/PoseWithCovariance")],
                                         header=True)
TwistWithCovarianceStamped = make_message("geometry_msgs", "TwistWithCovarianceStamped",
                                          [_H, ("twist", "geometry_msgs/TwistWithCovariance")],
                                          header=True)
TransformStamped = make_message("geometry_msgs", "TransformStamped",
                                [_H, ("child_frame_id", "string"),
                                 ("transform", "geometry_msgs/Transform")], header=True)
