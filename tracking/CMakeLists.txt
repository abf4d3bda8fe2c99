# tracking: 2D marker detection, stereo / N-view correspondence and triangulation, 3D tracks with
# stable identities, head-motion removal, and the per-item capture pipeline. See docs/architecture.md.
labial_add_library(NAME labial_tracking
  SRCS
    assignment.h assignment.cc
    capture_pipeline.h capture_pipeline.cc
    correspondence.h correspondence.cc
    head_motion.h head_motion.cc
    marker_tracker.h marker_tracker.cc
    reidentification.h reidentification.cc
    rigid.h rigid.cc
    detection.h detection.cc
    triangulation.h triangulation.cc
  PUBLIC_LINK_LIBS labial_capture labial_core labial::opencv Eigen3::Eigen
  PRIVATE_LINK_LIBS)

# Eigen's fixed-size algebra runs ~100x slower unoptimised: the per-frame geometry is optimised in
# Debug builds too (debug information is kept), so that tests on real recordings (gait9.tdf: 1,686
# frames x 7 cameras) take seconds, not minutes.
# gait9_test.cc too: the linker keeps the first copy of each Eigen inline function it meets, and
# the test's objects come first on the link line, so an unoptimised test would slow them all.
set_source_files_properties(correspondence.cc triangulation.cc marker_tracker.cc assignment.cc
  detection.cc rigid.cc gait9_test.cc PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")

labial_add_test(NAME tracking_tests
  SRCS
    capture_pipeline_test.cc
    detection_test.cc
    gait9_test.cc
    marker_tracker_test.cc
    triangulation_test.cc
  LINK_LIBS labial_tracking)

# The simulator's rendered corpus through capture, against its ground truth (test-only links: the
# simulator stands beside the stages, params sits above tracking).
labial_add_test(NAME tracking_simulated_tests
  SRCS simulated_capture_test.cc simulated_capture_eval.h
  LINK_LIBS labial_tracking labial_params labial_simulator)
