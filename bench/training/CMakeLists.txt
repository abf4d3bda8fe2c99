# bench/training: training on the simulator's paper corpus as `labial train` does it (model
# selection included; goal under 10 s), with
# scipy.optimize.curve_fit of the same transitions run side by side. Run:
#   build/<dir>/bench/training/training_bench [--corpus DIR]
add_executable(training_bench training_bench.cc)
target_link_libraries(training_bench PRIVATE labial_synthesis labial_training labial_simulator labial_core)
labial_set_warnings(training_bench)
