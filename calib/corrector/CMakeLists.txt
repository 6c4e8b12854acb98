imurt_add_component(NAME corrector DEPS imurt::core Eigen3::Eigen yaml-cpp)
