# mrnav_embed_text(FILE src OUTPUT out.cpp NAMESPACE ns FUNCTION fn): generates out.cpp in the
# current binary folder defining `std::string_view ns::fn()`, the text of src (a built-in model
# or scenario), and reconfigures when src changes. Declare fn in a header of the module.
function(mrnav_embed_text)
  cmake_parse_arguments(ARG "" "FILE;OUTPUT;NAMESPACE;FUNCTION" "" ${ARGN})
  if(NOT EXISTS ${ARG_FILE})
    message(FATAL_ERROR "mrnav_embed_text: ${ARG_FILE} does not exist")
  endif()
  file(READ ${ARG_FILE} MRNAV_EMBEDDED_TEXT)
  string(FIND "${MRNAV_EMBEDDED_TEXT}" ")mrnav_text\"" delimiter_at)
  if(NOT delimiter_at EQUAL -1)
    message(FATAL_ERROR "mrnav_embed_text: ${ARG_FILE} contains the raw-string delimiter")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ARG_FILE})
  file(RELATIVE_PATH MRNAV_EMBEDDED_SOURCE ${PROJECT_SOURCE_DIR} ${ARG_FILE})
  set(MRNAV_EMBEDDED_NAMESPACE ${ARG_NAMESPACE})
  set(MRNAV_EMBEDDED_FUNCTION ${ARG_FUNCTION})
  configure_file(${PROJECT_SOURCE_DIR}/cmake/embedded_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/${ARG_OUTPUT} @ONLY)
endfunction()
