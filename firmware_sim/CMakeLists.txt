# firmware_sim/: the device side. A simulated IG1 speaking LPBUS.
imurt_add_component(NAME sim DEPS imurt::lpbus imurt::core Eigen3::Eigen yaml-cpp)
