# calib/methods: deterministic calibration methods (six-position, rate table, multi-pose / imu_tk) over recordings.
imurt_add_component(NAME calib_methods DEPS imurt::corrector imurt::calib_io Ceres::ceres Eigen3::Eigen)
