# The aofield executable: thin subcommands over the libraries.
add_executable(aofield main.cpp cli_util.cpp bake_command.cpp gbuffer_command.cpp apply_command.cpp
  truth_command.cpp compare_command.cpp report_command.cpp serve_command.cpp)
target_link_libraries(aofield PRIVATE aofield_bake aofield_gbuffer aofield_apply aofield_measure aofield_report aofield_server aofield_spu CLI11::CLI11)
