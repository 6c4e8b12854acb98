# calib/corrector: the calibrated model a = T K (raw - b) and its float / fixed-point correctors. Embedded-style.
imurt_add_component(NAME corrector DEPS imurt::core Eigen3::Eigen)
