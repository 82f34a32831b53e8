mrnav_test(core_volume_test LABEL unit SOURCES volume_test.cpp)
