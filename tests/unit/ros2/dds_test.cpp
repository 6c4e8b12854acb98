// tools/ros2 (dds.hpp, type_hash.hpp) without traffic: configuration text, domain resolution, names, hashes.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>

#include "imurt/ros2/dds.hpp"
#include "imurt/ros2/type_hash.hpp"
#include "temp_files.hpp"

using namespace imurt;

namespace {

// Sets or unsets an environment variable for one scope.
class Env {
 public:
  Env(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value != nullptr) {
      ::setenv(name, value, 1);
    } else {
      ::unsetenv(name);
    }
  }
  ~Env() {
    if (had_) {
      ::setenv(name_, old_.c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

}  // namespace

TEST(Ros2Dds, TheDefaultConfigurationIsLoopbackOnly) {
  const std::string xml = ros2::cyclone_config("loopback");
  EXPECT_NE(xml.find("<NetworkInterface address=\"127.0.0.1\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<Peers><Peer address=\"127.0.0.1\"/></Peers>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos) << xml;
  EXPECT_EQ(ros2::DdsSettings{}.network, "loopback");
}

TEST(Ros2Dds, OneKeyOpensItToAnInterface) {
  const std::string by_name = ros2::cyclone_config("eth0");
  EXPECT_NE(by_name.find("<NetworkInterface name=\"eth0\"/>"), std::string::npos) << by_name;
  EXPECT_EQ(by_name.find("AllowMulticast"), std::string::npos) << "multicast left to Cyclone's default";
  EXPECT_EQ(by_name.find("<Peers>"), std::string::npos);
  EXPECT_NE(ros2::cyclone_config("192.168.1.10").find("<NetworkInterface address=\"192.168.1.10\"/>"),
            std::string::npos);
  EXPECT_EQ(ros2::cyclone_config("auto").find("NetworkInterface"), std::string::npos);
}

TEST(Ros2Dds, TheDomainIsTheSettingElseRosDomainIdElseZero) {
  {
    Env env("ROS_DOMAIN_ID", nullptr);
    EXPECT_EQ(ros2::resolve_domain(-1).value(), 0u);
    EXPECT_EQ(ros2::resolve_domain(17).value(), 17u);
  }
  {
    Env env("ROS_DOMAIN_ID", "42");
    EXPECT_EQ(ros2::resolve_domain(-1).value(), 42u);
    EXPECT_EQ(ros2::resolve_domain(3).value(), 3u);
  }
  for (const char* bad : {"abc", "300", "-1", "4x"}) {
    Env env("ROS_DOMAIN_ID", bad);
    const auto d = ros2::resolve_domain(-1);
    ASSERT_FALSE(d) << bad;
    EXPECT_EQ(d.error().message, std::string("ROS_DOMAIN_ID=") + bad + ": expected an integer 0..232");
  }
  EXPECT_FALSE(ros2::resolve_domain(233));
}

TEST(Ros2Dds, TopicNamesAreRtPlusTheRosName) {
  EXPECT_EQ(ros2::dds_topic("imu", "data_raw"), "rt/imu/data_raw");
  EXPECT_EQ(ros2::dds_topic("/robot/imu/", "data_raw"), "rt/robot/imu/data_raw");
  EXPECT_EQ(ros2::dds_topic("", "diagnostics"), "rt/diagnostics");
}

TEST(Ros2Dds, TypeHashUserData) {
  EXPECT_EQ(ros2::type_hash_user_data(ros2::kImuTypeHash),
            "typehash=RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b;");
  for (const auto h :
       {ros2::kImuTypeHash, ros2::kMagneticFieldTypeHash, ros2::kTemperatureTypeHash, ros2::kDiagnosticArrayTypeHash}) {
    EXPECT_EQ(h.size(), 7u + 64u);
    EXPECT_EQ(h.substr(0, 7), "RIHS01_");
  }
}

TEST(Ros2Dds, CycloneDdsUriTakesPrecedence) {
  const std::string path = test::temp_path("unit_ros2", "cyclone.xml");
  test::write_text(path, ros2::cyclone_config("loopback"));
  Env env("CYCLONEDDS_URI", ("file://" + path).c_str());
  ros2::DdsSettings s;
  s.domain_id = 231;
  s.network = "eth-that-does-not-exist";  // would fail if used
  const auto p = ros2::Participant::create(s);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ((*p)->network(), "CYCLONEDDS_URI=file://" + path);
  EXPECT_EQ((*p)->domain(), 231u);
  EXPECT_TRUE((*p)->imu_writer("rt/unit_ros2/data_raw"));
}
