add_executable(mrnav main.cpp cmd_demo.cpp cmd_dicom.cpp cmd_scan.cpp series_report.cpp)
target_sources(mrnav PRIVATE cmd_localize.cpp cmd_train.cpp training_report.cpp)
target_include_directories(mrnav PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mrnav PRIVATE mrnav::sim mrnav::mri mrnav::classify mrnav::core CLI11::CLI11)
mrnav_warnings(mrnav)
set_source_files_properties(main.cpp PROPERTIES COMPILE_DEFINITIONS "MRNAV_VERSION=\"${PROJECT_VERSION}\"")  # mrnav --version
# mrnav register (register/ module)
target_sources(mrnav PRIVATE cmd_register.cpp registration_report.cpp)
target_link_libraries(mrnav PRIVATE mrnav::register)
target_sources(mrnav PRIVATE cmd_register_learn_gloh.cpp cmd_register_study.cpp register_profile.cpp)
# mrnav simulate (issue 6): the closed loop wired to the simulated scanner; the parcours built in.
mrnav_embed_text(FILE ${PROJECT_SOURCE_DIR}/examples/scenarios/parcours.json OUTPUT default_scenario.cpp
                 NAMESPACE mrnav::tools FUNCTION default_scenario_text)
# The commands' file inputs that the fuzz targets and their corpus replay read too (issue 25): the
# scenario (the parcours built in) and classify's images and volumes.
add_library(mrnav_tools_inputs STATIC scenario.cpp classify_input.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_scenario.cpp)
add_library(mrnav::tools_inputs ALIAS mrnav_tools_inputs)
target_include_directories(mrnav_tools_inputs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mrnav_tools_inputs PUBLIC mrnav::control mrnav::sim mrnav::mri mrnav::classify mrnav::register mrnav::core
                      PRIVATE mrnav::opencv)
mrnav_warnings(mrnav_tools_inputs)
target_sources(mrnav PRIVATE cmd_simulate.cpp navigation_run.cpp navigation_report.cpp plot.cpp picture_orientation.cpp)
target_link_libraries(mrnav PRIVATE mrnav::tools_inputs mrnav::control PkgConfig::PLPLOT)
# mrnav scanner-emulator and mrnav navigate (issue 7): the loop over OpenIGTLink.
target_sources(mrnav PRIVATE cmd_scanner_emulator.cpp cmd_navigate.cpp stop_signal.cpp)
# mrnav classify (issue 10): presets and pipelines on images and volumes.
target_sources(mrnav PRIVATE cmd_classify.cpp classify_report.cpp classify_stream.cpp builtin_models.cpp record_table.cpp)
target_link_libraries(mrnav PRIVATE mrnav::opencv_video)  # classify_stream writes the annotated video
# mrnav dicom-receive (issue 7): the DICOM storage receiver.
target_sources(mrnav PRIVATE cmd_dicom_receive.cpp)
# mrnav sweep (issue 21): many runs on worker processes or MPI ranks (runs/).
target_sources(mrnav PRIVATE cmd_sweep.cpp sweep_report.cpp)
target_link_libraries(mrnav PRIVATE mrnav::runs)
