# Compiler warnings for the project's own targets (never for third-party headers: imported targets
# are included as SYSTEM).
function(labial_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  # GCC 12 at -O3 reports -Wrestrict inside libstdc++'s std::string concatenation, a false
  # positive (GCC bug 105329) that would fail every release build with -Werror.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(LABIAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# labial_add_library(NAME labial_params SRCS a.h a.cc PUBLIC_LINK_LIBS ... PRIVATE_LINK_LIBS ...)
# One library per stage folder; includes are rooted at the project ("params/spline.h").
function(labial_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK_LIBS;PRIVATE_LINK_LIBS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_PUBLIC_LINK_LIBS} PRIVATE ${ARG_PRIVATE_LINK_LIBS})
  set_target_properties(${ARG_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  labial_set_warnings(${ARG_NAME})
endfunction()

# labial_add_test(NAME params_tests SRCS spline_test.cc ... LINK_LIBS labial_params)
# A GoogleTest executable whose tests CTest discovers when it runs them.
function(labial_add_test)
  if(NOT LABIAL_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SRCS;LINK_LIBS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LINK_LIBS} labial_testing GTest::gtest GTest::gmock GTest::gtest_main)
  labial_set_warnings(${ARG_NAME})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${ARG_NAME} DISCOVERY_MODE PRE_TEST
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()

# labial_add_fuzzer(NAME fuzz_textgrid SRCS textgrid_fuzzer.cc LINK_LIBS labial_core)
# A libFuzzer target, built only with -DLABIAL_FUZZ=ON under clang (preset `fuzz`).
function(labial_add_fuzzer)
  if(NOT LABIAL_FUZZ)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SRCS;LINK_LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LINK_LIBS})
  target_compile_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
endfunction()
