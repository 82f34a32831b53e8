# Benchmarks (STYLE.md, Benchmarks): Google Benchmark programs, peers run in the
# same process. ITK is found in cmake/Dependencies.cmake only when MRNAV_BUILD_BENCH is ON.

add_executable(dicom_read_bench dicom_read_bench.cpp)
target_include_directories(dicom_read_bench PRIVATE ${PROJECT_SOURCE_DIR})
# ITK's headers are not ours: system includes keep our warnings about our code.
target_include_directories(dicom_read_bench SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(dicom_read_bench PRIVATE mrnav::mri mrnav::core benchmark::benchmark ${ITK_LIBRARIES})
mrnav_warnings(dicom_read_bench)

# Capsule localisation against ITK's EM, connected components and label shape statistics.
add_executable(localize_bench localize_bench.cpp)
target_include_directories(localize_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(localize_bench SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(localize_bench PRIVATE mrnav::mri mrnav::classify mrnav::core benchmark::benchmark ${ITK_LIBRARIES})
mrnav_warnings(localize_bench)
