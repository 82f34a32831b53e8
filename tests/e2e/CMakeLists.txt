mrnav_test(e2e_cli_test LABEL e2e SOURCES cli_test.cpp)
add_dependencies(e2e_cli_test mrnav)
mrnav_test(e2e_scan_test LABEL e2e SOURCES scan_test.cpp LINKS mrnav::mri)
add_dependencies(e2e_scan_test mrnav)
mrnav_test(e2e_register_cli_test LABEL e2e SOURCES register_cli_test.cpp LINKS mrnav::register)
add_dependencies(e2e_register_cli_test mrnav)
mrnav_test(e2e_localize_cli_test LABEL e2e SOURCES localize_cli_test.cpp LINKS mrnav::mri)
add_dependencies(e2e_localize_cli_test mrnav)
mrnav_test(e2e_simulate_cli_test LABEL e2e SOURCES simulate_cli_test.cpp LINKS mrnav::mri)
target_compile_definitions(e2e_simulate_cli_test PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(e2e_simulate_cli_test mrnav)
mrnav_test(e2e_navigate_cli_test LABEL e2e SOURCES navigate_cli_test.cpp)
add_dependencies(e2e_navigate_cli_test mrnav)
mrnav_test(e2e_classify_cli_test LABEL e2e SOURCES classify_cli_test.cpp LINKS mrnav::mri mrnav::opencv_video)
# mrnav dicom-receive (issue 7): storescu (Debian dcmtk) and DCMTK's DcmSCU as peers.
mrnav_test(e2e_dicom_receive_cli_test LABEL e2e SOURCES dicom_receive_cli_test.cpp LINKS mrnav::mri mrnav::classify mrnav::dcmtk DCMTK::dcmnet)
add_dependencies(e2e_dicom_receive_cli_test mrnav)
# Hostile inputs (issue 25): each parser's refusal is one short line, exit 2, naming the file.
mrnav_test(e2e_hostile_input_test LABEL e2e SOURCES hostile_input_test.cpp LINKS mrnav::mri mrnav::dcmtk)
add_dependencies(e2e_hostile_input_test mrnav)
# Every series mrnav writes, checked by peers nobody here wrote: dciodvfy (Debian dicom3tools) and dcm2niix (issue 22).
mrnav_test(e2e_dicom_validity_test LABEL e2e SOURCES dicom_validity_test.cpp)
add_dependencies(e2e_dicom_validity_test mrnav)
# Golden outputs (issue 26): every refactor is checked to change no result against tests/golden/.
mrnav_test(e2e_golden_outputs_test LABEL e2e SOURCES golden_outputs_test.cpp LINKS mrnav::mri)
target_compile_definitions(e2e_golden_outputs_test PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(e2e_golden_outputs_test mrnav)
# The documented scenarios table against the golden runs (issue 22: figures that cannot go stale).
mrnav_test(e2e_documented_figures_test LABEL e2e SOURCES documented_figures_test.cpp)
target_compile_definitions(e2e_documented_figures_test PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# kill -9 at random moments leaves no half-written output (issue 25).
mrnav_test(e2e_atomic_outputs_test LABEL e2e SOURCES atomic_outputs_test.cpp)
add_dependencies(e2e_atomic_outputs_test mrnav)
