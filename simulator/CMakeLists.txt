# simulator: the synthetic speaker and recording session (DESIGN.md). Beside the stages: depends
# only on labial_core, labial_plot and OpenCV, never on capture/tracking/params/training/synthesis.
labial_add_library(NAME labial_simulator
  SRCS
    random.h
    speaker.h speaker.cc
    articulation.h articulation.cc
  PUBLIC_LINK_LIBS labial_core
  PRIVATE_LINK_LIBS yaml-cpp fmt::fmt)

labial_add_test(NAME simulator_tests
  SRCS
    articulation_test.cc
  LINK_LIBS labial_simulator)
