# The pipeline with the corrector on the driver thread (threads: run under TSan too).
imurt_add_test(NAME unit_pipeline SOURCES pipeline_test.cpp LIBS imurt::pipeline LABELS unit threaded)
