# Every external dependency, found once, from Debian 12's -dev packages (scripts/packages.txt).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d videoio)
find_package(Ceres 2.1 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# libespeak-ng ships no CMake or pkg-config file on Debian 12.
find_path(ESPEAK_NG_INCLUDE_DIR espeak-ng/speak_lib.h REQUIRED)
find_library(ESPEAK_NG_LIBRARY espeak-ng REQUIRED)
add_library(labial::espeak_ng UNKNOWN IMPORTED)
set_target_properties(labial::espeak_ng PROPERTIES
  IMPORTED_LOCATION "${ESPEAK_NG_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${ESPEAK_NG_INCLUDE_DIR}")

add_library(labial::hdf5 INTERFACE IMPORTED)
target_include_directories(labial::hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(labial::hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(labial::hdf5 INTERFACE ${HDF5_DEFINITIONS})

add_library(labial::opencv INTERFACE IMPORTED)
target_include_directories(labial::opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(labial::opencv INTERFACE ${OpenCV_LIBS})

if(LABIAL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(LABIAL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# FFmpeg (Debian libavcodec-dev libavformat-dev libavutil-dev libswscale-dev): capture/video.cc
# decodes recordings straight to the grey plane, with frame and slice threads.
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale)

# libsndfile (Debian libsndfile1-dev): core/phonetics/speech_audio.cc writes espeak-ng's speech
# as WAV.
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
