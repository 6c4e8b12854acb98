// The IG1-CAN composed (docs/can.md): a can_source::CanSource over a frame link (SocketCAN, a candump log) feeding
// Pipeline<CorrectorStage> (live, threads) or InlinePipeline (replays and tests: lossless, deterministic), with the
// corrector stage built from the CAN configuration's 16-bit scales. The serial IG1's ImuPipeline, for CAN.
// Thread context: as Pipeline / InlinePipeline.
#pragma once

#include <functional>
#include <string>

#include "imurt/can/can.hpp"
#include "imurt/can_source/can_source.hpp"
#include "imurt/can_source/link.hpp"
#include "imurt/corrector/corrector_stage.hpp"
#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/corrector/model.hpp"
#include "imurt/pipeline/pipeline.hpp"

namespace imurt::pipeline {

struct CanPipelineConfig : PipelineConfig {
  can_source::CanSourceConfig source{};
  corrector::ImuCalibration calibration{};                                ///< identity by default
  corrector::CorrectorKind corrector = corrector::CorrectorKind::kFloat;  ///< kFixed: on the 16-bit counts
};

/// The 16-bit wire scales of the fed acc and gyro (can::fed_scales) for the fixed-point corrector; 32-bit
/// configurations get the LPBUS defaults (the fixed corrector then passes their samples to the float path).
corrector::WireScales wire_scales(const can::CanConfig& cfg) noexcept;

/// A snapshot of a CanPipeline: the pipeline's counters and the source's.
struct CanPipelineStats : PipelineStats {
  can_source::CanSourceCounters source{};
};

/// A live IG1-CAN: its source on the driver thread, the corrector on the RT thread (or inline, kDriver).
class CanPipeline {
 public:
  /// link must outlive the pipeline.
  CanPipeline(can_source::FrameLink& link, const CanPipelineConfig& cfg)
      : cfg_(cfg),
        source_(link, cfg.source),
        pipe_(source_, cfg, corrector::CorrectorStage(cfg.calibration, cfg.corrector, wire_scales(cfg.source.can))) {}
  [[nodiscard]] Status start(Nanoseconds end_time_ns = 0) { return pipe_.start(end_time_ns); }
  void stop() { pipe_.stop(); }
  [[nodiscard]] bool finished() const noexcept { return pipe_.finished(); }
  [[nodiscard]] std::string error() const { return pipe_.error(); }
  ring::SpscRing<ImuSample>& output() noexcept { return pipe_.output(); }
  ring::Doorbell& output_bell() noexcept { return pipe_.output_bell(); }
  [[nodiscard]] CanPipelineStats stats() const noexcept {
    CanPipelineStats s;
    static_cast<PipelineStats&>(s) = pipe_.stats();
    s.source = source_.stats();
    return s;
  }
  [[nodiscard]] const std::string& realtime_warning() const noexcept { return pipe_.realtime_warning(); }
  [[nodiscard]] const can_source::CanSource& source() const noexcept { return source_; }
  /// Replace the calibration while running (validated by the caller); lock-free for the RT thread.
  void publish_calibration(const corrector::ImuCalibration& cal) {
    pipe_.publish_stage(corrector::CorrectorStage(cal, cfg_.corrector, wire_scales(cfg_.source.can)));
  }

 private:
  CanPipelineConfig cfg_;
  can_source::CanSource source_;
  Pipeline<corrector::CorrectorStage> pipe_;
};

/// Replays and tests of an IG1-CAN stream: source and corrector on the caller's thread.
class InlineCanPipeline {
 public:
  InlineCanPipeline(can_source::FrameLink& link, const CanPipelineConfig& cfg,
                    std::function<void(const ImuSample&)> consumer)
      : source_(link, cfg.source),
        pipe_(source_, corrector::CorrectorStage(cfg.calibration, cfg.corrector, wire_scales(cfg.source.can)),
              std::move(consumer)) {}
  [[nodiscard]] Status run(Nanoseconds end_time_ns = 0) { return pipe_.run(end_time_ns); }
  void request_stop() noexcept { pipe_.request_stop(); }
  [[nodiscard]] const can_source::CanSource& source() const noexcept { return source_; }

 private:
  can_source::CanSource source_;
  InlinePipeline<corrector::CorrectorStage> pipe_;
};

}  // namespace imurt::pipeline
