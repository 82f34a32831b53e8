# The built-in cnt-sem model (docs/classify.md says how to regenerate it) is
# compiled in, so `mrnav classify --preset cnt-sem` needs no file beside the binary.
mrnav_embed_text(FILE ${CMAKE_CURRENT_SOURCE_DIR}/default_cnt_sem_model.json OUTPUT default_cnt_sem_model.cpp
                 NAMESPACE mrnav::classify FUNCTION default_cnt_sem_model_text)
# The built-in oocyte-om model, likewise (`mrnav classify --preset oocyte-om`).
mrnav_embed_text(FILE ${CMAKE_CURRENT_SOURCE_DIR}/default_oocyte_om_model.json OUTPUT default_oocyte_om_model.cpp
                 NAMESPACE mrnav::classify FUNCTION default_oocyte_om_model_text)

mrnav_module(classify
  SOURCES connected_components.cpp border_detach.cpp filters.cpp gaussian_mixture.cpp histogram.cpp object_features.cpp feature_kind.cpp
          background_subtraction.cpp color_space.cpp color_statistics.cpp contour.cpp edges.cpp ground_plane.cpp texture.cpp image_training.cpp labelled_image.cpp pipeline.cpp pipeline_node.cpp pipeline_image_ops.cpp pipeline_segment_ops.cpp pipeline_feature_ops.cpp region_of_interest.cpp svm_classifier.cpp synthetic_capsule_scene.cpp threshold.cpp
          preset_cnt_sem.cpp synthetic_sem_scene.cpp sem_ground_truth.cpp axial_width.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_cnt_sem_model.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/default_oocyte_om_model.cpp
          calibrated_background.cpp object_track.cpp oocyte_poles.cpp oocyte_quality_check.cpp preset_oocyte_om.cpp synthetic_oocyte_stream.cpp video_source.cpp
          picture.cpp
  LINKS PUBLIC mrnav::core PRIVATE libsvm::svm mrnav::opencv_video Threads::Threads)
