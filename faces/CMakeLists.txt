# labial_faces: exports of synthesised trajectories for talking-head tools: ARKit blendshapes (Live
# Link Face CSV), MPEG-4 FAP 2.1, Rhubarb Lip Sync cues, binary glTF 2.0 with morph targets. Each
# mapping from mm to a format is data (data/faces/*.yaml, documented in data/faces/README.md).
labial_add_library(NAME labial_faces
  SRCS
    face_map.h face_map.cc
    arkit.h arkit.cc
    fap.h fap.cc
    rhubarb.h rhubarb.cc
    lip_mesh.h lip_mesh.cc
    gltf.h gltf.cc
    mesh_stills.h mesh_stills.cc
    export.h export.cc
  PUBLIC_LINK_LIBS labial_synthesis labial_training labial_core
  PRIVATE_LINK_LIBS yaml-cpp fmt::fmt nlohmann_json::nlohmann_json labial::opencv)

labial_add_test(NAME faces_tests
  SRCS
    faces_test.cc
    testing/format_readers.h testing/format_readers.cc
    ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.h
    ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.cc
  LINK_LIBS labial_faces labial_synthesis labial_training nlohmann_json::nlohmann_json fmt::fmt)

# `labial synth --format` run as a user runs it (skipped when the labial program is not built).
labial_add_test(NAME faces_command_tests
  SRCS
    synth_format_command_test.cc
    testing/format_readers.h testing/format_readers.cc
    ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.h
    ${PROJECT_SOURCE_DIR}/synthesis/testing/synthetic_speaker.cc
  LINK_LIBS labial_training labial_core nlohmann_json::nlohmann_json fmt::fmt)
