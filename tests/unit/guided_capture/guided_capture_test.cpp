// Guided capture state machine on synthetic accelerometer streams: rest, poses, similarity, faces, restarts.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "imurt/guided_capture/guided_capture.hpp"

using namespace imurt;
using namespace imurt::guided_capture;

namespace {

constexpr double kRate = 100.0;
constexpr double kG = 9.81;

struct Feeder {
  explicit Feeder(GuidedCapture& g) : gc(g) {}
  GuidedCapture& gc;
  std::mt19937_64 rng{7};
  std::normal_distribution<double> noise{0.0, 0.02};
  Nanoseconds t = 0;
  std::vector<std::string> events;
  void sample(const Eigen::Vector3d& a) {
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    gc.feed(t, a + n);
    for (auto& e : gc.take_events()) events.push_back(e);
    t += static_cast<Nanoseconds>(1e9 / kRate);
  }
  void hold(const Eigen::Vector3d& up, double s) {
    for (int i = 0; i < static_cast<int>(s * kRate); ++i) sample(up.normalized() * kG);
  }
  // A rotation from `from` to `to` over s seconds, with the shaking of a hand-held move.
  void move(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double s) {
    const auto q = Eigen::Quaterniond::FromTwoVectors(from, to);
    const int n = static_cast<int>(s * kRate);
    for (int i = 0; i < n; ++i) {
      const double f = (i + 1.0) / n;
      const Eigen::Vector3d dir = Eigen::Quaterniond::Identity().slerp(f, q) * from.normalized();
      sample(dir * kG + Eigen::Vector3d(std::sin(i * 0.7), std::cos(i * 0.9), std::sin(i * 1.3)) * 2.0);
    }
  }
  bool any_event(const std::string& needle) const {
    for (const auto& e : events)
      if (e.find(needle) != std::string::npos) return true;
    return false;
  }
};

}  // namespace

TEST(GuidedCapture, MultiPoseCountsDistinctPosesAndRejectsSimilarOnes) {
  GuidedCaptureOptions o;
  o.method = GuidedMethod::kMultiPose;
  o.init_static_s = 5;
  o.hold_s = 2;
  o.poses = 4;
  GuidedCapture gc(o);
  Feeder f(gc);
  EXPECT_NE(gc.status().instruction.find("still for 5 s"), std::string::npos);
  Eigen::Vector3d cur(0, 0, 1);
  f.hold(cur, 6);
  EXPECT_EQ(gc.status().phase, GuidedPhase::kMove);
  EXPECT_GT(gc.status().threshold, 0);
  EXPECT_TRUE(f.any_event("initial rest done"));
  EXPECT_NE(gc.status().instruction.find("0 of ~4 done"), std::string::npos) << gc.status().instruction;
  // A move back to almost the same attitude (3 deg) is not counted.
  const Eigen::Vector3d same(std::sin(0.05), 0, std::cos(0.05));
  f.move(cur, same, 1.5);
  f.hold(same, 3);
  EXPECT_EQ(gc.status().done, 0);
  EXPECT_TRUE(f.any_event("too similar to initial rest"));
  cur = same;
  const Eigen::Vector3d poses[] = {{1, 0, 1}, {0, 1, 0}, {-1, -1, 0.2}, {0, -0.3, -1}};
  for (int i = 0; i < 4; ++i) {
    f.move(cur, poses[i], 1.5);
    f.hold(poses[i], 3);
    cur = poses[i];
    EXPECT_EQ(gc.status().done, i + 1) << i;
  }
  EXPECT_TRUE(gc.done());
  EXPECT_NE(gc.status().instruction.find("Done"), std::string::npos);
  // rest + 4 poses, each interval's mean along its attitude.
  ASSERT_EQ(gc.intervals().size(), 5u);
  for (int i = 0; i < 4; ++i) {
    const auto& iv = gc.intervals()[static_cast<std::size_t>(i + 1)];
    EXPECT_GT(iv.mean.normalized().dot(poses[i].normalized()), 0.999) << i;
    // centre samples: at least hold - window (the last pose ends the capture at once, the others extend)
    EXPECT_GE(static_cast<double>(iv.last - iv.first + 1), 0.95 * kRate) << i;
    if (i < 3) {
      EXPECT_GE(static_cast<double>(iv.last - iv.first + 1), 1.9 * kRate) << i;
    }
  }
}

TEST(GuidedCapture, HoldTooShortIsNotCounted) {
  GuidedCaptureOptions o;
  o.init_static_s = 3;
  o.hold_s = 3;
  o.poses = 2;
  GuidedCapture gc(o);
  Feeder f(gc);
  f.hold({0, 0, 1}, 4);
  f.move({0, 0, 1}, {1, 0, 0}, 1);
  f.hold({1, 0, 0}, 1.5);  // too short
  EXPECT_EQ(gc.status().done, 0);
  EXPECT_EQ(gc.status().phase, GuidedPhase::kHold);
  f.move({1, 0, 0}, {0, 1, 0}, 1);
  f.hold({0, 1, 0}, 4);
  EXPECT_EQ(gc.status().done, 1);
}

TEST(GuidedCapture, MovementDuringTheRestRestartsIt) {
  GuidedCaptureOptions o;
  o.init_static_s = 4;
  GuidedCapture gc(o);
  Feeder f(gc);
  f.hold({0, 0, 1}, 2);
  f.move({0, 0, 1}, {0, 0.2, 1}, 0.5);
  f.hold({0, 0.2, 1}, 2.5);
  EXPECT_EQ(gc.status().restarts, 1);
  EXPECT_TRUE(f.any_event("moved during the initial rest"));
  EXPECT_EQ(gc.status().phase, GuidedPhase::kInitialRest);
  f.hold({0, 0.2, 1}, 5);
  EXPECT_EQ(gc.status().phase, GuidedPhase::kMove);
}

TEST(GuidedCapture, SixFaceAcceptsEachFaceOnceInAnyOrder) {
  GuidedCaptureOptions o;
  o.method = GuidedMethod::kSixFace;
  o.init_static_s = 3;
  o.hold_s = 2;
  GuidedCapture gc(o);
  Feeder f(gc);
  Eigen::Vector3d cur(0, 0, 1);
  f.hold(cur, 4);  // the rest on +Z counts as the +Z face
  EXPECT_EQ(gc.status().done, 1);
  EXPECT_TRUE(gc.faces()[4]);
  EXPECT_NE(gc.status().instruction.find("Place axis +X up"), std::string::npos) << gc.status().instruction;
  // A tilted placement is refused, a repeated face too.
  const Eigen::Vector3d tilted(1, 0, 1);
  f.move(cur, tilted, 1);
  f.hold(tilted, 3);
  EXPECT_TRUE(f.any_event("from vertical"));
  f.move(tilted, {0, 0, 1}, 1);
  f.hold({0, 0, 1}, 3);
  EXPECT_TRUE(f.any_event("face +Z up is already captured"));
  cur = {0, 0, 1};
  const Eigen::Vector3d faces[] = {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}, {-1, 0, 0}, {0, 1, 0}};
  for (const auto& fc : faces) {
    f.move(cur, fc, 1.5);
    f.hold(fc, 3);
    cur = fc;
  }
  EXPECT_TRUE(gc.done());
  EXPECT_EQ(gc.status().done, 6);
  for (bool b : gc.faces()) EXPECT_TRUE(b);
}
