mrnav_module(sim
  SOURCES bloch_engine.cpp field_model.cpp background_field_cache.cpp magnet_field.cpp material.cpp rf_table.cpp scan.cpp scene.cpp
          bloch_ode.cpp sequence_program.cpp shape.cpp spin_sampler.cpp spin_set.cpp
          band_limited_grid.cpp fast_model.cpp image_noise.cpp frame_imager.cpp calibration_frames.cpp
          fluid_flow.cpp world.cpp capsule_dynamics.cpp world_scene.cpp simulated_scanner.cpp
          training_volumes.cpp echo_train.cpp balanced_ssfp.cpp artifact_model.cpp artifact_fit.cpp
          selective_projection.cpp
  slab_projection.cpp projection_fit.cpp
  LINKS PUBLIC mrnav::mri mrnav::core PRIVATE Threads::Threads SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared)
target_compile_options(mrnav_sim PRIVATE -fno-math-errno)  # lets sin/cos fuse to sincos; errno is never read
