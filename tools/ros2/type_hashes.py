#!/usr/bin/env python3
"""Computes the ROS 2 (Jazzy) type hashes of the messages imurtd publishes, per REP-2011 (RIHS01).

usage: type_hashes.py            prints "type_name RIHS01_<hex>" for each message

RIHS01 = sha256 over the JSON text of the type description with its nested types: {"type_description": {...},
"referenced_type_descriptions": [...sorted by type_name]}, each {"type_name": "pkg/msg/Name", "fields": [{"name",
"type": {"type_id", "capacity", "string_capacity", "nested_type_name"}}]} (default values left out), written with
", " and ": " separators, keys in that order, ASCII. Field type ids are type_description_interfaces/FieldType.msg's.
The field lists below are the .msg files of ros2/common_interfaces and builtin_interfaces (rcl_interfaces); the
result for sensor_msgs/msg/Imu is checked against the hash rmw_cyclonedds reports for it (the script fails if it
differs), which checks the algorithm for the others. tools/ros2/include/imurt/ros2/type_hash.hpp holds the output.
"""
import hashlib
import json
import sys

# type_description_interfaces/msg/FieldType.msg
NESTED, INT32, UINT32, DOUBLE, BYTE, STRING = 1, 6, 7, 11, 16, 17
ARRAY, UNBOUNDED_SEQUENCE = 48, 144  # added to the element's id


def field(name, type_id, capacity=0, nested=""):
    return {"name": name, "type": {"type_id": type_id, "capacity": capacity, "string_capacity": 0,
                                   "nested_type_name": nested}}


TYPES = {
    "builtin_interfaces/msg/Time": [field("sec", INT32), field("nanosec", UINT32)],
    "std_msgs/msg/Header": [field("stamp", NESTED, nested="builtin_interfaces/msg/Time"),
                            field("frame_id", STRING)],
    "geometry_msgs/msg/Vector3": [field("x", DOUBLE), field("y", DOUBLE), field("z", DOUBLE)],
    "geometry_msgs/msg/Quaternion": [field("x", DOUBLE), field("y", DOUBLE), field("z", DOUBLE),
                                     field("w", DOUBLE)],
    "sensor_msgs/msg/Imu": [
        field("header", NESTED, nested="std_msgs/msg/Header"),
        field("orientation", NESTED, nested="geometry_msgs/msg/Quaternion"),
        field("orientation_covariance", DOUBLE + ARRAY, 9),
        field("angular_velocity", NESTED, nested="geometry_msgs/msg/Vector3"),
        field("angular_velocity_covariance", DOUBLE + ARRAY, 9),
        field("linear_acceleration", NESTED, nested="geometry_msgs/msg/Vector3"),
        field("linear_acceleration_covariance", DOUBLE + ARRAY, 9)],
    "sensor_msgs/msg/MagneticField": [
        field("header", NESTED, nested="std_msgs/msg/Header"),
        field("magnetic_field", NESTED, nested="geometry_msgs/msg/Vector3"),
        field("magnetic_field_covariance", DOUBLE + ARRAY, 9)],
    "sensor_msgs/msg/Temperature": [
        field("header", NESTED, nested="std_msgs/msg/Header"), field("temperature", DOUBLE),
        field("variance", DOUBLE)],
    "diagnostic_msgs/msg/KeyValue": [field("key", STRING), field("value", STRING)],
    "diagnostic_msgs/msg/DiagnosticStatus": [
        field("level", BYTE), field("name", STRING), field("message", STRING), field("hardware_id", STRING),
        field("values", NESTED + UNBOUNDED_SEQUENCE, nested="diagnostic_msgs/msg/KeyValue")],
    "diagnostic_msgs/msg/DiagnosticArray": [
        field("header", NESTED, nested="std_msgs/msg/Header"),
        field("status", NESTED + UNBOUNDED_SEQUENCE, nested="diagnostic_msgs/msg/DiagnosticStatus")],
}
PUBLISHED = ["sensor_msgs/msg/Imu", "sensor_msgs/msg/MagneticField", "sensor_msgs/msg/Temperature",
             "diagnostic_msgs/msg/DiagnosticArray"]
IMU_REPORTED = "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"


def type_hash(name):
    refs, todo = set(), [f["type"]["nested_type_name"] for f in TYPES[name]]
    while todo:
        t = todo.pop()
        if t and t not in refs:
            refs.add(t)
            todo.extend(f["type"]["nested_type_name"] for f in TYPES[t])
    desc = {"type_description": {"type_name": name, "fields": TYPES[name]},
            "referenced_type_descriptions": [{"type_name": t, "fields": TYPES[t]} for t in sorted(refs)]}
    text = json.dumps(desc, ensure_ascii=True, allow_nan=False, indent=None, separators=(", ", ": "))
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def main():
    if type_hash("sensor_msgs/msg/Imu") != IMU_REPORTED:
        print("type_hashes.py: the Imu hash differs from the reported one: the algorithm is wrong", file=sys.stderr)
        return 1
    for name in PUBLISHED:
        print(name, type_hash(name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
