# register/: multimodal AFM/SEM registration (thesis ch. 5 and 7). Depends on core only.
set(MRNAV_REGISTER_SOURCES
  tiff_tags.cpp gwy_reader.cpp nanoscope_reader.cpp sem_tiff_reader.cpp scan_reader.cpp levelling.cpp
  detectors.cpp patch_sampler.cpp descriptors.cpp matching.cpp prior_window.cpp
  transform_model.cpp robust_fit.cpp nelder_mead.cpp area_refine.cpp
  transfer_error.cpp synthetic.cpp fusion.cpp pipeline.cpp integral_image.cpp surf.cpp repeatability.cpp
  ibr_detector.cpp salient_detector.cpp region_patch.cpp gloh_descriptor.cpp gloh_pca.cpp
  shape_context_descriptor.cpp spin_image_descriptor.cpp filter_descriptors.cpp moment_invariant_descriptor.cpp generalized_moment_descriptor.cpp study.cpp fused_surface.cpp)
mrnav_module(register
  SOURCES ${MRNAV_REGISTER_SOURCES}
  LINKS PUBLIC mrnav::core mrnav::opencv_features Eigen3::Eigen)
if(MRNAV_HAVE_VLFEAT)
  target_link_libraries(mrnav_register PRIVATE vlfeat::vl)
  target_compile_definitions(mrnav_register PRIVATE MRNAV_HAVE_VLFEAT=1)
endif()
