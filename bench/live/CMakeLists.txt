# bench/live: `labial live` as a user runs it, phones paced on its stdin: the wall latency from a
# phone's arrival to the frames it makes due (provisional) or final, and the CPU per frame of the
# live protocol in process, beside the offline synthesis of the same phones. Run:
#   build/<dir>/bench/live/live_bench [--refset speaker.h5] [--speedup 4] [--labial PATH]
#     [--paragraphs N]
add_executable(live_bench live_bench.cc
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.h
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.cc)
target_link_libraries(live_bench PRIVATE labial_synthesis labial_training labial_core
  nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
target_compile_definitions(live_bench PRIVATE LABIAL_PROGRAM_PATH="$<TARGET_FILE:labial>")
add_dependencies(live_bench labial)
labial_set_warnings(live_bench)
