// Readers of IMU recordings, streamed sample by sample so that memory stays bounded whatever the record length.
// Formats (docs/formats.md):
//   imu_tk : ASCII "t x y z" per line, one file per triad (acc file, gyro file), raw units (counts), t in seconds;
//   euroc  : the EuRoC IMU CSV this project writes (ns, rad/s, m/s^2);
//   capture: an LPBUS byte stream, raw dump or the project's capture format (driver/io), decoded with the codec.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"

namespace imurt::readers {

enum class InputFormat { kImuTk, kEuroc, kCapture };

/// Parses "imu_tk", "euroc", "capture"; nullopt otherwise.
std::optional<InputFormat> parse_input_format(const std::string& name);
/// Guesses from the file name and first bytes; nullopt when unsure.
std::optional<InputFormat> guess_input_format(const std::string& path);

/// One sample of a recording. Units as in the file: imu_tk raw counts; euroc and capture SI (m/s^2, rad/s).
struct TimedSample {
  Nanoseconds t_ns = 0;  ///< sample time (file time for imu_tk/euroc; sensor time for captures)
  Nanoseconds host_ns =
      0;  ///< captures: host receipt of the chunk holding the sample; 0 when unknown (text, raw dumps)
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();
  bool has_acc = false;
  bool has_gyr = false;
};

struct ReadOptions {
  InputFormat format = InputFormat::kCapture;
  std::string acc_path;  ///< the file (euroc, capture) or the accelerometer file (imu_tk)
  std::string gyr_path;  ///< imu_tk gyroscope file; may be empty (acc only) for imu_tk
  /// For raw LPBUS dumps without the capture header: how the device was configured.
  std::optional<lpbus::DataFormat> data_format;
  lpbus::GyroSource gyro_source = lpbus::GyroSource::kAuto;
  /// Captures: the plausibility checks of data frames (lpbus/plausibility.hpp, the session's; the period is the
  /// capture header's rate, for raw dumps only forward steps). false only to measure without them.
  bool plausibility_checks = true;
};

/// Statistics of a read, for reports.
struct ReadStats {
  std::uint64_t samples = 0;
  std::uint64_t lines_skipped = 0;       ///< comment/header lines
  std::uint64_t frames_bad = 0;          ///< capture: frames dropped (bad checksum, ..., non_finite included)
  std::uint64_t non_finite = 0;          ///< capture: data frames with NaN/inf values, dropped
  std::uint64_t implausible = 0;         ///< capture: data frames dropped by the plausibility checks (as the session)
  std::uint64_t sensor_resets = 0;       ///< capture: sensor tick discontinuities (time advanced by the last step)
  std::uint64_t ticks_out_of_order = 0;  ///< capture: ticks a little behind the previous ones (time repeated)
  /// Text formats: samples whose time equals the previous one (a logger printing times coarser than the sample
  /// period); accepted as they are (docs/reliability.md, rule 8), only a step back is an error.
  std::uint64_t time_repeats = 0;
  std::uint64_t first_repeat_line = 0;  ///< text formats: the line of the first repeated time (0: none)
};

/// Streams every sample to on_sample in file order. Text formats: comment lines start with '#' or '%', CRLF is
/// accepted, time must not go backwards (a repeated time is accepted and counted, ReadStats::time_repeats); imu_tk's
/// two files must hold the same rows with identical timestamps (within 1 us). Captures: the format comes from the
/// capture header, else from opt.data_format (raw dumps); sensor ticks are unwrapped to 64 bits (lpbus::TickUnwrapper,
/// a reset advancing by the last step), t_ns = ticks * 2 ms. Fails with a message naming the file, line or byte and
/// what was expected, when the input is malformed. on_sample may return false to stop early (not an error).
[[nodiscard]] Status for_each_sample(const ReadOptions& opt, const std::function<bool(const TimedSample&)>& on_sample,
                                     ReadStats* stats = nullptr);

/// The sample rate of a recording, and where it came from.
struct SampleRate {
  double hz = 0;             ///< samples per second (a whole number for captures)
  bool from_header = false;  ///< a capture header said so (else inferred from the sample times)
  std::uint64_t gaps = 0;    ///< steps of the inference window left out as gaps
};
/// The rate a capture header records; otherwise inferred from the first seconds of the recording (the mean step
/// over a window, readers::RateEstimator; LPBUS sensor times in 2 ms counts), cross-checked with the host times where
/// a capture has them. A rate that cannot be told is an error naming the file and why, asking for `--rate HZ`; an
/// LPBUS rate that is not a whole number of Hz is one too. Reads only the first ~10 s.
[[nodiscard]] Expected<SampleRate> sample_rate(const ReadOptions& opt);

/// Convenience for calibration (records of minutes): reads everything into memory. acc and gyr are parallel to
/// t_ns; a triad the recording never holds (imu_tk without a gyro file, a capture without gyro output) is empty.
struct Recording {
  std::vector<Nanoseconds> t_ns;
  std::vector<Eigen::Vector3d> acc;
  std::vector<Eigen::Vector3d> gyr;
};
/// Fails as for_each_sample does. progress, when given, is called with the samples read so far every 65536 samples
/// (a progress line on a terminal).
[[nodiscard]] Expected<Recording> read_recording(const ReadOptions& opt, ReadStats* stats = nullptr,
                                                 const std::function<void(std::uint64_t)>& progress = {});

}  // namespace imurt::readers
