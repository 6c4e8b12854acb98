// SVG picture of static-interval detection over a recording: |acc| against time (top) and the detector statistic
// (log scale) with the threshold (bottom), detected intervals shaded. Written by hand, no plotting dependency.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/methods/static_detector.hpp"

namespace imurt::methods {

struct StaticPlotInput {
  std::vector<double> t_s;       ///< time, s
  std::vector<double> acc_norm;  ///< |acc| per sample (calibrated m/s^2 or raw), same length as t_s
  std::string acc_unit = "m/s^2";
  std::vector<double> statistic;    ///< window variance norm per sample (+inf where no full window)
  double threshold = 0;             ///< threshold of the chosen k
  std::vector<Interval> intervals;  ///< detected (kept) static intervals
  std::string title = "static-interval detection";
};

/// The SVG document. Decimates to min/max per pixel column, so any recording length gives a small file.
std::string static_detection_svg(const StaticPlotInput& in, int width = 1000, int height = 560);

/// Writes the SVG; the error names the file and the errno text.
[[nodiscard]] Status write_static_detection_svg(const std::string& path, const StaticPlotInput& in);

}  // namespace imurt::methods
