# libFuzzer targets, one per annotation parser (built only with the `fuzz` preset):
#   cmake --preset fuzz -B build/fuzz && cmake --build build/fuzz --target fuzz_textgrid
#   build/fuzz/core/annotation/fuzz/fuzz_textgrid -max_total_time=60 CORPUS_DIR
labial_add_fuzzer(NAME fuzz_textgrid SRCS textgrid_fuzzer.cc fuzz_check.h LINK_LIBS labial_core)
labial_add_fuzzer(NAME fuzz_lab SRCS lab_fuzzer.cc fuzz_check.h LINK_LIBS labial_core)
labial_add_fuzzer(NAME fuzz_pho SRCS pho_fuzzer.cc fuzz_check.h LINK_LIBS labial_core)
labial_add_fuzzer(NAME fuzz_json SRCS json_fuzzer.cc fuzz_check.h LINK_LIBS labial_core)
