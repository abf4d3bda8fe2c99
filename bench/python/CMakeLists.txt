# bench/python: a Python loop synthesising 1,000 sentences through the `labial` module against the
# same loop in C++ (this program, which runs both, alternating); prints both CPU times and the
# ratio. Goal: Python at most 1.2x C++. Run:
#   build/<dir>/bench/python/python_bench [--sentences N] [--rounds R]
if(NOT TARGET labial_python)
  return()
endif()
add_executable(python_bench python_bench.cc
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.h
  ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.cc)
target_link_libraries(python_bench PRIVATE labial_synthesis labial_training)
target_compile_definitions(python_bench PRIVATE
  LABIAL_PYTHON_EXECUTABLE="${LABIAL_PYTHON}"
  LABIAL_PYTHON_MODULE_DIR="$<TARGET_FILE_DIR:labial_python>"
  LABIAL_PYTHON_LOOP="${CMAKE_CURRENT_SOURCE_DIR}/synthesis_loop.py")
add_dependencies(python_bench labial_python)
labial_set_warnings(python_bench)
