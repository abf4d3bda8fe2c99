# core/annotation: time-aligned annotations (Praat TextGrid, HTK .lab, MBROLA .pho, JSON), part of
# labial_core.
target_sources(labial_core PRIVATE
  annotation.h annotation.cc
  internal.h
  text_encoding.cc
  textgrid.cc
  lab_pho.cc
  json_format.cc)
target_link_libraries(labial_core PRIVATE nlohmann_json::nlohmann_json)

labial_add_test(NAME annotation_tests
  SRCS
    textgrid_test.cc
    formats_test.cc
  LINK_LIBS labial_core)

# End-to-end tests of `labial annotation` and `labial phonemize`: they run the built program.
labial_add_test(NAME annotation_cli_tests
  SRCS annotation_cli_test.cc
  LINK_LIBS labial_core)
if(TARGET annotation_cli_tests)
  add_dependencies(annotation_cli_tests labial)
endif()
add_subdirectory(fuzz)
