// The recording readers (calib/readers): the bytes as a file of one format, chosen at build time
// (IMURT_FUZZ_FORMAT: 0 capture or raw dump, 1 EuRoC CSV, 2 imu_tk text). Malformed input is an error with a
// message, never a crash; what is read is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "imurt/readers/readers.hpp"

#ifndef IMURT_FUZZ_FORMAT
#error "IMURT_FUZZ_FORMAT: 0 capture, 1 euroc, 2 imu_tk"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace imurt;
  static constexpr readers::InputFormat kFormats[] = {readers::InputFormat::kCapture, readers::InputFormat::kEuroc,
                                                      readers::InputFormat::kImuTk};
  static constexpr const char* kSuffix[] = {".cap", ".csv", ".txt"};
  readers::ReadOptions opt;
  opt.format = kFormats[IMURT_FUZZ_FORMAT];
  opt.acc_path = fuzz::write_input(data, size, kSuffix[IMURT_FUZZ_FORMAT]);
  if (opt.format == readers::InputFormat::kCapture) opt.data_format = lpbus::DataFormat{};  // raw dumps too
  if (opt.format == readers::InputFormat::kImuTk) opt.gyr_path = opt.acc_path;
  readers::ReadStats stats;
  const Status s = readers::for_each_sample(
      opt,
      [](const readers::TimedSample& t) {
        if ((t.has_acc && !t.acc.allFinite()) || (t.has_gyr && !t.gyr.allFinite())) __builtin_trap();
        return true;
      },
      &stats);
  if (!s && s.error().message.empty()) __builtin_trap();  // an error always says what
  return 0;
}
