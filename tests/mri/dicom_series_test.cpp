#include "mri/dicom_series.hpp"

#include <gtest/gtest.h>

TEST(DicomSeries, Placeholder) { SUCCEED(); }
