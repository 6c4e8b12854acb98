// The types every real-time loop test works with, named once for all of them.
#pragma once

#include "imurt/core/types.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/ring/spsc_ring.hpp"
#include "imurt/rt/rt_loop.hpp"

namespace imurt::test::rt_names {

using imurt::ImuSample;
using imurt::corrector::FloatCorrector;
using imurt::corrector::ImuCalibration;
using imurt::ring::Doorbell;
using imurt::ring::SpscRing;
using imurt::rt::RtLoop;
using imurt::rt::RtLoopConfig;

}  // namespace imurt::test::rt_names
