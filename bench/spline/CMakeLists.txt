# bench/spline: smoothing spline + GCV at n = 1e3 .. 1e6 against scipy's make_smoothing_spline,
# run side by side in the same process run (`spline_bench`; build with the release preset).
add_executable(spline_bench spline_bench.cc)
target_link_libraries(spline_bench PRIVATE labial_core)
labial_set_warnings(spline_bench)
