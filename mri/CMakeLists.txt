# The built-in capsule model (docs/classify.md says how to regenerate it) is
# compiled in, so `mrnav localize` needs no file beside the binary.
mrnav_embed_text(FILE ${CMAKE_CURRENT_SOURCE_DIR}/default_capsule_model.json OUTPUT default_capsule_model.cpp
                 NAMESPACE mrnav::mri FUNCTION default_capsule_model_text)

mrnav_module(mri
  SOURCES acquisition_record.cpp dicom_frame.cpp dicom_series.cpp dicom_writer.cpp phantom_volume.cpp sequence.cpp encoding.cpp
    md5.cpp pulseq_reader.cpp pulseq_events.cpp pulseq_blocks.cpp pulseq_shape.cpp pulseq_writer.cpp sequence_builders.cpp sequence_kind.cpp kspace_trajectory.cpp
    raw_data.cpp cartesian_recon.cpp scanner.cpp projection.cpp
    capsule_localizer.cpp localize_readout.cpp localizer_calibration.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_capsule_model.cpp
  LINKS PUBLIC mrnav::core mrnav::classify PRIVATE mrnav::dcmtk DCMTK::dcmjpeg DCMTK::dcmjpls ZLIB::ZLIB Threads::Threads)
