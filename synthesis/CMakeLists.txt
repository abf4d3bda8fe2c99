# labial_synthesis: timed phonemes -> reference sigmoids (retrieved or completed) -> temporal and
# amplitude adaptation -> spline -> trajectories; evaluation against measured tracks and a
# Cohen & Massaro baseline. See DESIGN.md.
labial_add_library(NAME labial_synthesis
  SRCS
    amplitude_adaptation.h amplitude_adaptation.cc
  PUBLIC_LINK_LIBS labial_core
  PRIVATE_LINK_LIBS NLopt::nlopt)

labial_add_test(NAME synthesis_tests
  SRCS
    amplitude_adaptation_test.cc
  LINK_LIBS labial_synthesis)
