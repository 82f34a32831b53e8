# The tools' own helpers that are not file inputs (those are in mrnav::tools_inputs), compiled in.
mrnav_test(tools_picture_orientation_test LABEL unit SOURCES picture_orientation_test.cpp ${PROJECT_SOURCE_DIR}/tools/picture_orientation.cpp
           LINKS mrnav::core mrnav::opencv)
# The PLplot figures' drawing (tools/plot.cpp, compiled in).
mrnav_test(tools_plot_test LABEL unit SOURCES plot_test.cpp ${PROJECT_SOURCE_DIR}/tools/plot.cpp LINKS mrnav::core PkgConfig::PLPLOT)
