# driver/: bytes (or CAN frames) in, raw timestamped samples out. Never sees calibration: the top-level
# CMakeLists.txt fails the configure if a driver component links a calib/, firmware_sim/ or tools/ one.
# Components (docs/architecture.md lists what each may include): core, lpbus, ring, clock, capture, rt, transport,
# session, text (number formatting and YAML helpers, for the layers above; no driver component uses it). Each folder
# adds itself.
imurt_add_subfolders()
