# bench/accuracy: the accuracy matrix, speaker model (ta, ohman, gestural) x synthesis model,
# for seeds 1 and 2 and both anticipation strategies, from `labial simulate --preset paper
# --no-render`, `labial train` and `labial evaluate --split test` run as a user runs them (about
# a minute per run on the 2-core machine). Run:
#   build/<dir>/bench/accuracy/accuracy_bench [--models ..] [--seeds ..] [--work DIR] [--out M.md]
add_executable(accuracy_bench accuracy_bench.cc)
target_link_libraries(accuracy_bench PRIVATE labial_core fmt::fmt)
target_compile_definitions(accuracy_bench PRIVATE LABIAL_PROGRAM="$<TARGET_FILE:labial>")
add_dependencies(accuracy_bench labial)
labial_set_warnings(accuracy_bench)
