# tools/ros2: the Cyclone configuration, the domain, topic names, type hashes, and CYCLONEDDS_URI taking precedence
# (a participant on a loopback-only configuration; nothing leaves the host).
imurt_add_test(NAME unit_ros2 SOURCES dds_test.cpp LIBS imurt::ros2 LABELS unit)
