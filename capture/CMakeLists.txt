# capture (docs/architecture.md): stereo calibration, stereo recordings, mocap file formats.
labial_add_library(NAME labial_capture
  SRCS calibration.h calibration.cc c3d.h c3d.cc trc.h trc.cc tdf.h tdf.cc recording.h recording.cc
  PUBLIC_LINK_LIBS labial_core labial::opencv Eigen3::Eigen
  PRIVATE_LINK_LIBS fmt::fmt spdlog::spdlog)

labial_add_test(NAME capture_tests
  SRCS calibration_test.cc c3d_test.cc trc_test.cc tdf_test.cc recording_test.cc
  LINK_LIBS labial_capture)
# Video files through FFmpeg directly (libavcodec decodes straight to grey; sliced FFV1 writing).
target_sources(labial_capture PRIVATE video.h video.cc)
target_link_libraries(labial_capture PRIVATE PkgConfig::FFMPEG)
if(TARGET capture_tests)
  target_sources(capture_tests PRIVATE video_test.cc)
endif()

# End-to-end tests of the capture commands (skip when the labial program is not built).
labial_add_test(NAME capture_command_tests
  SRCS capture_command_test.cc
  LINK_LIBS labial_capture)

# libFuzzer targets of the mocap readers (preset fuzz only).
labial_add_fuzzer(NAME fuzz_c3d SRCS c3d_fuzzer.cc fuzz_check.h LINK_LIBS labial_capture)
labial_add_fuzzer(NAME fuzz_trc SRCS trc_fuzzer.cc fuzz_check.h LINK_LIBS labial_capture)
labial_add_fuzzer(NAME fuzz_tdf SRCS tdf_fuzzer.cc fuzz_check.h LINK_LIBS labial_capture)

# The TDF camera model (undistortion by fixed-point iteration, Eigen) runs per 2D centroid: it is
# optimised in Debug builds too, so that tests on gait9.tdf (~30,000 centroids) take seconds.
set_source_files_properties(tdf.cc PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
