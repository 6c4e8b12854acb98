# driver/pipeline: session -> raw ring -> real-time loop (float corrector) -> consumer rings; CSV output; signals.
imurt_add_component(NAME pipeline DEPS imurt::io imurt::rt imurt::ring imurt::corrector)
