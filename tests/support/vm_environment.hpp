// One VM for a whole GoogleTest binary (tests/support/vm.hpp): boots it before the first test, runs the binary's
// set-up command in the guest (modules, daemons), shuts it down after the last; the tests reach it through vm().
//   ::testing::AddGlobalTestEnvironment(new imurt::test::VmEnvironment({.name = "can"}, "modprobe vcan"));
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "vm.hpp"

namespace imurt::test {

class VmEnvironment : public ::testing::Environment {
 public:
  VmEnvironment(VmOptions options, std::string setup) : options_(std::move(options)), setup_(std::move(setup)) {}
  void SetUp() override {
    ASSERT_TRUE(vm_.boot(options_)) << vm_.why();
    const auto r = vm_.run(setup_);
    ASSERT_EQ(r.status, 0) << setup_ << "\n" << r.out << r.err;
    current() = &vm_;
  }
  void TearDown() override {
    current() = nullptr;
    vm_.shutdown();
  }
  /// The booted VM (null before SetUp and after TearDown).
  static Vm*& current() {
    static Vm* vm = nullptr;
    return vm;
  }

 private:
  VmOptions options_;
  std::string setup_;
  Vm vm_;
};

}  // namespace imurt::test
