mrnav_test(mri_dicom_series_test LABEL unit SOURCES dicom_series_test.cpp LINKS mrnav::mri)
mrnav_test(mri_dicom_shared_data_test LABEL golden SOURCES dicom_shared_data_test.cpp LINKS mrnav::mri mrnav::dcmtk)
mrnav_test(mri_dicom_writer_test LABEL golden SOURCES dicom_writer_test.cpp LINKS mrnav::mri)
mrnav_test(mri_capsule_localizer_test LABEL physics SOURCES capsule_localizer_test.cpp LINKS mrnav::mri)
