add_executable(mrnav main.cpp cmd_demo.cpp cmd_dicom.cpp cmd_scan.cpp series_report.cpp)
target_include_directories(mrnav PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mrnav PRIVATE mrnav::sim mrnav::mri mrnav::core CLI11::CLI11)
mrnav_warnings(mrnav)
