# mrnav_module(NAME SOURCES ... LINKS ...): one library per module, named
# mrnav_<NAME> with the alias mrnav::<NAME>, including from the repository root.
function(mrnav_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  # GCC 12 at -O2/-O3 reports -Wrestrict inside libstdc++ for `"literal" + std::string`
  # (a false positive, GCC PR 105329/105651, fixed in GCC 13): silence only that one.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
endfunction()

function(mrnav_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS" ${ARGN})
  add_library(mrnav_${name} STATIC ${ARG_SOURCES})
  add_library(mrnav::${name} ALIAS mrnav_${name})
  target_include_directories(mrnav_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(mrnav_${name} ${ARG_LINKS})
  mrnav_warnings(mrnav_${name})
endfunction()
