# labial_pipeline: the main job (`labial run`): every stage joined, resumable per item, shardable.
labial_add_library(NAME labial_pipeline
  SRCS
    lip_animation.h lip_animation.cc
    audio_mux.h audio_mux.cc
    report.h report.cc
    run.h run.cc
    corpus_jobs.h corpus_jobs.cc
    run_report.h run_report.cc
    stamp.h stamp.cc
  PUBLIC_LINK_LIBS labial_core labial_tracking labial_params labial_training labial_synthesis
  PRIVATE_LINK_LIBS labial_plot labial_faces nlohmann_json::nlohmann_json labial::opencv
    PkgConfig::FFMPEG)

labial_add_test(NAME pipeline_tests
  SRCS
    report_test.cc
    run_test.cc
    stamp_test.cc
    lip_animation_test.cc
  LINK_LIBS labial_pipeline PkgConfig::FFMPEG)
