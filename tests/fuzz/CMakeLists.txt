# The kept corpora of the file-parser fuzz targets (fuzz/), replayed through the same parsing in
# the Release and ASan+UBSan suites: CI does not build the libFuzzer targets (issue 25).
mrnav_test(fuzz_file_corpus_test LABEL unit SOURCES file_fuzz_corpus_test.cpp LINKS mrnav::tools_inputs mrnav::runs)
target_compile_definitions(fuzz_file_corpus_test PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
