# core/numerics: adds its sources to labial_core with target_sources(labial_core PRIVATE ...) and its own tests.
target_sources(labial_core PRIVATE
  smoothing_spline.h smoothing_spline.cc
  simplex_least_squares.h simplex_least_squares.cc)

labial_add_test(NAME numerics_tests
  SRCS
    smoothing_spline_test.cc
    simplex_least_squares_test.cc
  LINK_LIBS labial_core)
