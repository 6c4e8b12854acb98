# calib/io: readers of recordings (imu_tk ASCII, EuRoC CSV, LPBUS captures), streamed sample by sample.
imurt_add_component(NAME calib_io DEPS imurt::core imurt::lpbus imurt::io Eigen3::Eigen)
