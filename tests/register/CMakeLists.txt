mrnav_test(register_readers_test LABEL unit SOURCES readers_test.cpp LINKS mrnav::register)
mrnav_test(register_levelling_test LABEL unit SOURCES levelling_test.cpp LINKS mrnav::register)
mrnav_test(register_transform_model_test LABEL unit SOURCES transform_model_test.cpp LINKS mrnav::register)
mrnav_test(register_robust_fit_test LABEL unit SOURCES robust_fit_test.cpp LINKS mrnav::register)
