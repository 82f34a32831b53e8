# The built-in cnt-sem model (docs/classify.md says how to regenerate it) is
# compiled in, so `mrnav classify --preset cnt-sem` needs no file beside the binary.
set(MRNAV_DEFAULT_CNT_SEM_MODEL ${CMAKE_CURRENT_SOURCE_DIR}/default_cnt_sem_model.json)
set(MRNAV_DEFAULT_CNT_SEM_MODEL_TEXT "")
if(EXISTS ${MRNAV_DEFAULT_CNT_SEM_MODEL})
  file(READ ${MRNAV_DEFAULT_CNT_SEM_MODEL} MRNAV_DEFAULT_CNT_SEM_MODEL_TEXT)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MRNAV_DEFAULT_CNT_SEM_MODEL})
endif()
configure_file(default_cnt_sem_model.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_cnt_sem_model.cpp @ONLY)

mrnav_module(classify
  SOURCES connected_components.cpp filters.cpp gaussian_mixture.cpp histogram.cpp object_features.cpp
          background_subtraction.cpp color_space.cpp color_statistics.cpp contour.cpp edges.cpp ground_plane.cpp texture.cpp image_training.cpp labelled_image.cpp pipeline.cpp region_of_interest.cpp svm_classifier.cpp synthetic_capsule_scene.cpp threshold.cpp
          preset_cnt_sem.cpp synthetic_sem_scene.cpp sem_ground_truth.cpp axial_width.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_cnt_sem_model.cpp
          calibrated_background.cpp object_track.cpp oocyte_poles.cpp oocyte_quality_check.cpp preset_oocyte_om.cpp synthetic_oocyte_stream.cpp video_source.cpp
  LINKS PUBLIC mrnav::core PRIVATE libsvm::svm mrnav::opencv_video Threads::Threads)
