# The `labial` program. Command sources are compiled into the executable itself so that their
# LABIAL_REGISTER_COMMAND registrations are always linked in. One *_command.cc per subcommand
# family, in pipeline order.
add_executable(labial
  main.cc
  command.h command.cc
  # foundation (core)
  # simulator
  # capture and tracking
  # params
  # training
  # synthesis
  # the main job
)
target_link_libraries(labial PRIVATE labial_core CLI11::CLI11)
labial_set_warnings(labial)
install(TARGETS labial RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
