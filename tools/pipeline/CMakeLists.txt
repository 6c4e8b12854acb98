# tools/pipeline: the composition layer above driver/ and calib/: sample source -> raw ring -> real-time stage
# (corrector) -> consumer rings; calibration reload, consumers (EuRoC CSV, online Allan) and the statistics report.
imurt_add_component(NAME pipeline DEPS imurt::can_source imurt::can imurt::session imurt::transport imurt::lpbus imurt::rt imurt::ring imurt::core imurt::corrector imurt::calib_file
                    imurt::allan Threads::Threads)
