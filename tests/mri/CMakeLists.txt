mrnav_test(mri_dicom_series_test LABEL unit SOURCES dicom_series_test.cpp LINKS mrnav::mri)
