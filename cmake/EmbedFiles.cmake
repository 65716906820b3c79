# aofield_embed_files(TARGET NAMESPACE FILES...): compiles the files' bytes into TARGET as
# a table { name, text } reachable through the generated header "<TARGET>_embedded.h".
# The files are read at build time (a change to a shader rebuilds the table).
function(aofield_embed_files target)
  set(out_cpp ${CMAKE_CURRENT_BINARY_DIR}/${target}_embedded.cpp)
  set(inputs)
  foreach(f ${ARGN})
    get_filename_component(abs ${f} ABSOLUTE)
    list(APPEND inputs ${abs})
  endforeach()
  string(REPLACE ";" "|" inputs_arg "${inputs}")
  add_custom_command(
    OUTPUT ${out_cpp}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out_cpp} "-DINPUTS=${inputs_arg}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFilesScript.cmake
    DEPENDS ${inputs} ${PROJECT_SOURCE_DIR}/cmake/EmbedFilesScript.cmake
    COMMENT "Embedding ${target} sources"
    VERBATIM)
  target_sources(${target} PRIVATE ${out_cpp})
endfunction()
