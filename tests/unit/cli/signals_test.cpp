// The imurt executable's signal flags (tools/imurt/signals.hpp): SIGHUP sets the reload flag once per burst and does
// not terminate; SIGTERM and SIGINT set the stop flag; SIGPIPE can be ignored.
#include <gtest/gtest.h>
#include <signal.h>

#include "signals.hpp"

using namespace imurt::cli;

TEST(Signals, SighupSetsTheReloadFlagOnceAndDoesNotTerminate) {
  install_signal_handlers({.reload = true});
  EXPECT_FALSE(take_reload_request());
  ASSERT_EQ(::raise(SIGHUP), 0);  // default action would end this process
  ASSERT_EQ(::raise(SIGHUP), 0);
  EXPECT_TRUE(take_reload_request());   // two signals coalesce into one request
  EXPECT_FALSE(take_reload_request());  // taken
  EXPECT_FALSE(stop_signal_received());
}

TEST(Signals, SigtermAndSigintSetTheStopFlag) {
  install_signal_handlers();
  EXPECT_FALSE(stop_signal_received());
  ASSERT_EQ(::raise(SIGTERM), 0);
  EXPECT_TRUE(stop_signal_received());
  EXPECT_TRUE(stop_flag().load());
  ASSERT_EQ(::raise(SIGINT), 0);  // still set, process still running
  EXPECT_TRUE(stop_signal_received());
  EXPECT_FALSE(take_reload_request());
}

TEST(Signals, SigpipeIsIgnoredWhenAsked) {
  install_signal_handlers({.ignore_sigpipe = true});
  ASSERT_EQ(::raise(SIGPIPE), 0);  // default action would end this process
  SUCCEED();
}
