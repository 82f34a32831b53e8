include(GoogleTest)

# Where the real files of others live (../shared/data beside the checkout);
# tests skip with the reason when it is absent.
set(MRNAV_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "shared test data folder")

add_library(mrnav_testing STATIC testing/test_paths.cpp)
target_include_directories(mrnav_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(mrnav_testing PRIVATE
  MRNAV_SHARED_DATA_DIR="${MRNAV_SHARED_DATA_DIR}"
  MRNAV_BINARY_PATH="$<TARGET_FILE:mrnav>")
target_link_libraries(mrnav_testing PUBLIC GTest::gtest mrnav::core)
mrnav_warnings(mrnav_testing)

# mrnav_test(NAME LABEL label SOURCES ... LINKS ...): one test binary; each
# GoogleTest case becomes a ctest test carrying the label (unit|physics|golden|e2e).
function(mrnav_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LINKS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE mrnav_testing GTest::gtest_main ${ARG_LINKS})
  mrnav_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS ${ARG_LABEL}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

add_subdirectory(core)
add_subdirectory(mri)
add_subdirectory(sim)
add_subdirectory(register)
add_subdirectory(classify)
add_subdirectory(fuzz)
add_subdirectory(tools)
add_subdirectory(e2e)
add_subdirectory(control)
add_subdirectory(runs)
