mrnav_test(e2e_cli_test LABEL e2e SOURCES cli_test.cpp)
add_dependencies(e2e_cli_test mrnav)
mrnav_test(e2e_register_cli_test LABEL e2e SOURCES register_cli_test.cpp LINKS mrnav::register)
add_dependencies(e2e_register_cli_test mrnav)
