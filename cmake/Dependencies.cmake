# Every find_package of mrnav lives here. All come from Debian 12 packages
# (cmake/debian-packages.txt); their headers are included as system headers.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(DCMTK REQUIRED NO_MODULE)
# SUNDIALS (CVODE/ARKODE) integrates the Bloch ODE cross-check and the capsule
# dynamics of sim/; found here so a missing package fails at configure time.
find_package(SUNDIALS 6.4 REQUIRED NO_MODULE)

# OpenCV ships variables, not a namespaced target: wrap it once.
add_library(mrnav_opencv INTERFACE)
target_include_directories(mrnav_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mrnav_opencv INTERFACE ${OpenCV_LIBS})
add_library(mrnav::opencv ALIAS mrnav_opencv)

# DCMTK's config exports DCMTK::dcmdata etc. plus DCMTK_INCLUDE_DIRS.
add_library(mrnav_dcmtk INTERFACE)
target_include_directories(mrnav_dcmtk SYSTEM INTERFACE ${DCMTK_INCLUDE_DIRS})
target_link_libraries(mrnav_dcmtk INTERFACE DCMTK::dcmdata DCMTK::ofstd DCMTK::oflog)
add_library(mrnav::dcmtk ALIAS mrnav_dcmtk)

# libsvm 3.24 ships no CMake config: an imported target over its header and library.
find_path(LIBSVM_INCLUDE_DIR svm.h PATH_SUFFIXES libsvm)
find_library(LIBSVM_LIBRARY svm)
if(LIBSVM_INCLUDE_DIR AND LIBSVM_LIBRARY)
  add_library(libsvm::svm UNKNOWN IMPORTED)
  set_target_properties(libsvm::svm PROPERTIES
    IMPORTED_LOCATION ${LIBSVM_LIBRARY}
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES ${LIBSVM_INCLUDE_DIR}
    INTERFACE_INCLUDE_DIRECTORIES ${LIBSVM_INCLUDE_DIR})
else()
  message(FATAL_ERROR "libsvm not found: install libsvm-dev (cmake/debian-packages.txt)")
endif()

if(MRNAV_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(MRNAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  # ITK is only the peer of the DICOM read benchmark; nothing in the library uses it.
  find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIOGDCM)
  # The localisation benchmark's peers: EM (Statistics), connected components, label shape and label statistics.
  find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIOGDCM ITKStatistics ITKConnectedComponents
    ITKLabelMap ITKImageStatistics)
endif()
