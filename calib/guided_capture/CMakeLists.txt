# calib/guided_capture: the live state machine that guides a user through a calibration protocol.
imurt_add_component(NAME guided_capture DEPS imurt::methods imurt::text imurt::core Eigen3::Eigen)
