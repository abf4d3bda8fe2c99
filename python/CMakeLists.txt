# The `labial` Python module (pybind11): the library's API for Debian's python3, numpy arrays in
# and out. Built in build/<preset>/python/ (importable with PYTHONPATH pointing there), installed
# into the dist-packages folder that LABIAL_PYTHON reads. Tests: python/tests/ (pytest, CTest).
set(LABIAL_PYTHON "/usr/bin/python3" CACHE FILEPATH "The Python interpreter the module is built for")
set(Python_EXECUTABLE "${LABIAL_PYTHON}")
find_package(Python 3.11 COMPONENTS Interpreter Development.Module NumPy)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "labial Python module: not built (needs pybind11-dev, python3-dev and python3-numpy for ${LABIAL_PYTHON})")
  return()
endif()

pybind11_add_module(labial_python MODULE NO_EXTRAS
  module.cc
  bindings.h
  arrays.h
  refset_handle.h
  logging_bridge.h logging_bridge.cc
  phonetics_bindings.cc
  refset_bindings.cc
  synthesis_bindings.cc
  numerics_bindings.cc
  tracks_bindings.cc
  jobs_bindings.cc)
# NO_EXTRAS: no link-time optimisation (a long serial link for nothing: the work is in the static
# libraries); the symbols stay hidden all the same.
set_target_properties(labial_python PROPERTIES
  OUTPUT_NAME labial
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(labial_python PRIVATE labial_pipeline labial_synthesis labial_training
  labial_core)
# The static libraries' symbols stay inside the module: calls between them bind locally, as in the
# executables, instead of through the PLT (interposable exported symbols).
target_link_options(labial_python PRIVATE -Wl,--exclude-libs,ALL -Wl,-Bsymbolic)
labial_set_warnings(labial_python)
# The type stubs beside the module, for editors.
configure_file(labial.pyi "${CMAKE_CURRENT_BINARY_DIR}/labial.pyi" COPYONLY)

# Where LABIAL_PYTHON looks for packages under the install prefix: lib/python3.11/dist-packages on
# Debian (/usr/local/lib/python3.11/dist-packages is on its sys.path), else site-packages.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import sys, sysconfig; v = 'python%d.%d' % sys.version_info[:2]; print('lib/' + v + '/dist-packages' if any(p.endswith('dist-packages') for p in sys.path) else sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': '', 'base': ''}).lstrip('/'))"
  OUTPUT_VARIABLE LABIAL_PYTHON_SITE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
set(LABIAL_PYTHON_INSTALL_DIR "${LABIAL_PYTHON_SITE_DIR}" CACHE STRING
  "Install folder of the Python module, relative to the prefix")
install(TARGETS labial_python LIBRARY DESTINATION "${LABIAL_PYTHON_INSTALL_DIR}")
install(FILES labial.pyi DESTINATION "${LABIAL_PYTHON_INSTALL_DIR}")

if(LABIAL_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests"
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set(python_env
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
    "LABIAL_CLI=$<TARGET_FILE:labial>"
    "LABIAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "LABIAL_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "LABIAL_PYTHON_INSTALL_DIR=${LABIAL_PYTHON_INSTALL_DIR}"
    "LABIAL_SHARED_DATA_DIR=${LABIAL_SHARED_DATA_DIR}"
    "MPLBACKEND=Agg")
  # A sanitised build: the interpreter itself is not, so the runtime is preloaded.
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
      OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND python_env "LD_PRELOAD=${asan_runtime}" "ASAN_OPTIONS=detect_leaks=0")
  endif()
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT "${python_env}" TIMEOUT 900
    LABELS python)
endif()
