# simulator: the synthetic speaker and recording session (docs/architecture.md). Beside the stages: depends
# only on labial_core, labial_plot and OpenCV, never on capture/tracking/params/training/synthesis.
labial_add_library(NAME labial_simulator
  SRCS
    random.h
    speaker.h speaker.cc
    articulation.h articulation.cc
    ohman.h ohman.cc
    gestural.h gestural.cc
    corpus.h corpus.cc
    face.h face.cc
    rig.h rig.cc
    render.h render.cc
    simulate.h simulate.cc
    figures.h figures.cc
  PUBLIC_LINK_LIBS labial_core labial::opencv
  PRIVATE_LINK_LIBS labial_plot yaml-cpp fmt::fmt)

labial_add_test(NAME simulator_tests
  SRCS
    articulation_test.cc
    speaker_models_test.cc
    speaker_test.cc
    corpus_test.cc
    render_test.cc
    simulate_test.cc
    figures_test.cc
    praat_test.cc
  LINK_LIBS labial_simulator)
# Rendering is per-pixel Eigen arithmetic, some 50 times slower unoptimised: optimise the
# simulator even in Debug builds so that the tiny preset stays a seconds-long test fixture.
target_compile_options(labial_simulator PRIVATE $<$<CONFIG:Debug>:-O2>)
