# labial_synthesis: timed phonemes -> reference sigmoids (retrieved or completed) -> temporal and
# amplitude adaptation -> spline -> trajectories; evaluation against measured tracks and a
# Cohen & Massaro baseline. See docs/architecture.md.
labial_add_library(NAME labial_synthesis
  SRCS
    amplitude_adaptation.h amplitude_adaptation.cc
    pchip.h pchip.cc
    lip_contact.h lip_contact.cc
    synthesizer.h synthesizer.cc
    incremental.h incremental.cc
    live_stream.h live_stream.cc
    trajectory_io.h trajectory_io.cc
    metrics.h metrics.cc
    cohen_massaro.h cohen_massaro.cc
    evaluation.h evaluation.cc
    model_selection.h model_selection.cc
    window_model.h window_model.cc
    model_choice.h model_choice.cc
  PUBLIC_LINK_LIBS labial_training labial_core
  PRIVATE_LINK_LIBS labial_plot NLopt::nlopt Ceres::ceres fmt::fmt nlohmann_json::nlohmann_json)

labial_add_test(NAME synthesis_tests
  SRCS
    amplitude_adaptation_test.cc
    cohen_massaro_test.cc
    synthesizer_test.cc
    incremental_test.cc
    live_stream_test.cc
    speech_sync_test.cc
    sppas_test.cc
    evaluation_test.cc
    model_selection_test.cc
    window_model_test.cc
    testing/synthetic_speaker.h testing/synthetic_speaker.cc
  LINK_LIBS labial_synthesis labial_training nlohmann_json::nlohmann_json fmt::fmt)

# `labial evaluate` run as a user runs it (skipped when the labial program is not built).
labial_add_test(NAME synthesis_command_tests
  SRCS
    evaluate_command_test.cc
  LINK_LIBS labial_core nlohmann_json::nlohmann_json)

# `labial synth --audio/--video` and `labial live` run as a user runs them (skipped when the
# labial program is not built); libavformat reads the video back.
labial_add_test(NAME speech_live_command_tests
  SRCS
    speech_live_command_test.cc
  LINK_LIBS labial_core nlohmann_json::nlohmann_json PkgConfig::FFMPEG)
