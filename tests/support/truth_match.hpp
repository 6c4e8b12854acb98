// Received samples against the simulator's wire truth (wire_truth.hpp): the assertions every hardware-in-the-loop
// tier makes (pty hil tests, the VM's USB-serial tests). Header-only.
#pragma once

#include <cstddef>
#include <vector>

#include "imurt/core/types.hpp"
#include "wire_truth.hpp"

namespace imurt::test {

struct MatchReport {
  std::size_t matched = 0;
  std::size_t intact_missed = 0;  // intact frames after the driver's first sample of a power cycle, not received
  std::size_t not_received = 0;   // frames in the streaming windows that did not arrive (not sent, corrupted, ...)
  std::size_t unknown = 0;        // received samples with no truth row
  std::size_t value_mismatch = 0;
  std::size_t undetectable = 0;  // received corrupted frames the LPBUS checksum cannot tell from intact ones
};

// Every received sample must be, in order, an intact truth frame with equal values; every intact frame after the
// first received one of its power cycle must be received (frames at the very end of a power cycle may be lost in
// the pty when it is closed: up to `tail_slack` per cycle).
inline MatchReport match(const std::vector<WireTruthRow>& truth, const std::vector<ImuSample>& got,
                         std::size_t tail_slack) {
  MatchReport m;
  std::size_t j = 0;
  int cycle = -1;
  std::size_t pending_missed = 0;
  for (const ImuSample& s : got) {
    std::size_t k = j;
    while (k < truth.size() &&
           !(truth[k].sent && (truth[k].intact || truth[k].undetectable) && truth[k].ticks == s.sensor_ticks))
      ++k;
    if (k == truth.size()) {
      ++m.unknown;
      continue;
    }
    if (truth[k].power_cycle == cycle) {
      for (std::size_t x = j; x < k; ++x) {
        ++m.not_received;
        if (truth[x].sent && truth[x].intact) ++m.intact_missed;
      }
    } else {
      // new power cycle: frames before the handshake are not ours; the old cycle's tail is limited by tail_slack
      if (pending_missed > tail_slack) m.intact_missed += pending_missed;
      cycle = truth[k].power_cycle;
    }
    if (truth[k].undetectable) {
      ++m.undetectable;  // its values are the damaged ones: nothing to compare
    } else {
      for (int a = 0; a < 3; ++a) {
        if (truth[k].acc[a] != s.acc[a] || truth[k].gyr[a] != s.gyr[a]) ++m.value_mismatch;
      }
    }
    ++m.matched;
    j = k + 1;
    // intact frames of this cycle after j that were never received are counted at the next match or at the end
    pending_missed = 0;
    for (std::size_t x = j; x < truth.size() && truth[x].power_cycle == cycle; ++x)
      if (truth[x].sent && truth[x].intact) ++pending_missed;
  }
  if (pending_missed > tail_slack) m.intact_missed += pending_missed;
  return m;
}

}  // namespace imurt::test
