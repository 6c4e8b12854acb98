// session::SessionConfig::can_output: the handshake writes SET_CAN_MODE / START_ID / DATA_PRECISION / BAUDRATE /
// HEARTBEAT / MAPPING to the simulated IG1 (sim::Device, the simulator's own register set), checks GET_IMU_ID, and
// a refused value fails the connect naming the command.
#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "imurt/session/session.hpp"
#include "imurt/sim/config.hpp"
#include "imurt/sim/device.hpp"
#include "imurt/transport/transport.hpp"

using namespace imurt;

namespace {

// The simulated device as a transport: host bytes go to Device::receive, its replies come back on read().
class DeviceTransport final : public transport::Transport {
 public:
  explicit DeviceTransport(sim::Device& d) : dev_(d) {}
  Status open() override {
    open_ = true;
    return {};
  }
  transport::IoResult read(std::span<std::uint8_t> buf, Nanoseconds) noexcept override {
    if (pending_.empty()) return {transport::IoStatus::kTimeout, 0, monotonic_now(), 0};
    std::size_t n = 0;
    while (n < buf.size() && !pending_.empty()) {
      buf[n++] = pending_.front();
      pending_.pop_front();
    }
    return {transport::IoStatus::kOk, n, monotonic_now(), 0};
  }
  transport::IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds) noexcept override {
    std::vector<std::uint8_t> out;
    dev_.receive(bytes, out);
    pending_.insert(pending_.end(), out.begin(), out.end());
    return {transport::IoStatus::kOk, bytes.size(), monotonic_now(), 0};
  }
  void close() noexcept override { open_ = false; }
  [[nodiscard]] bool is_open() const noexcept override { return open_; }
  [[nodiscard]] std::string_view name() const noexcept override { return "sim-device"; }

 private:
  sim::Device& dev_;
  std::deque<std::uint8_t> pending_;
  bool open_ = false;
};

session::SessionConfig config() {
  session::SessionConfig c;
  c.ack_timeout_ns = 20'000'000;
  c.retries = 0;
  session::CanOutputSettings can;
  can.mode = 1;
  can.start_id = 0x300;
  can.precision = 1;
  can.baud_kbps = 1000;
  can.heartbeat = 5;
  can.mapping = {4, 5, 6, 31, 32, 33, 45};
  can.node_id = 1;
  c.can_output = can;
  return c;
}

}  // namespace

TEST(SessionCanOutput, HandshakeWritesTheCanRegisters) {
  sim::Device dev(sim::default_config());
  DeviceTransport t(dev);
  session::Session s(t, config());
  ASSERT_TRUE(s.connect());
  const sim::DeviceSettings& d = dev.settings();
  EXPECT_EQ(d.can_mode, 1u);
  EXPECT_EQ(d.can_start_id, 0x300u);
  EXPECT_EQ(d.can_precision, 1u);
  EXPECT_EQ(d.can_baud_kbps, 1000u);
  EXPECT_EQ(d.can_heartbeat, 5u);
  EXPECT_EQ(d.can_mapping[3], 31u);
  EXPECT_EQ(d.can_mapping[6], 45u);
  EXPECT_EQ(d.can_mapping[7], 0u);
  EXPECT_TRUE(dev.streaming());
}

TEST(SessionCanOutput, RefusalsAndAWrongNodeIdFailTheConnect) {
  sim::Device dev(sim::default_config());
  DeviceTransport t(dev);
  session::SessionConfig c = config();
  c.can_output->baud_kbps = 600;
  session::Session bad(t, c);
  const Status r = bad.connect();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("refused SET_CAN_BAUDRATE 600 (NACK)"), std::string::npos) << r.error().message;
  c = config();
  c.can_output->node_id = 7;
  session::Session other(t, c);
  const Status id = other.connect();
  ASSERT_FALSE(id);
  EXPECT_NE(id.error().message.find("has IMU id 1 (its CAN node id), not 7"), std::string::npos) << id.error().message;
}
