# plot: labial_plot, line plots with phone labels to PNG (OpenCV drawing).
labial_add_library(NAME labial_plot
  SRCS plot.h plot.cc
  PUBLIC_LINK_LIBS labial_core Eigen3::Eigen
  PRIVATE_LINK_LIBS labial::opencv)

labial_add_test(NAME plot_tests
  SRCS plot_test.cc
  LINK_LIBS labial_plot labial::opencv)
