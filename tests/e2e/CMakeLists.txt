mrnav_test(e2e_cli_test LABEL e2e SOURCES cli_test.cpp)
add_dependencies(e2e_cli_test mrnav)
mrnav_test(e2e_localize_cli_test LABEL e2e SOURCES localize_cli_test.cpp LINKS mrnav::mri)
add_dependencies(e2e_localize_cli_test mrnav)
