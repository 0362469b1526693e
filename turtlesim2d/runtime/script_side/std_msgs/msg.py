"""Stand-in for ``std_msgs.msg``: the standard messages with their real fields and defaults."""

from genpy import make_message

Header = make_message("std_msgs", "Header", [("seq", "uint32"), ("stamp", "time"),
                                            ("frame_id", "string")])
Empty = make_message("std_msgs", "Empty", [])
Bool = make_message("std_msgs", "Bool", [("data", "bool")])
String = make_message("std_msgs", "String", [("data", "string")])
Float32 = make_message("std_msgs", "Float32", [("data", "float32")])
Float64 = make_message("std_msgs", "Float64", [("data", "float64")])
Int8 = make_message("std_msgs", "Int8", [("data", "int8")])
Int16 = make_message("std_msgs", "Int16", [("data", "int16")])
Int32 = make_message("std_msgs", "Int32", [("data", "int32")])
Int64 = make_message("std_msgs", "Int64", [("data", "int64")])
UInt8 = make_message("std_msgs", "UInt8", [("data", "uint8")])
UInt16 = make_message("std_msgs", "UInt16", [("data", "uint16")])
UInt32 = make_message("std_msgs", "UInt32", [("data", "uint32")])
UInt64 = make_message("std_msgs", "UInt64", [("data", "uint64")])
Time = make_message("std_msgs", "Time", [("data", "time")])
Duration = make_message("std_msgs", "Duration", [("data", "duration")])
ColorRGBA = make_message("std_msgs", "ColorRGBA", [("r", "float32"), ("g", "float32"),
                                                  ("b", "float32"), ("a", "float32")])
Float64MultiArray = make_message("std_msgs", "Float64MultiArray", [("data", "float64[]")])
Float32MultiArray = make_message("std_msgs", "Float32MultiArray", [("data", "float32[]")])
