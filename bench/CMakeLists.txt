# Benchmarks (STYLE.md, Benchmarks): Google Benchmark programs, peers run in the
# same process. ITK is found in cmake/Dependencies.cmake only when MRNAV_BUILD_BENCH is ON.

add_executable(dicom_read_bench dicom_read_bench.cpp)
target_include_directories(dicom_read_bench PRIVATE ${PROJECT_SOURCE_DIR})
# ITK's headers are not ours: system includes keep our warnings about our code.
target_include_directories(dicom_read_bench SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(dicom_read_bench PRIVATE mrnav::mri mrnav::core benchmark::benchmark ${ITK_LIBRARIES})
mrnav_warnings(dicom_read_bench)

add_executable(bloch_engine_bench bloch_engine_bench.cpp)
target_include_directories(bloch_engine_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bloch_engine_bench PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bloch_engine_bench PRIVATE mrnav::sim)
mrnav_warnings(bloch_engine_bench)

# mrnav register end to end beside OpenCV SIFT+RANSAC and elastix (when installed).
add_executable(register_bench register_bench.cpp)
target_include_directories(register_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(register_bench PRIVATE mrnav::register mrnav::core)
mrnav_warnings(register_bench)

# Capsule localisation against ITK's EM, connected components and label shape statistics.
add_executable(localize_bench localize_bench.cpp)
target_include_directories(localize_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(localize_bench SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(localize_bench PRIVATE mrnav::mri mrnav::classify mrnav::core benchmark::benchmark ${ITK_LIBRARIES})
mrnav_warnings(localize_bench)

# The fast artifact model: frames per second, cold and cached, beside the exact engine.
add_executable(fast_model_bench fast_model_bench.cpp)
target_include_directories(fast_model_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fast_model_bench PRIVATE mrnav::sim)
mrnav_warnings(fast_model_bench)

# mrnav simulate on the thesis parcours: realtime factor, lap, path and localisation error.
add_executable(navigation_bench navigation_bench.cpp)
target_include_directories(navigation_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(navigation_bench PRIVATE MRNAV_BINARY="$<TARGET_FILE:mrnav>")
target_link_libraries(navigation_bench PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(navigation_bench mrnav)
mrnav_warnings(navigation_bench)

# Issue 9: features per second per detector / descriptor (peer: OpenCV SIFT), the study on 5 synthetic pairs.
add_executable(register_features_bench register_features_bench.cpp)
target_include_directories(register_features_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(register_features_bench PRIVATE mrnav::register mrnav::core)
mrnav_warnings(register_features_bench)

# Issue 10: the cnt-sem preset per 1024 x 768 SEM frame beside OpenCV blur + threshold + components + moments.
add_executable(cnt_sem_bench cnt_sem_bench.cpp)
target_include_directories(cnt_sem_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(cnt_sem_bench PRIVATE mrnav::classify mrnav::core)
mrnav_warnings(cnt_sem_bench)
# Issue 7: ACQUIRE -> 256x256 frame round trips, IgtlScanner <-> ScannerServer beside a raw TCP ping-pong of the same bytes.
add_executable(igtl_roundtrip_bench igtl_roundtrip_bench.cpp)
target_include_directories(igtl_roundtrip_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(igtl_roundtrip_bench PRIVATE mrnav::control mrnav::core benchmark::benchmark)
mrnav_warnings(igtl_roundtrip_bench)
# Issue 10: the oocyte quality check (oocyte-om + tracking) in frames/s beside OpenCV MOG2 + contours + ml::SVM.
add_executable(oocyte_om_bench oocyte_om_bench.cpp)
target_include_directories(oocyte_om_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(oocyte_om_bench PRIVATE mrnav::classify mrnav::core mrnav::opencv_video)
mrnav_warnings(oocyte_om_bench)

# core/fft beside FFTW planned on the contiguous array.
add_executable(fft_bench fft_bench.cpp)
target_include_directories(fft_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fft_bench PRIVATE mrnav::core ${FFTW3_THREADS_LIBRARY} PkgConfig::FFTW3)
mrnav_warnings(fft_bench)

# Model-based localisation: the issue's static-series matrix (error in voxels) and the fit's frame time.
add_executable(model_localize_bench model_localize_bench.cpp)
target_include_directories(model_localize_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(model_localize_bench PRIVATE mrnav::sim)
mrnav_warnings(model_localize_bench)

# Off-resonance-selective projections of the parcours capsule: fit error and time per projection.
add_executable(projection_localize_bench projection_localize_bench.cpp)
target_include_directories(projection_localize_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(projection_localize_bench PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(projection_localize_bench PRIVATE mrnav::sim)
mrnav_warnings(projection_localize_bench)

# Issue 20: the time-optimal lap's lower bound (route through the acceptance balls, the steady speed
# the duty budget allows) beside the loop's lap.
add_executable(lap_bound_bench lap_bound_bench.cpp)
target_include_directories(lap_bound_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(lap_bound_bench PRIVATE MRNAV_BINARY="$<TARGET_FILE:mrnav>" MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(lap_bound_bench PRIVATE mrnav::sim mrnav::control)
add_dependencies(lap_bound_bench mrnav)
mrnav_warnings(lap_bound_bench)
