mrnav_test(e2e_cli_test LABEL e2e SOURCES cli_test.cpp)
add_dependencies(e2e_cli_test mrnav)
mrnav_test(e2e_scan_test LABEL e2e SOURCES scan_test.cpp LINKS mrnav::mri)
add_dependencies(e2e_scan_test mrnav)
