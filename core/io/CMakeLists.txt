# core/io: adds its sources to labial_core with target_sources(labial_core PRIVATE ...) and its own tests.
# HDF5, yaml-cpp and OpenSSL stay PRIVATE: no public header includes them.
target_sources(labial_core PRIVATE
  hdf5.h hdf5.cc
  fingerprint.h fingerprint.cc
  sha256.h sha256.cc
  track_file.h track_file.cc
  manifest.h manifest.cc)
target_link_libraries(labial_core PRIVATE labial::hdf5 OpenSSL::Crypto yaml-cpp)

labial_add_test(NAME core_io_tests
  SRCS
    fingerprint_test.cc
    hdf5_test.cc
    sha256_test.cc
    track_file_test.cc
    manifest_test.cc
  LINK_LIBS labial_core)

# libFuzzer target for the manifest parser (preset `fuzz` only).
labial_add_fuzzer(NAME fuzz_manifest
  SRCS fuzz/manifest_fuzzer.cc
  LINK_LIBS labial_core)
