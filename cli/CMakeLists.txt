# The `labial` program. Command sources are compiled into the executable itself so that their
# LABIAL_REGISTER_COMMAND registrations are always linked in. One *_command.cc per subcommand
# family; each section below belongs to one stage.
add_executable(labial
  main.cc
  command.h command.cc
)
# foundation: phonemize, annotation
target_sources(labial PRIVATE phonetics_command.cc)
# foundation: manifest
target_sources(labial PRIVATE manifest_command.cc)
# simulator: simulate
target_sources(labial PRIVATE simulate_command.cc)
target_link_libraries(labial PRIVATE labial_simulator)
# capture: calibrate, import tdf|c3d|trc, export
target_sources(labial PRIVATE capture_command.cc)
target_link_libraries(labial PRIVATE labial_capture)
# tracking: capture
target_sources(labial PRIVATE track_command.cc)
target_link_libraries(labial PRIVATE labial_tracking)
# params: import ema, params, smooth
target_sources(labial PRIVATE params_command.cc)
target_link_libraries(labial PRIVATE labial_params labial_plot)
# training: train, refset
target_sources(labial PRIVATE train_command.cc)
target_link_libraries(labial PRIVATE labial_training)
# synthesis: synth, evaluate
target_sources(labial PRIVATE evaluate_command.cc)
target_sources(labial PRIVATE synth_command.cc)
target_sources(labial PRIVATE live_command.cc)
target_link_libraries(labial PRIVATE labial_synthesis labial_plot)
target_link_libraries(labial PRIVATE labial_faces)  # synth --format
# the main job: run, demo, merge
target_sources(labial PRIVATE run_command.cc)
target_link_libraries(labial PRIVATE labial_pipeline labial_simulator)
target_link_libraries(labial PRIVATE labial_core CLI11::CLI11)
labial_set_warnings(labial)
install(TARGETS labial RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The command-line convention (cli_convention_test.cc) checked over the whole app: the test is
# built from the program's own sources, whatever any stage adds to `labial` (main.cc aside), with
# its links.
labial_add_test(NAME cli_tests
  SRCS cli_convention_test.cc
  LINK_LIBS $<TARGET_PROPERTY:labial,LINK_LIBRARIES>)
if(TARGET cli_tests)
  target_sources(cli_tests PRIVATE $<FILTER:$<TARGET_PROPERTY:labial,SOURCES>,EXCLUDE,main\\.cc$>)
endif()
