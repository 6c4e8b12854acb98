# firmware_sim/sim: a simulated IG1 (physical model, error model, LPBUS device, faults, pty/file runner).
imurt_add_component(NAME sim DEPS imurt::lpbus imurt::text imurt::core Eigen3::Eigen yaml-cpp)
