mrnav_module(core
  SOURCES error.cpp fft.cpp json.cpp log.cpp nrrd.cpp opencv_adapt.cpp parallel.cpp progress.cpp staged_output.cpp utf8.cpp volume.cpp
  LINKS PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json mrnav::opencv PRIVATE ZLIB::ZLIB ${FFTW3_THREADS_LIBRARY} PkgConfig::FFTW3 Threads::Threads)
