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
# Open MPI (runs/): sweeps across ranks; initialised only under mpirun (issue 21).
find_package(MPI REQUIRED COMPONENTS C)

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

# FFTW3 (k-space reconstruction, the susceptibility dipole kernel): Debian ships
# no CMake config for it, only pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# Its threaded planner (same Debian package, no pkg-config file of its own): large transforms on both cores.
find_library(FFTW3_THREADS_LIBRARY fftw3_threads REQUIRED HINTS ${FFTW3_LIBRARY_DIRS})
# PLplot (Debian libplplot-dev, PNG through plplot-driver-cairo): the run reports' plots.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
# register/: SIFT and MSER (features2d), FLANN matching and, for the bench's
# peer, findHomography (calib3d). A second lookup leaves mrnav::opencv as it is.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs features2d flann calib3d)
add_library(mrnav_opencv_features INTERFACE)
target_include_directories(mrnav_opencv_features SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mrnav_opencv_features INTERFACE ${OpenCV_LIBS})
add_library(mrnav::opencv_features ALIAS mrnav_opencv_features)

# VLFeat (libvlfeat-dev) gives register/ the Hessian- and Harris-Laplace
# detectors (covdet); without it those detectors report themselves unavailable.
find_path(VLFEAT_INCLUDE_DIR vl/covdet.h)
find_library(VLFEAT_LIBRARY vl)
if(VLFEAT_INCLUDE_DIR AND VLFEAT_LIBRARY)
  add_library(vlfeat::vl UNKNOWN IMPORTED)
  set_target_properties(vlfeat::vl PROPERTIES
    IMPORTED_LOCATION ${VLFEAT_LIBRARY}
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES ${VLFEAT_INCLUDE_DIR}
    INTERFACE_INCLUDE_DIRECTORIES ${VLFEAT_INCLUDE_DIR})
  set(MRNAV_HAVE_VLFEAT ON)
else()
  message(WARNING "VLFeat not found (libvlfeat-dev): register/ builds without Hessian-/Harris-Laplace")
  set(MRNAV_HAVE_VLFEAT OFF)
endif()
# OpenIGTLink (Debian libopenigtlink-dev 1.11): the tests cross-check mrnav's own codec (control/igtl_*)
# against the library's messages and build the openigtlink-examples peers; skipped when absent.
find_package(OpenIGTLink QUIET)
if(OpenIGTLink_FOUND)
  add_library(mrnav_openigtlink INTERFACE)
  target_include_directories(mrnav_openigtlink SYSTEM INTERFACE ${OpenIGTLink_INCLUDE_DIRS})
  target_link_directories(mrnav_openigtlink INTERFACE ${OpenIGTLink_LIBRARY_DIRS})
  target_link_libraries(mrnav_openigtlink INTERFACE ${OpenIGTLink_LIBRARIES} Threads::Threads)
  add_library(mrnav::openigtlink ALIAS mrnav_openigtlink)
endif()
# classify/video_source: cv::VideoCapture (videoio, FFmpeg backend) for the stream classifiers; the
# oocyte benchmark's peer also uses MOG2 (video) and cv::ml::SVM (ml). Debian's libopencv-dev has them.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio video ml)
add_library(mrnav_opencv_video INTERFACE)
target_include_directories(mrnav_opencv_video SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mrnav_opencv_video INTERFACE ${OpenCV_LIBS})
add_library(mrnav::opencv_video ALIAS mrnav_opencv_video)
