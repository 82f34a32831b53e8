mrnav_module(classify
  SOURCES connected_components.cpp filters.cpp gaussian_mixture.cpp histogram.cpp object_features.cpp
          background_subtraction.cpp color_space.cpp color_statistics.cpp contour.cpp edges.cpp ground_plane.cpp texture.cpp labelled_image.cpp pipeline.cpp region_of_interest.cpp svm_classifier.cpp synthetic_capsule_scene.cpp threshold.cpp
          calibrated_background.cpp object_track.cpp oocyte_poles.cpp oocyte_quality_check.cpp preset_oocyte_om.cpp synthetic_oocyte_stream.cpp video_source.cpp
  LINKS PUBLIC mrnav::core PRIVATE libsvm::svm mrnav::opencv_video Threads::Threads)
