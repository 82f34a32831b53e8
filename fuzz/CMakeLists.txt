# libFuzzer targets (MRNAV_BUILD_FUZZ, off by default; CI does not build them). They need clang:
#   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
#         -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMRNAV_BUILD_FUZZ=ON -DMRNAV_BUILD_TESTS=OFF -DMRNAV_BUILD_BENCH=OFF
#   cmake --build build/fuzz --target igtl_decode_fuzzer make_igtl_corpus
# The codec's sources are compiled into the target itself, so that all of them carry the
# coverage instrumentation (the module libraries of that build do not).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MRNAV_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()
set(MRNAV_IGTL_FUZZ_SOURCES
  ${PROJECT_SOURCE_DIR}/control/igtl_message.cpp ${PROJECT_SOURCE_DIR}/control/igtl_types.cpp
  ${PROJECT_SOURCE_DIR}/control/igtl_connection.cpp ${PROJECT_SOURCE_DIR}/control/igtl_protocol.cpp
  ${PROJECT_SOURCE_DIR}/core/error.cpp ${PROJECT_SOURCE_DIR}/core/json.cpp ${PROJECT_SOURCE_DIR}/core/volume.cpp
  ${PROJECT_SOURCE_DIR}/mri/scanner.cpp ${PROJECT_SOURCE_DIR}/mri/projection.cpp ${PROJECT_SOURCE_DIR}/control/projection_tracking.cpp)

add_executable(igtl_decode_fuzzer igtl_decode_fuzzer.cpp ${MRNAV_IGTL_FUZZ_SOURCES})
target_include_directories(igtl_decode_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(igtl_decode_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(igtl_decode_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(igtl_decode_fuzzer PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)

add_executable(make_igtl_corpus make_igtl_corpus.cpp ${MRNAV_IGTL_FUZZ_SOURCES})
target_include_directories(make_igtl_corpus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(make_igtl_corpus PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)

# The file parsers (issue 25): scene JSON, Pulseq, Gwyddion, NanoScope, scenario JSON, pipeline JSON,
# DICOM, SEM TIFF, classify's images. One input header serves all of them, so each target compiles
# the parsers' own sources (instrumented, as above) and links the rest of mrnav (module libraries of
# this build, not instrumented) and OpenCV, DCMTK, libtiff.
set(MRNAV_FILE_FUZZ_SOURCES ${PROJECT_SOURCE_DIR}/core/error.cpp ${PROJECT_SOURCE_DIR}/core/json.cpp ${PROJECT_SOURCE_DIR}/core/log.cpp
    ${PROJECT_SOURCE_DIR}/sim/scene.cpp ${PROJECT_SOURCE_DIR}/sim/material.cpp ${PROJECT_SOURCE_DIR}/sim/shape.cpp
    ${PROJECT_SOURCE_DIR}/mri/pulseq_reader.cpp ${PROJECT_SOURCE_DIR}/mri/md5.cpp ${PROJECT_SOURCE_DIR}/mri/sequence.cpp
    ${PROJECT_SOURCE_DIR}/register/gwy_reader.cpp ${PROJECT_SOURCE_DIR}/register/nanoscope_reader.cpp
    ${PROJECT_SOURCE_DIR}/tools/scenario.cpp ${PROJECT_SOURCE_DIR}/control/navigator_config.cpp ${PROJECT_SOURCE_DIR}/sim/world.cpp
    ${PROJECT_SOURCE_DIR}/classify/pipeline.cpp ${PROJECT_SOURCE_DIR}/mri/dicom_frame.cpp ${PROJECT_SOURCE_DIR}/mri/dicom_series.cpp
    ${PROJECT_SOURCE_DIR}/register/sem_tiff_reader.cpp ${PROJECT_SOURCE_DIR}/register/tiff_tags.cpp
    ${PROJECT_SOURCE_DIR}/tools/classify_input.cpp ${PROJECT_SOURCE_DIR}/runs/sweep_plan.cpp)
add_library(mrnav_file_fuzz_parsers OBJECT ${MRNAV_FILE_FUZZ_SOURCES})
target_include_directories(mrnav_file_fuzz_parsers PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(mrnav_file_fuzz_parsers PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
target_link_libraries(mrnav_file_fuzz_parsers PRIVATE mrnav::tools_inputs mrnav::runs mrnav::opencv mrnav::dcmtk)
foreach(parser scene_json:kSceneJson pulseq:kPulseq gwy:kGwy nanoscope:kNanoscope scenario_json:kScenarioJson
               pipeline_json:kPipelineJson dicom:kDicom sem_tiff:kSemTiff classify_image:kClassifyImage sweep_json:kSweepJson)
  string(REPLACE ":" ";" name_kind ${parser})
  list(GET name_kind 0 name)
  list(GET name_kind 1 kind)
  add_executable(${name}_fuzzer file_parser_fuzzer.cpp $<TARGET_OBJECTS:mrnav_file_fuzz_parsers>)
  target_compile_definitions(${name}_fuzzer PRIVATE MRNAV_FUZZ_PARSER=${kind})
  target_include_directories(${name}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name}_fuzzer PRIVATE mrnav::tools_inputs mrnav::runs mrnav::opencv mrnav::dcmtk)
endforeach()
