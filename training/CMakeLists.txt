# training: per-phoneme statistics, isolated-vowel references, the constraint table, the relevant
# transitions, sigmoids fitted with Ceres (PRIVATE), the speaker's reference set in HDF5.
labial_add_library(NAME labial_training
  SRCS
    reference_set.h reference_set.cc
    sigmoid_cost.h
    sigmoid_fit.h sigmoid_fit.cc
    training.h training.cc
    training_items.h training_items.cc
  PUBLIC_LINK_LIBS labial_core labial_params
  PRIVATE_LINK_LIBS Ceres::ceres fmt::fmt)

labial_add_test(NAME training_tests
  SRCS
    real_data_test.cc
    reference_set_test.cc
    sigmoid_fit_test.cc
    training_test.cc
  LINK_LIBS labial_training Ceres::ceres fmt::fmt)

# Anticipation strategies through the whole path: simulated markers -> params -> training.
labial_add_test(NAME training_strategy_tests
  SRCS
    strategy_test.cc
  LINK_LIBS labial_training labial_simulator)
