mrnav_test(sim_physics_test LABEL physics
  SOURCES artifact_trends_test.cpp bloch_closed_form_test.cpp field_test.cpp rf_ode_test.cpp scan_geometry_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_unit_test LABEL unit
  SOURCES scene_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_jemris_test LABEL golden
  SOURCES jemris_reference_test.cpp shared_sequences_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_fast_model_test LABEL physics
  SOURCES fast_model_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_dynamics_test LABEL physics
  SOURCES capsule_dynamics_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_world_test LABEL unit
  SOURCES world_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_simulated_scanner_test LABEL unit
  SOURCES simulated_scanner_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_translation_kernel_test LABEL physics
  SOURCES translation_kernel_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_echo_signal_test LABEL physics
  SOURCES echo_signal_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_artifact_fit_test LABEL physics
  SOURCES artifact_fit_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_slab_projection_test LABEL physics
  SOURCES slab_projection_test.cpp
  LINKS mrnav::sim mrnav::mri)
mrnav_test(sim_selective_projection_test LABEL physics
  SOURCES selective_projection_test.cpp
  LINKS mrnav::sim mrnav::mri)
