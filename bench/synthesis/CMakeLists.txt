# bench/synthesis: synthesis of a 3 s sentence on one core, labial against the Cohen & Massaro
# baseline's prediction in the same run (Google Benchmark); prints the ratio. Run:
#   build/<dir>/bench/synthesis/synthesis_bench [--manifest M --refset speaker.h5]
add_executable(synthesis_bench synthesis_bench.cc
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.h
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.cc)
target_link_libraries(synthesis_bench PRIVATE labial_synthesis labial_training benchmark::benchmark)
labial_set_warnings(synthesis_bench)
