mrnav_module(mri
  SOURCES dicom_frame.cpp dicom_series.cpp dicom_writer.cpp phantom_volume.cpp sequence.cpp encoding.cpp
    md5.cpp pulseq_reader.cpp pulseq_writer.cpp sequence_builders.cpp kspace_trajectory.cpp
    raw_data.cpp cartesian_recon.cpp
  LINKS PUBLIC mrnav::core PRIVATE mrnav::dcmtk DCMTK::dcmjpeg DCMTK::dcmjpls ZLIB::ZLIB Threads::Threads)
